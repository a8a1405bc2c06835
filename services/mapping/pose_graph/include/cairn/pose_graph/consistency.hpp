// Pairwise consistency maximization (PCM, Mangelson et al., ICRA 2018) for loop closures: two
// loops between the same pair of trajectories are consistent when the cycle they close with the
// odometry of both trajectories is the identity within its covariance (chi-square); the largest
// set of mutually consistent loops (a maximum clique) is kept. A trajectory is a chain of
// odometry edges; a loop within one trajectory is also checked alone against its odometry.
#pragma once

#include <cstddef>
#include <vector>

#include "cairn/pose_graph/pose_graph.hpp"

namespace cairn::pose_graph {

struct ConsistencyOptions {
  double chi2 = 22.46;             ///< cycle threshold: chi-square(6 dof) at 0.999
  std::size_t min_clique = 2;      ///< a trajectory pair needs this many consistent loops, else all go
  double rotation_lever = 1.0;     ///< scales the translation variance that rotation drift adds over a segment
  std::size_t max_branches = 200000;  ///< bound on the exact clique search per trajectory pair (then greedy)
};

struct ConsistencyResult {
  std::vector<std::size_t> kept;      ///< loop edge indices, ascending
  std::vector<std::size_t> rejected;  ///< loop edge indices, ascending
  std::size_t groups = 0;             ///< trajectory pairs seen
};

/// Classifies every kLoop edge of the graph. Odometry segments compose the kOdometry edges' own
/// measurements (never the current estimate, which earlier loops may have bent).
ConsistencyResult ConsistentLoops(const PoseGraph& graph, const ConsistencyOptions& options = {});

}  // namespace cairn::pose_graph
