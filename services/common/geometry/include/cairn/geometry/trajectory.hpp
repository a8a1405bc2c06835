// Trajectories as TUM files ("t x y z qx qy qz qw" per line) and the absolute trajectory error,
// computed exactly as `evo_ape tum GT EST --align` does: timestamps associated within max_diff
// (each pose of the shorter trajectory to the nearest of the longer one), the estimate aligned
// to the reference by the SE(3) Umeyama fit (no scale), errors = translation differences.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::geometry {

struct StampedPose {
  double t;
  Eigen::Isometry3d T;
};
using Trajectory = std::vector<StampedPose>;

Result<Trajectory> ReadTum(const std::string& path);
Result<void> WriteTum(const std::string& path, const Trajectory& trajectory);

/// A rigid transform written as a 4 x 4 matrix of 16 numbers (rows; whitespace-separated, as in
/// the scan pairs' T_target_source.txt); refused when not finite, not rigid or the last row is
/// not 0 0 0 1.
Result<Eigen::Isometry3d> ReadTransform(const std::string& path);

/// A KITTI poses file: a 3x4 [R|t] per line, row-major (12 numbers), blank lines skipped. An
/// error names the line that is not 12 finite numbers or whose R is no rotation (to 1e-3), or a
/// file with no pose.
Result<std::vector<Eigen::Isometry3d>> ReadKittiPoses(const std::string& path);

/// Rigid (and optionally scaled) alignment of point sets, Umeyama 1991: dst ~= s R src + t.
struct Alignment {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  bool valid = false;  ///< false with fewer than 3 points or a degenerate set
};
Alignment Umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst, bool with_scale = false);

struct AteResult {
  std::size_t pairs = 0;
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0, sse = 0;
  Alignment alignment;  ///< applied to the estimate
};

/// APE of the translation part after SE(3) alignment (evo_ape --align); an error when fewer than
/// three poses associate.
Result<AteResult> AbsoluteTrajectoryError(const Trajectory& reference, const Trajectory& estimate, double max_diff = 0.01,
                                          bool align = true);

}  // namespace cairn::geometry
