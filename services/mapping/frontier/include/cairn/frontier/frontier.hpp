// Frontier viewpoints (paper Sec. IV-A): frontier cells are traversable cells with an unknown
// 4-neighbour that is open space. With max_shadow_m2 set (off by default, see there), open
// unknown is connected (4-neighbours) to the grid's border or to an unknown region of at least
// that area, and a smaller region the grid encloses is a shadow (behind a parked car, a pole, at a
// wall's foot) that faces no frontier. Frontier cells are clustered by 8-connectivity, a cluster
// reaching at most cluster_radius_m from its first cell; around each cluster's centroid, candidate viewpoints on a
// circular shell (or shell_rings concentric ones) are projected onto the nearest node of the topological graph (so they are
// reachable) and scored by the unknown volume visible from there: rays over the grid from the
// node, stopped by obstacles, count the unknown cells they cross, each standing for
// gain_height_m of unknown space (open unknown only). The best candidate per cluster is the
// cluster's task.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "cairn/topo/fused_graph.hpp"
#include "cairn/topo/traversability.hpp"

namespace cairn::frontier {

struct FrontierConfig {
  int min_cluster_cells = 6;       ///< smaller clusters are noise at the edge of the seen ground
  double cluster_radius_m = 4.0;   ///< a cluster spans at most this from its first cell [m]
  double shell_radius_m = 2.5;     ///< candidates on a circle this far from the centroid [m]
  /// Candidates on this many circles, at shell_radius_m, 2 shell_radius_m, ... from the centroid
  /// (1: the one circle). With more, a cluster's best viewpoint may lie deeper in the ground it
  /// faces, where it sees more of what is unexplored beyond the frontier.
  int shell_rings = 1;
  int shell_samples = 12;          ///< candidates per cluster
  double max_projection_m = 1.5;   ///< a candidate joins a graph node at most this far [m]
  double sensor_range_m = 15.0;    ///< gain rays reach this far [m]
  int gain_rays = 120;             ///< rays per candidate over 360 deg
  double gain_height_m = 2.0;      ///< unknown volume an unknown cell stands for, per m^2 [m]
  double min_gain_m3 = 2.0;        ///< below this a cluster gives no task [m^3]
  /// A cluster none of whose shell candidates has a graph node within max_projection_m (the graph
  /// ends short of the frontier: the ground there is seen only from afar, in rings the footprint
  /// test refuses) takes the connected graph node nearest its centroid within this, in line of
  /// sight over the grid [m]; 0: such a cluster gives no task. Without it the frontier of a
  /// street seen from its end vanished (industrial-M 104: half the world left with no task at 300 s).
  double max_reach_m = 7.5;
  /// An enclosed unknown region smaller than this is a shadow, no frontier [m^2]; 0: none is (the
  /// default: 8 m^2 covered urban-S seed 1 to 48 % in 60 s against 58 % without, two robots
  /// heading for one place on 7 ticks against 1; on urban-M seed 17 it gained 0.2 points in 120 s).
  double max_shadow_m2 = 0.0;
  /// Unknown cells a peer saw (explored mask kSeenByPeer) are open space too. Off, the peer's map
  /// speaks there (its frontiers are shared as tasks): this robot's map knows such ground from
  /// afar, in LiDAR rings with unknown between them, and every ring made a frontier no one could
  /// clear (industrial-M 103: a row of tasks along a fence a peer had driven, none with anything
  /// unseen left in truth). Off cut the tasks with nothing unseen left from 11.8 % to 4.0 % there,
  /// but over 9 paired M runs of 200 s it did not cover more (docs/exploration.md), so it is on.
  bool peer_explored_unknown_open = true;
};

/// Values of the explored mask (FindFrontiers): not explored; explored (a keyframe of this robot or
/// of a tied peer within the coverage radius); seen by a peer (a tied peer's keyframe within the
/// coverage radius and in its line of sight over this robot's grid, none of this robot's near).
constexpr char kUnexplored = 0, kExplored = 1, kSeenByPeer = 2;

struct Frontier {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< ground height of the nearest cell
  std::vector<Eigen::Vector2i> cells;
};

struct Viewpoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< the graph node's position
  double yaw = 0;                                      ///< facing the cluster's centroid [rad]
  double gain_m3 = 0;
  int node = -1;                                       ///< fused graph node
  int cluster = -1;                                    ///< index into clusters
};

struct FrontierResult {
  std::vector<Frontier> clusters;
  std::vector<Viewpoint> viewpoints;  ///< best per cluster with gain >= min_gain_m3
  std::size_t frontier_cells = 0;
  std::size_t reached_back = 0;       ///< viewpoints placed at a node up to max_reach_m back (no shell candidate on the graph)
  std::size_t unplaced = 0;           ///< clusters with no graph node to see them from
};

/// With `explored` (per grid cell, kExplored or kSeenByPeer where a robot of the team has been
/// within the coverage radius), ground seen only from afar is unexplored too: it is open space a
/// frontier faces and gain counts, and a frontier cell must itself be explored; unknown a peer saw
/// is not open (FrontierConfig::peer_explored_unknown_open). Without it every cell with ground is
/// explored (the frontier is the edge of the unknown).
FrontierResult FindFrontiers(const topo::TraversabilityGrid& grid, const topo::FusedGraph& graph, const FrontierConfig& config = {},
                             const std::vector<char>* explored = nullptr);

/// Unknown volume visible from a point over the grid [m^3]; with `open`, the cells it marks count
/// instead (OpenUnknown, or OpenSpace: also the ground not explored yet).
double VisibleUnknownVolume(const topo::TraversabilityGrid& grid, const Eigen::Vector2d& from, const FrontierConfig& config = {},
                            const std::vector<char>* open = nullptr);

/// Per cell: unknown and open (connected to the grid's border or to an unknown region of at
/// least config.max_shadow_m2), the unknown a frontier faces.
std::vector<char> OpenUnknown(const topo::TraversabilityGrid& grid, const FrontierConfig& config = {});

/// OpenUnknown, and with `explored` also the ground cells (traversable or unreachable) not in it,
/// less the unknown a peer saw (unless config.peer_explored_unknown_open).
std::vector<char> OpenSpace(const topo::TraversabilityGrid& grid, const FrontierConfig& config, const std::vector<char>* explored);

}  // namespace cairn::frontier
