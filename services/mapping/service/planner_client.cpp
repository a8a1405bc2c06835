#include "planner_client.hpp"

#include <algorithm>
#include <cmath>

#include "cairn/geometry/se3.hpp"
#include "cairn/wire/sample.hpp"

namespace cairn::mapping_service {
namespace {

geometry_msgs_msg_dds__Point_ P(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d V(const geometry_msgs_msg_dds__Point_& p) { return {p.x, p.y, p.z}; }

geometry_msgs_msg_dds__Pose_ Pose(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  return {P(T.translation()), {q.x(), q.y(), q.z(), q.w()}};
}

template <class Seq>
Result<void> Points(const std::vector<Eigen::Vector3d>& in, Seq& out, const char* field) {
  for (const auto& p : in) {
    if (!p.allFinite()) return Error{std::string(field) + ": a point is not finite"};
  }
  auto o = wire::Resize(out, static_cast<std::uint32_t>(in.size()));
  for (std::size_t i = 0; i < in.size(); ++i) o[i] = P(in[i]);
  return Ok();
}

refiner::WaypointKind Kind(cairn_planning_WaypointKind k) {
  switch (k) {
    case cairn_planning_INTERSECTION: return refiner::WaypointKind::kIntersection;
    case cairn_planning_FRONTIER: return refiner::WaypointKind::kFrontier;
    case cairn_planning_LOOP: return refiner::WaypointKind::kLoop;
    default: return refiner::WaypointKind::kStart;
  }
}

template <class Seq>
std::vector<refiner::Waypoint> Waypoints(const Seq& in) {
  std::vector<refiner::Waypoint> out;
  for (const auto& w : wire::Elements(in)) out.push_back({Kind(w.kind), static_cast<int>(w.index), V(w.position), -1});
  return out;
}

Result<void> Check(const mesh::Status& st, const char* method) {
  if (st.ok()) return Ok();
  return Error{std::string(method) + ": " + st.ToString()};
}

}  // namespace

Result<void> ToRequest(const mdvrp::Problem& p, const mdvrp::Options& o, const std::vector<std::string>& robots, cairn_planning_AllocateRequest& q) {
  if (robots.size() != p.vehicles.size()) return Error{"allocate: " + std::to_string(robots.size()) + " robot names for " + std::to_string(p.vehicles.size()) + " vehicles"};
  // The service numbers depots 0..R-1 and task t as node R + t: the problem must be laid out so.
  const auto R = static_cast<int>(robots.size());
  for (int k = 0; k < R; ++k) {
    if (p.vehicles[static_cast<std::size_t>(k)].depot != k) return Error{"allocate: vehicle " + std::to_string(k) + " does not start at node " + std::to_string(k)};
  }
  for (std::size_t t = 0; t < p.tasks.size(); ++t) {
    if (p.tasks[t] != R + static_cast<int>(t)) return Error{"allocate: task " + std::to_string(t) + " is not node " + std::to_string(R + t)};
  }
  q.mode = p.closed && p.max_weight == 0 ? cairn_planning_MTSP : cairn_planning_MDVRP;
  q.closed_routes = p.closed;
  auto names = wire::Resize(q.robots, static_cast<std::uint32_t>(robots.size()));
  for (std::size_t i = 0; i < robots.size(); ++i) {
    if (!wire::SetString(names[i], robots[i])) return Error{"allocate: robot name too long: " + robots[i]};
  }
  q.task_count = static_cast<std::uint32_t>(p.tasks.size());
  wire::Assign(q.cost, std::span<const double>(p.costs.flat()));
  q.lambda = p.max_weight;
  q.budget_ms = static_cast<std::uint32_t>(std::lround(o.budget_ms));
  q.max_iterations = static_cast<std::uint32_t>(o.max_iterations);
  q.seed = o.seed;
  return Ok();
}

Result<mdvrp::Solution> FromReply(const cairn_planning_AllocateReply& r, const mdvrp::Problem& p) {
  mdvrp::Solution s;
  const auto R = static_cast<int>(p.vehicles.size());
  const auto routes = wire::Elements(r.routes);
  if (routes.size() != p.vehicles.size()) return Error{"allocate reply: " + std::to_string(routes.size()) + " routes for " + std::to_string(R) + " robots"};
  for (const auto& route : routes) {
    std::vector<int> nodes;
    for (std::uint32_t t : wire::Elements(route.tasks)) {
      if (t >= p.tasks.size()) return Error{"allocate reply: task " + std::to_string(t) + " out of range"};
      nodes.push_back(R + static_cast<int>(t));
    }
    s.routes.push_back(std::move(nodes));
  }
  const auto lengths = wire::Elements(r.route_cost);
  s.lengths.assign(lengths.begin(), lengths.end());
  for (std::uint32_t t : wire::Elements(r.unassigned)) s.unassigned.push_back(R + static_cast<int>(t));
  s.objective = r.objective;
  s.max = r.max_route_cost;
  s.exact = r.proven_optimal;
  s.iterations = r.iterations;
  s.milliseconds = r.solve_ms;
  return s;
}

Result<void> ToRequest(const explore::LoopQuery& in, cairn_planning_SelectLoopsRequest& q) {
  if (in.noise.size() != in.increments.size()) return Error{"select loops: noise and increments differ in count"};
  if (!wire::SetString(q.robot, in.robot)) return Error{"select loops: robot name too long"};
  q.start = Pose(in.start.T_world_body);
  geometry::ToUpperTriangle(in.start.covariance, q.start_covariance);
  auto inc = wire::Resize(q.increments, static_cast<std::uint32_t>(in.increments.size()));
  for (std::size_t n = 0; n < in.increments.size(); ++n) {
    for (int i = 0; i < 6; ++i) inc[n].omega[i] = in.increments[n](i);
    geometry::ToUpperTriangle(in.noise[n], inc[n].noise);
  }
  if (auto ok = Points(in.global_path, q.global_path, "global_path"); !ok) return ok;
  q.region_center = {in.region.centre.x(), in.region.centre.y(), 0.0};
  q.region_half_extent_m = in.region.half_size_m;
  auto peers = wire::Resize(q.peers, static_cast<std::uint32_t>(in.peers.size()));
  for (std::size_t i = 0; i < in.peers.size(); ++i) {
    const auto& m = in.peers[i];
    if (m.robot >= in.peer_robots.size()) return Error{"select loops: peer robot index out of range"};
    (void)wire::SetString(peers[i].robot, in.peer_robots[m.robot]);
    peers[i].keyframe = static_cast<std::uint32_t>(m.keyframe);
    peers[i].pose = Pose(m.T_world_body);
    geometry::ToUpperTriangle(m.covariance, peers[i].covariance);
  }
  geometry::ToUpperTriangle(in.options.measurement_noise, q.measurement_noise);
  q.gamma_d = in.options.gamma_d;
  q.top_k = static_cast<std::uint32_t>(in.options.top_k);
  q.min_utility = in.options.min_utility;
  auto cool = wire::Resize(q.cooldown, static_cast<std::uint32_t>(in.recent.size()));
  for (std::size_t i = 0; i < in.recent.size(); ++i) {
    const auto& e = in.recent[i];
    if (e.robot >= in.peer_robots.size()) return Error{"select loops: recent loop robot index out of range"};
    (void)wire::SetString(cool[i].robot, in.peer_robots[e.robot]);
    cool[i].keyframe = static_cast<std::uint32_t>(e.keyframe);
    cool[i].closed_ns = static_cast<std::int64_t>(std::llround(e.stamp * 1e9));
  }
  q.cooldown_s = in.options.cooldown_s;
  q.now_ns = static_cast<std::int64_t>(std::llround(in.now_s * 1e9));
  return Ok();
}

Result<loop_selector::Selection> FromReply(const cairn_planning_SelectLoopsReply& r, const explore::LoopQuery& q) {
  loop_selector::Selection s;
  for (const auto& c : wire::Elements(r.selected)) {
    const std::string robot(wire::View(c.robot));
    const auto it = std::find(q.peer_robots.begin(), q.peer_robots.end(), robot);
    if (it == q.peer_robots.end()) return Error{"select loops reply: unknown robot '" + robot + "'"};
    loop_selector::LoopCandidate l;
    l.robot = static_cast<std::uint32_t>(it - q.peer_robots.begin());
    l.keyframe = c.keyframe;
    l.predicted = c.predicted_index;
    l.distance_m = c.distance_m;
    l.log_det_s = c.log_det_s;
    l.utility = c.utility;
    s.selected.push_back(l);
  }
  s.in_region = r.candidates_considered;
  return s;
}

Result<void> ToRequest(const std::string& robot, const refiner::RefineProblem& p, const refiner::RefineOptions& o, cairn_planning_RefineRequest& q) {
  if (!wire::SetString(q.robot, robot)) return Error{"refine: robot name too long"};
  if (!p.start.allFinite()) return Error{"refine: start is not finite"};
  q.start = {P(p.start), {0, 0, 0, 1}};
  for (auto ok : {Points(p.intersections, q.boundary_intersections, "boundary_intersections"), Points(p.frontiers, q.frontier_viewpoints, "frontier_viewpoints"),
                  Points(p.loops, q.loop_waypoints, "loop_waypoints"), Points(p.graph.vertices, q.graph_vertices, "graph_vertices")}) {
    if (!ok) return ok;
  }
  q.exit_intersection = p.exit;
  auto edges = wire::Resize(q.graph_edges, static_cast<std::uint32_t>(p.graph.edges.size()));
  for (std::size_t i = 0; i < p.graph.edges.size(); ++i) {
    edges[i] = {static_cast<std::uint32_t>(p.graph.edges[i].a), static_cast<std::uint32_t>(p.graph.edges[i].b), static_cast<float>(p.graph.edges[i].cost)};
  }
  q.occupancy.origin = P(p.occupancy.origin);
  q.occupancy.resolution_m = static_cast<float>(p.occupancy.resolution_m);
  q.occupancy.size_x = static_cast<std::uint32_t>(p.occupancy.nx);
  q.occupancy.size_y = static_cast<std::uint32_t>(p.occupancy.ny);
  q.occupancy.size_z = static_cast<std::uint32_t>(p.occupancy.nz);
  wire::Assign(q.occupancy.occupied, std::span<const std::uint8_t>(p.occupancy.bits));
  q.robot_radius_m = static_cast<float>(p.robot.radius_m);
  q.robot_height_m = static_cast<float>(p.robot.height_m);
  q.robot_clearance_m = static_cast<float>(p.robot.ground_clearance_m);
  q.budget_ms = static_cast<std::uint32_t>(std::lround(o.repair_ms / 4));  // the service caps the repair at 4 x budget
  q.seed = o.seed;
  q.escape_m = static_cast<float>(o.escape_m);
  return Ok();
}

Result<refiner::RefineResult> FromReply(const cairn_planning_RefineReply& r) {
  refiner::RefineResult out;
  out.order = Waypoints(r.order);
  out.unreachable = Waypoints(r.unreachable);
  for (const auto& ps : wire::Elements(r.path)) out.path.push_back(V(ps.position));
  for (const auto& p : out.path) {
    if (!p.allFinite()) return Error{"refine reply: a path point is not finite"};
  }
  for (const auto& b : wire::Elements(r.blocked)) out.blocked.push_back({V(b.from), V(b.to), std::string(wire::View(b.reason))});
  out.tour_cost = r.tour_cost;
  out.path_length_m = r.path_length_m;
  out.milliseconds = r.solve_ms;
  if (!std::isfinite(r.escaped_m) || r.escaped_m < 0) return Error{"refine reply: escaped_m must be finite and >= 0"};
  out.escaped_m = r.escaped_m;
  return out;
}

RpcPlanners::RpcPlanners(mesh::Participant& participant, std::string robot, Instances instances, std::chrono::milliseconds timeout)
    : participant_(participant), robot_(std::move(robot)), instances_(std::move(instances)), timeout_(timeout) {}

mesh::RpcClient& RpcPlanners::Client(std::unique_ptr<mesh::RpcClient>& client, const std::string& instance) {
  if (!client) client = std::make_unique<mesh::RpcClient>(participant_, instance);
  return *client;
}

Result<mdvrp::Solution> RpcPlanners::Allocate(const mdvrp::Problem& problem, const mdvrp::Options& options, const std::vector<std::string>& robots) {
  wire::Owned<cairn_planning_AllocateRequest> q;
  wire::Owned<cairn_planning_AllocateReply> r;
  if (auto ok = ToRequest(problem, options, robots, *q); !ok) return Error{ok.error()};
  if (auto ok = Check(Client(allocator_, instances_.allocator).Call("Allocate", *q, r, timeout_), "Allocate"); !ok) return Error{ok.error()};
  return FromReply(*r, problem);
}

Result<loop_selector::Selection> RpcPlanners::SelectLoops(const explore::LoopQuery& query) {
  wire::Owned<cairn_planning_SelectLoopsRequest> q;
  wire::Owned<cairn_planning_SelectLoopsReply> r;
  if (auto ok = ToRequest(query, *q); !ok) return Error{ok.error()};
  if (auto ok = Check(Client(selector_, instances_.loop_selector).Call("SelectLoops", *q, r, timeout_), "SelectLoops"); !ok) return Error{ok.error()};
  return FromReply(*r, query);
}

Result<refiner::RefineResult> RpcPlanners::Refine(const refiner::RefineProblem& problem, const refiner::RefineOptions& options) {
  wire::Owned<cairn_planning_RefineRequest> q;
  wire::Owned<cairn_planning_RefineReply> r;
  if (auto ok = ToRequest(robot_, problem, options, *q); !ok) return Error{ok.error()};
  if (auto ok = Check(Client(refiner_, instances_.refiner).Call("Refine", *q, r, timeout_), "Refine"); !ok) return Error{ok.error()};
  return FromReply(*r);
}

}  // namespace cairn::mapping_service
