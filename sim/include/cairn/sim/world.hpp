// A simulated world: ground, primitives and meshes, in metres, z up. Everything the LiDAR sees
// and everything a vehicle can bump into is in here; the navigation grid is derived from it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace cairn::sim {

/// What a primitive is: decides its colour in renders, its LiDAR reflectivity, and whether a
/// vehicle may drive on it (walkable) or must avoid it.
enum class Material : std::uint8_t {
  kGround,
  kRoad,
  kSidewalk,   ///< walkable, raised by a curb
  kRamp,       ///< walkable slope
  kBuilding,
  kWall,
  kCar,
  kPole,
  kTrunk,
  kFoliage,
  kContainer,
  kFence,
  kProp,       ///< benches, playground structures, bins
  kRobot,
};

const char* ToString(Material m);
bool Walkable(Material m);
/// Diffuse reflectivity in [0, 1] (LiDAR intensity).
float Reflectivity(Material m);

/// An oriented box, rotated by `yaw` about +z through its centre.
struct Box {
  Eigen::Vector3d center;
  Eigen::Vector3d size;  ///< full extents [m]
  double yaw = 0;
  Material material = Material::kBuilding;
};

/// A vertical cylinder from z0 to z1.
struct Cylinder {
  Eigen::Vector2d center;
  double radius;
  double z0, z1;
  Material material = Material::kPole;
};

/// A triangle mesh in world coordinates.
struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  Material material = Material::kProp;
};

/// The ground: heights on a regular grid (bilinear between samples).
struct Terrain {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  ///< position of sample (0, 0)
  double cell = 1.0;                                 ///< sample spacing [m]
  int nx = 0, ny = 0;                                ///< samples per axis
  std::vector<float> z;                              ///< nx * ny heights, x fastest

  double Height(double x, double y) const;
  /// Upward unit normal at (x, y).
  Eigen::Vector3d Normal(double x, double y) const;
};

struct Pose2 {
  double x = 0, y = 0, yaw = 0;
};

struct World {
  std::string name;
  Eigen::Vector2d min = Eigen::Vector2d::Zero();  ///< bounds of the playable area
  Eigen::Vector2d max = Eigen::Vector2d::Zero();
  Terrain terrain;
  std::vector<Box> boxes;
  std::vector<Cylinder> cylinders;
  std::vector<Mesh> meshes;
  std::vector<Pose2> spawns;                       ///< suggested start poses, one per robot
  std::vector<std::vector<Pose2>> routes;          ///< recorded routes (kitti), if any
  std::vector<double> route_times;                 ///< times of routes[0] samples [s], if any

  std::size_t PrimitiveCount() const { return boxes.size() + cylinders.size() + meshes.size(); }
};

/// A flat terrain covering [min, max] at height z.
Terrain FlatTerrain(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double z = 0.0, double cell = 2.0);

}  // namespace cairn::sim
