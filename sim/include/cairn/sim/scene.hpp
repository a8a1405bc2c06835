// The ray-tracing scene of a world (Embree): static geometry built once, plus the robots' bodies,
// moved every step, in a second small scene so that they appear in each other's scans. A robot
// never sees its own body (ray masks).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <memory>
#include <vector>

#include "cairn/sim/world.hpp"

namespace cairn::sim {

inline constexpr int kMaxRobots = 30;

struct RayPacket {
  static constexpr int kSize = 16;
  float ox[kSize], oy[kSize], oz[kSize];
  float dx[kSize], dy[kSize], dz[kSize];  ///< unit directions
  float tmax[kSize];
  int count = 0;
  int robot = -1;  ///< the robot casting them (its body is ignored), -1 for none
};

struct HitPacket {
  float t[RayPacket::kSize];         ///< distance, +inf when nothing was hit
  float cos_incidence[RayPacket::kSize];
  Material material[RayPacket::kSize];
  int robot[RayPacket::kSize];       ///< robot whose body was hit, or -1
};

struct Hit {
  float t = std::numeric_limits<float>::infinity();
  float cos_incidence = 1;
  Material material = Material::kGround;
  int robot = -1;
  bool hit() const { return t < std::numeric_limits<float>::infinity(); }
};

struct RobotBody {
  Eigen::Isometry3d T_world_body;  ///< centre of the bottom face
  Eigen::Vector3d size;            ///< length, width, height [m]
};

class Scene {
 public:
  explicit Scene(const World& world);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  /// Places robot i's body; index i < kMaxRobots. Call Commit() after the last change.
  void SetRobots(const std::vector<RobotBody>& bodies);

  void Cast(const RayPacket& rays, HitPacket& hits) const;
  Hit Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, double tmax, int robot = -1) const;

  std::size_t triangle_count() const { return triangles_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t triangles_ = 0;
};

/// Segments for a circle of radius r with chord error below `eps` [m].
int CircleSegments(double r, double eps = 2e-4);

}  // namespace cairn::sim
