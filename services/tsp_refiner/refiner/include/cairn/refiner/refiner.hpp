// Loop-aware local planning (the paper's Sec. IV-C): V_info = boundary intersections I_p +
// frontier viewpoints + loop waypoints inside R_p (Eq. 21-22), each projected onto its nearest
// vertex of the local topological graph; edge costs by Dijkstra on the graph; a symmetric TSP
// from the robot to its exit intersection (or ending anywhere) over them (cairn_tsp); then the
// path: the graph's shortest paths joined, every segment checked with FCL against the occupancy,
// shortcut (random pairs of its points joined where the checker allows, from this call's own
// generator seeded by `seed`) and smoothed with OMPL's B-spline, and checked again. The same
// request gives the same path, in any process (the clocks are only caps a loaded machine may hit).
//
// A segment that is in collision (the graph is older than the occupancy) is re-planned with
// OMPL's RRT-Connect for repair_iterations (repair_ms of wall time at most); if that fails the
// segment is reported in `blocked` and the path ends before it. A path never passes through an
// occupied voxel, but for its first leg where the start itself is in collision (the robot stands
// within its radius of an obstacle the map shows, at a curb or by a mark of its bumper) and
// escape_m > 0: that leg goes straight to the nearest place it can stand within escape_m, on a
// line half its radius wide keeps free, and the plan starts there.
#pragma once

#include <string>
#include <vector>

#include "cairn/collision/collision.hpp"
#include "cairn/result.hpp"
#include "cairn/tsp/solver.hpp"

namespace cairn::refiner {

using collision::CollisionChecker;
using collision::Occupancy;
using collision::RobotShape;

struct GraphEdge {
  int a = 0, b = 0;
  double cost = 0;  ///< [m], >= 0
};

struct LocalGraph {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<GraphEdge> edges;
};

struct RefineProblem {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> intersections;  ///< I_p
  int exit = -1;                               ///< index into intersections; -1: the tour ends anywhere
  std::vector<Eigen::Vector3d> frontiers;      ///< V_frontier in R_p
  std::vector<Eigen::Vector3d> loops;          ///< V_loop (Eq. 21)
  LocalGraph graph;
  Occupancy occupancy;
  RobotShape robot;
};

struct RefineOptions {
  tsp::TspOptions tsp;          ///< budget, kicks, seed of the ordering
  int repair_iterations = 3000; ///< RRT-Connect iterations per blocked segment (no clock: repeatable) ...
  double repair_ms = 200;       ///< ... and a wall-time cap
  bool smooth = true;
  double escape_m = 0;          ///< a start the robot cannot stand at is left for the nearest free place this near [m] (0: not; the leg is cut)
  std::uint64_t seed = 1;       ///< OMPL's random generator
};

enum class WaypointKind { kStart, kIntersection, kFrontier, kLoop };

struct Waypoint {
  WaypointKind kind = WaypointKind::kStart;
  int index = 0;                ///< within its input list
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  int vertex = -1;              ///< the graph vertex it was projected to
};

/// BlockedSegment::reason where the leg's end itself is not free (no way to it can be): callers
/// that treat such a waypoint as unreachable for good compare against this.
inline constexpr const char* kWaypointInObstacle = "the waypoint is inside an obstacle or outside the occupancy grid";

struct BlockedSegment {
  Eigen::Vector3d from, to;
  std::string reason;
};

struct RefineResult {
  std::vector<Waypoint> order;        ///< visiting order over V_info, the start first
  std::vector<Waypoint> unreachable;  ///< waypoints the graph does not connect to the start
  std::vector<Eigen::Vector3d> path;  ///< collision-free polyline (past its first leg where escaped_m > 0)
  double escaped_m = 0;               ///< the start was inside an obstacle's reach: the first leg's length, out of it
  double tour_cost = 0;               ///< graph cost of `order`
  double path_length_m = 0;
  std::vector<BlockedSegment> blocked;
  double milliseconds = 0;
};

/// Errors name the bad input: an empty graph, an edge with an unknown vertex or a negative cost,
/// a non-finite point, exit out of range, occupancy whose sizes disagree.
Result<RefineResult> Refine(const RefineProblem& problem, const RefineOptions& options = {});

}  // namespace cairn::refiner
