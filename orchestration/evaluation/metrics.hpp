// The shared mission metrics (DESIGN.md "Metrics"), computed from ground-truth tracks, the
// coverage series and the estimates; used by the recorder (missions) and the in-process
// evaluation alike, so that both report the same numbers for the same runs.
//
// - Total distance: the sum of the ground-truth path lengths.
// - Overlap distance: path length driven within `radius_m` of an earlier trajectory: a peer's
//   (any sample stamped before) or the robot's own (a sample at least `own_gap_m` of path behind,
//   so that the stretch just driven does not count).
// - Path balance: 1 - std(L_k) / mean(L_k) over the robots' path lengths (population std).
// - Exploration time: the first sim time the coverage reaches the goal (none: not reached).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <utility>
#include <vector>

namespace cairn::evaluation {

struct TrackPoint {
  double t = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};
using Track = std::vector<TrackPoint>;

double PathLength(const Track& track);

struct OverlapOptions {
  double radius_m = 2.0;
  double own_gap_m = 8.0;  ///< own samples this much path behind count as earlier [m]
  double step_m = 0.25;    ///< tracks are resampled this finely first [m]
};
struct Overlap {
  std::vector<double> per_robot_m;
  double total_m = 0;
  std::vector<TrackPoint> where;  ///< the end of every overlapping step; t holds its length [m]
};
/// Samples with the same stamp are not earlier than each other.
Overlap OverlapDistance(const std::vector<Track>& tracks, const OverlapOptions& options = {});

double PathBalance(const std::vector<double>& lengths);

std::optional<double> ExplorationTime(const std::vector<std::pair<double, double>>& coverage, double goal);

/// A track resampled every step_m of path (the first and last samples kept; stamps interpolated).
Track Resample(const Track& track, double step_m);

}  // namespace cairn::evaluation
