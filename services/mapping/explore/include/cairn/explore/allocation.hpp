// The global step of the exploration tick (paper Sec. IV-A, Eq. 8-14) on the fused topological
// graph: the robots' current nodes are the depots, the team's task viewpoints the tasks, and the
// costs between them the shortest paths on the graph (Dijkstra from every depot and task, the
// paper's A* costs for all pairs at once). A task no robot can reach is left out and named; a
// robot off the graph (its ground not in this robot's map yet, or it stands on an island) stays a
// vehicle that reaches nothing, so the others are planned for all the same.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "cairn/mdvrp/mdvrp.hpp"
#include "cairn/result.hpp"
#include "cairn/topo/fused_graph.hpp"

namespace cairn::explore {

struct TeamTask {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< the viewpoint (a graph node's position)
  double gain_m3 = 0;
  std::string owner;  ///< the robot that found it
};

/// What a peer said at its last tick (TaskViewpoints), in its own frame: its unvisited tasks and
/// the goal it is driving to.
struct PeerReport {
  std::vector<TeamTask> tasks;
  std::optional<Eigen::Vector3d> goal;
  std::vector<Eigen::Vector3d> spent;  ///< places it found spent lately (Explorer::Spent)
};

struct AllocationOptions {
  double snap_m = 2.0;   ///< a robot or task at most this far from a graph node [m]
  double lambda = 1.0;   ///< weight of L_max (Eq. 8)
  bool closed = false;   ///< mTSP baseline: closed tours
  /// Per robot (the robots' order), its heading [rad] where it sets out from where it stands;
  /// none (or a shorter list): no turn cost for that robot (its route starts at its goal).
  std::vector<std::optional<double>> headings;
  /// What turning costs, in metres of driving per radian (top speed / turn rate): the edge from a
  /// robot to a task costs this times the turn from its heading toward the task on top of the
  /// path. Open routes only: a closed tour's depot edges are also its way back [m/rad].
  double turn_cost_m_per_rad = 0;
};

struct Allocation {
  mdvrp::Problem problem;               ///< nodes 0..R-1 the robots, R..R+T-1 the reachable tasks
  std::vector<int> robot_nodes;         ///< graph node of each robot (-1: off the graph)
  std::vector<std::size_t> off_graph;   ///< robots farther than snap_m from the connected graph
  std::vector<int> task_nodes;          ///< graph node of each problem task
  std::vector<std::size_t> task_index;  ///< problem task -> input task
  std::vector<std::size_t> unreachable; ///< input tasks off the graph or reached by no robot
};

Result<Allocation> BuildAllocation(const topo::FusedGraph& graph, const std::vector<Eigen::Vector3d>& robots, const std::vector<TeamTask>& tasks,
                                   const AllocationOptions& options = {});

/// Tasks within `radius_m` of a higher-gain one are the same place seen by two robots: dropped.
std::vector<TeamTask> MergeTasks(std::vector<TeamTask> tasks, double radius_m);

/// Of `places` (best first), the indices of the first `keep` that lengthen the drive from `from`
/// to `to` over the graph by at most max_detour_m; places off the graph or cut off from it are
/// left out, and all are when `to` cannot be reached.
std::vector<std::size_t> OnTheWay(const topo::FusedGraph& graph, const Eigen::Vector3d& from, const Eigen::Vector3d& to, const std::vector<Eigen::Vector3d>& places,
                                  double max_detour_m, std::size_t keep, double snap_m = 2.0);

/// The graph path from the node nearest `from` to the node nearest `to`, as node positions.
Result<std::vector<Eigen::Vector3d>> GraphPath(const topo::FusedGraph& graph, const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                               double snap_m = 2.0);

}  // namespace cairn::explore
