// Point clouds for registration: finite points in double precision, voxel downsampling.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace cairn::registration {

using Points = std::vector<Eigen::Vector3d>;

struct SanitizeResult {
  Points points;
  std::size_t non_finite = 0;    ///< NaN / inf points dropped (organized holes, corrupt data)
  std::size_t out_of_range = 0;  ///< closer than min_range or farther than max_range
};

/// Keeps the finite points with min_range <= |p| <= max_range [m] (max_range 0: no limit).
SanitizeResult Sanitize(const std::vector<Eigen::Vector3f>& points, double min_range = 0.0, double max_range = 0.0);

/// One point per occupied voxel of edge `voxel_m` [m]: the centroid of its points, in the order
/// of the voxels' first points (deterministic). voxel_m <= 0 returns the input.
Points VoxelDownsample(const Points& points, double voxel_m);

}  // namespace cairn::registration
