#include "convert.hpp"

#include <cmath>

#include "cairn/wire/sample.hpp"

namespace cairn::refiner_service {
namespace {

std::string N(std::size_t v) { return std::to_string(v); }
Eigen::Vector3d V(const geometry_msgs_msg_dds__Point_& p) { return {p.x, p.y, p.z}; }
geometry_msgs_msg_dds__Point_ P(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

cairn_planning_WaypointKind Kind(refiner::WaypointKind k) {
  switch (k) {
    case refiner::WaypointKind::kStart: return cairn_planning_START;
    case refiner::WaypointKind::kIntersection: return cairn_planning_INTERSECTION;
    case refiner::WaypointKind::kFrontier: return cairn_planning_FRONTIER;
    case refiner::WaypointKind::kLoop: return cairn_planning_LOOP;
  }
  return cairn_planning_START;
}

template <class Seq>
void Waypoints(const std::vector<refiner::Waypoint>& in, Seq& out) {
  auto w = wire::Resize(out, static_cast<std::uint32_t>(in.size()));
  for (std::size_t i = 0; i < in.size(); ++i) {
    w[i].kind = Kind(in[i].kind);
    w[i].index = static_cast<std::uint32_t>(in[i].index);
    w[i].position = P(in[i].position);
  }
}

}  // namespace

Result<Call> FromRequest(const cairn_planning_RefineRequest& q) {
  Call c;
  auto& p = c.problem;
  p.start = V(q.start.position);
  auto points = [](const auto& seq, std::vector<Eigen::Vector3d>& out, const char* field) -> Result<void> {
    const auto e = wire::Elements(seq);
    if (e.size() > kMaxWaypoints) return Error{std::string(field) + ": " + N(e.size()) + " points exceed " + N(kMaxWaypoints)};
    for (const auto& v : e) out.push_back(V(v));
    return Ok();
  };
  for (auto r : {points(q.boundary_intersections, p.intersections, "boundary_intersections"),
                 points(q.frontier_viewpoints, p.frontiers, "frontier_viewpoints"), points(q.loop_waypoints, p.loops, "loop_waypoints")}) {
    if (!r) return Error{r.error()};
  }
  p.exit = q.exit_intersection;
  const auto vertices = wire::Elements(q.graph_vertices);
  if (vertices.size() > kMaxVertices) return Error{"graph_vertices: " + N(vertices.size()) + " exceed " + N(kMaxVertices)};
  for (const auto& v : vertices) p.graph.vertices.push_back(V(v));
  for (const auto& e : wire::Elements(q.graph_edges)) {
    p.graph.edges.push_back({static_cast<int>(std::min<std::uint32_t>(e.a, kMaxVertices)), static_cast<int>(std::min<std::uint32_t>(e.b, kMaxVertices)),
                             static_cast<double>(e.cost)});
  }
  const auto& g = q.occupancy;
  p.occupancy.origin = V(g.origin);
  p.occupancy.resolution_m = g.resolution_m;
  if (g.size_x > 4096 || g.size_y > 4096 || g.size_z > 1024) return Error{"occupancy: sizes exceed 4096 x 4096 x 1024"};
  p.occupancy.nx = static_cast<int>(g.size_x);
  p.occupancy.ny = static_cast<int>(g.size_y);
  p.occupancy.nz = static_cast<int>(g.size_z);
  const auto bits = wire::Elements(g.occupied);
  p.occupancy.bits.assign(bits.begin(), bits.end());
  p.robot.radius_m = q.robot_radius_m;
  p.robot.height_m = q.robot_height_m;
  if (!std::isfinite(q.robot_clearance_m) || q.robot_clearance_m < 0 || (q.robot_clearance_m > 0 && q.robot_clearance_m >= q.robot_height_m)) {
    return Error{"robot_clearance_m: must be >= 0 and below robot_height_m"};
  }
  p.robot.ground_clearance_m = q.robot_clearance_m > 0 ? static_cast<double>(q.robot_clearance_m) : std::min(0.15, 0.5 * static_cast<double>(q.robot_height_m));
  if (q.budget_ms > kMaxBudgetMs) return Error{"budget_ms: " + N(q.budget_ms) + " exceeds " + N(kMaxBudgetMs)};
  const double budget = q.budget_ms == 0 ? 50.0 : static_cast<double>(q.budget_ms);
  // Caps only: V_info this small is solved exactly (Held-Karp) or by the kicks, and the repair
  // stops after its iterations, so the same request gives the same path.
  c.options.tsp.budget_ms = budget;
  c.options.tsp.max_kicks = 200;
  c.options.repair_ms = 4 * budget;
  c.options.tsp.seed = q.seed;
  c.options.seed = q.seed;
  if (!std::isfinite(q.escape_m) || q.escape_m < 0 || q.escape_m > 5) return Error{"escape_m: must be in [0, 5] m"};
  c.options.escape_m = q.escape_m;
  return c;
}

void ToReply(const refiner::RefineResult& r, cairn_planning_RefineReply& out) {
  Waypoints(r.order, out.order);
  Waypoints(r.unreachable, out.unreachable);
  auto path = wire::Resize(out.path, static_cast<std::uint32_t>(r.path.size()));
  for (std::size_t i = 0; i < r.path.size(); ++i) {
    Eigen::Vector3d d = Eigen::Vector3d::UnitX();
    if (i + 1 < r.path.size()) {
      d = r.path[i + 1] - r.path[i];
    } else if (i > 0) {
      d = r.path[i] - r.path[i - 1];
    }
    const double yaw = std::atan2(d.y(), d.x());
    path[i].position = P(r.path[i]);
    path[i].orientation = {0, 0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)};
  }
  auto blocked = wire::Resize(out.blocked, static_cast<std::uint32_t>(r.blocked.size()));
  for (std::size_t i = 0; i < r.blocked.size(); ++i) {
    blocked[i].from = P(r.blocked[i].from);
    blocked[i].to = P(r.blocked[i].to);
    wire::SetString(blocked[i].reason, r.blocked[i].reason);  // unbounded string: never truncated
  }
  out.tour_cost = r.tour_cost;
  out.path_length_m = r.path_length_m;
  out.solve_ms = r.milliseconds;
  out.escaped_m = r.escaped_m;
}

}  // namespace cairn::refiner_service
