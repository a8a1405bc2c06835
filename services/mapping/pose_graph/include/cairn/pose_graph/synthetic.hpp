// Synthetic multi-robot pose graphs with known ground truth, for tests and benchmarks: robots
// drive random walks along the streets of a Manhattan grid (so their paths cross and revisit),
// keyframes every few metres, odometry and loop closures drawn with the noise their information
// matrices state, and optionally false loop closures between places that do not overlap.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "cairn/pose_graph/pose_graph.hpp"

namespace cairn::pose_graph {

struct SyntheticOptions {
  int robots = 3;
  int keyframes = 200;             ///< per robot
  double keyframe_spacing_m = 2.0;
  double block_m = 20.0;           ///< street grid pitch
  int grid_blocks = 4;             ///< the grid spans grid_blocks x grid_blocks blocks
  double odom_sigma_t = 0.03;      ///< per keyframe step [m]
  double odom_sigma_r = 0.005;     ///< per keyframe step [rad]
  double loop_sigma_t = 0.05;      ///< [m]
  double loop_sigma_r = 0.01;      ///< [rad]
  int loops = 60;                  ///< true loop closures (intra and inter robot)
  double loop_radius_m = 2.5;      ///< true loops join keyframes this close
  double false_fraction = 0;       ///< share of all loop edges that are false
  std::uint64_t seed = 1;
};

struct SyntheticGraph {
  PoseGraph graph;                                 ///< nodes at the dead-reckoned guess in each robot's frame
  std::map<NodeId, Eigen::Isometry3d> truth;       ///< T_world_node
  std::vector<std::size_t> false_loops;            ///< indices into graph.edges
};

/// Node id of robot `r`'s keyframe `k`.
inline NodeId SyntheticNodeId(int robot, int keyframe) {
  return (static_cast<NodeId>(robot) << 32) | static_cast<NodeId>(keyframe);
}

/// Robot 0's first keyframe carries a prior (the map frame is robot 0's frame; the truth is
/// expressed so that this node sits at its true pose).
SyntheticGraph MakeSyntheticGraph(const SyntheticOptions& options);

}  // namespace cairn::pose_graph
