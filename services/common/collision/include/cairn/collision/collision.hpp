// The robot against the local occupancy: a vertical cylinder (radius, height) standing on a
// point, tested with FCL against the occupied voxels (one box per run along x, in a dynamic AABB
// tree). The bottom of
// the cylinder is lifted by ground_clearance_m so that the voxels the robot drives on do not
// count as collisions. Outside the grid's x-y extent is unknown space: never free.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::collision {

struct Occupancy {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< corner of voxel (0, 0, 0) [m]
  double resolution_m = 0.2;
  int nx = 0, ny = 0, nz = 0;
  std::vector<std::uint8_t> bits;  ///< one bit per voxel, x fastest, then y, then z (LSB first)

  bool Occupied(int x, int y, int z) const {
    const std::size_t i = (static_cast<std::size_t>(z) * ny + y) * nx + x;
    return (bits[i / 8] >> (i % 8)) & 1;
  }
  void Set(int x, int y, int z) {
    const std::size_t i = (static_cast<std::size_t>(z) * ny + y) * nx + x;
    bits[i / 8] = static_cast<std::uint8_t>(bits[i / 8] | (1u << (i % 8)));
  }
  /// nx * ny * nz voxels, all free.
  static Occupancy Empty(const Eigen::Vector3d& origin, double resolution_m, int nx, int ny, int nz);
  /// Sizes agree, resolution > 0, origin finite.
  Result<void> Validate() const;
};

struct RobotShape {
  double radius_m = 0.35;
  double height_m = 0.8;
  double ground_clearance_m = 0.15;
};

class CollisionChecker {
 public:
  CollisionChecker(const Occupancy& occupancy, const RobotShape& robot);
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  /// The robot standing at `p` (inside the grid) touches no occupied voxel.
  bool Free(const Eigen::Vector3d& p) const;
  /// Free at every point of the segment, sampled at most `step_m` apart (default: radius / 2).
  bool SegmentFree(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double step_m = 0) const;
  std::size_t boxes() const;  ///< FCL objects: runs of occupied voxels along x
  const RobotShape& robot() const { return robot_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  RobotShape robot_;
};

/// The same test as CollisionChecker(occupancy, robot).SegmentFree(a, b, step_m), the same samples
/// along the segment, without FCL: an upright cylinder against axis-aligned voxels overlaps one
/// when their heights overlap and the voxel's square lies nearer than the radius to the axis.
/// For one-off checks (a graph edge) it skips building FCL's objects and tree.
bool SegmentFree(const Occupancy& occupancy, const RobotShape& robot, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                 double step_m = 0);

}  // namespace cairn::collision
