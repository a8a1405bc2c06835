#include "cairn/refiner/refiner.hpp"

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/terminationconditions/IterationTerminationCondition.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <queue>
#include <random>

namespace cairn::refiner {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Steady = std::chrono::steady_clock;
const double kInf = std::numeric_limits<double>::infinity();

std::string N(std::size_t v) { return std::to_string(v); }

constexpr double kMaxCoordinate = 1e6;  ///< [m]: a local plan spans metres to kilometres
constexpr std::size_t kMaxWaypoints = 2000, kMaxSearchWork = 50'000'000;  ///< waypoints x vertices of the Dijkstra tables

bool Bounded(const Eigen::Vector3d& v) { return v.allFinite() && v.cwiseAbs().maxCoeff() <= kMaxCoordinate; }

Result<void> Validate(const RefineProblem& p) {
  if (p.graph.vertices.empty()) return Error{"graph: no vertices"};
  for (std::size_t i = 0; i < p.graph.vertices.size(); ++i) {
    if (!Bounded(p.graph.vertices[i])) return Error{"graph.vertices[" + N(i) + "] is not finite or beyond 1e6 m"};
  }
  const std::size_t waypoints = 1 + p.intersections.size() + p.frontiers.size() + p.loops.size();
  if (waypoints > kMaxWaypoints) return Error{N(waypoints) + " waypoints exceed " + N(kMaxWaypoints)};
  if (waypoints * p.graph.vertices.size() > kMaxSearchWork) {
    return Error{N(waypoints) + " waypoints on " + N(p.graph.vertices.size()) + " vertices exceed the search limit (" + N(kMaxSearchWork) + ")"};
  }
  const int nv = static_cast<int>(p.graph.vertices.size());
  for (std::size_t i = 0; i < p.graph.edges.size(); ++i) {
    const GraphEdge& e = p.graph.edges[i];
    if (e.a < 0 || e.a >= nv || e.b < 0 || e.b >= nv) return Error{"graph.edges[" + N(i) + "] joins an unknown vertex"};
    if (!std::isfinite(e.cost) || e.cost < 0) return Error{"graph.edges[" + N(i) + "].cost must be finite and >= 0"};
  }
  if (!Bounded(p.start)) return Error{"start is not finite or beyond 1e6 m"};
  for (const auto& [name, list] : {std::pair{"boundary_intersections", &p.intersections}, std::pair{"frontier_viewpoints", &p.frontiers},
                                   std::pair{"loop_waypoints", &p.loops}}) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      if (!Bounded((*list)[i])) return Error{std::string(name) + "[" + N(i) + "] is not finite or beyond 1e6 m"};
    }
  }
  if (p.exit < -1 || p.exit >= static_cast<int>(p.intersections.size())) {
    return Error{"exit_intersection " + std::to_string(p.exit) + " is not -1 or an index into " + N(p.intersections.size()) + " intersections"};
  }
  if (auto ok = p.occupancy.Validate(); !ok) return ok;
  if (!(p.robot.radius_m > 0 && p.robot.radius_m < 100) || !(p.robot.height_m > p.robot.ground_clearance_m && p.robot.height_m < 100) ||
      !(p.robot.ground_clearance_m >= 0)) {
    return Error{"robot: radius must be in (0, 100) m and height above the ground clearance (>= 0), below 100 m"};
  }
  return Ok();
}

// OMPL's generator is process-wide and can be seeded only before its first use: the first
// request's seed holds for the process (repairs are time-limited, so not reproducible anyway).
void SeedOmpl(std::uint64_t seed) {
  static std::once_flag once;
  std::call_once(once, [&] {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed == 0 ? 1 : seed));
  });
}

// Random shortcutting between the path's points (OMPL's PathSimplifier::shortcutPath draws from
// the process-wide generator, so the same request would give another path in another order of
// requests): this call's own generator, so that a request always gives the same path.
std::vector<Eigen::Vector3d> Shortcut(std::vector<Eigen::Vector3d> pts, const CollisionChecker& checker, std::mt19937_64& rng) {
  const std::size_t rounds = 3 * pts.size();
  for (std::size_t r = 0; r < rounds && pts.size() > 2; ++r) {
    std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
    std::size_t i = pick(rng), j = pick(rng);
    if (i > j) std::swap(i, j);
    if (j - i < 2 || !checker.SegmentFree(pts[i], pts[j])) continue;
    pts.erase(pts.begin() + static_cast<std::ptrdiff_t>(i) + 1, pts.begin() + static_cast<std::ptrdiff_t>(j));
  }
  return pts;
}

// A uniform sampler with a generator of its own (OMPL's default draws its seed from the
// process-wide sequence, so the same repair would come out differently in another process).
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed) : ob::RealVectorStateSampler(space) { rng_.setLocalSeed(seed); }
};

// OMPL's view of the robot: (x, y, z) states checked by the FCL checker.
class OmplSpace {
 public:
  OmplSpace(const CollisionChecker& checker, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::uint64_t seed = 1) {
    auto space = std::make_shared<ob::RealVectorStateSpace>(3);
    const auto local = static_cast<std::uint_fast32_t>(seed == 0 ? 1 : seed);
    space->setStateSamplerAllocator([local](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, local); });
    ob::RealVectorBounds bounds(3);
    for (int i = 0; i < 3; ++i) {
      bounds.setLow(i, lo[i]);
      bounds.setHigh(i, std::max(hi[i], lo[i] + 1e-3));
    }
    space->setBounds(bounds);
    si_ = std::make_shared<ob::SpaceInformation>(space);
    si_->setStateValidityChecker([&checker](const ob::State* s) { return checker.Free(Point(s)); });
    const double extent = std::max(1e-3, space->getMaximumExtent());
    si_->setStateValidityCheckingResolution(std::min(0.5, 0.5 * checker.robot().radius_m / extent));
    si_->setup();
  }
  static Eigen::Vector3d Point(const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    return {v->values[0], v->values[1], v->values[2]};
  }
  void Set(ob::State* s, const Eigen::Vector3d& p) const {
    auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    for (int i = 0; i < 3; ++i) v->values[i] = p[i];
  }
  og::PathGeometric Path(const std::vector<Eigen::Vector3d>& points) const {
    og::PathGeometric path(si_);
    ob::State* s = si_->allocState();
    for (const auto& p : points) {
      Set(s, p);
      path.append(s);
    }
    si_->freeState(s);
    return path;
  }
  static std::vector<Eigen::Vector3d> Points(const og::PathGeometric& path) {
    std::vector<Eigen::Vector3d> out;
    for (std::size_t i = 0; i < path.getStateCount(); ++i) out.push_back(Point(path.getState(i)));
    return out;
  }
  const ob::SpaceInformationPtr& si() const { return si_; }

 private:
  ob::SpaceInformationPtr si_;
};

void Dijkstra(const std::vector<std::vector<std::pair<int, double>>>& adj, int source, std::vector<double>& dist, std::vector<int>& pred) {
  dist.assign(adj.size(), kInf);
  pred.assign(adj.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  dist[static_cast<std::size_t>(source)] = 0;
  q.push({0, source});
  while (!q.empty()) {
    const auto [d, u] = q.top();
    q.pop();
    if (d > dist[static_cast<std::size_t>(u)]) continue;
    for (const auto& [v, c] : adj[static_cast<std::size_t>(u)]) {
      if (d + c < dist[static_cast<std::size_t>(v)]) {
        dist[static_cast<std::size_t>(v)] = d + c;
        pred[static_cast<std::size_t>(v)] = u;
        q.push({d + c, v});
      }
    }
  }
}

bool SamePoint(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).squaredNorm() < 1e-12; }

// The nearest place within max_m of a start the robot cannot stand at (rings 5 cm apart, 32
// bearings each, the first free one in that order) that a body of half the robot's radius
// reaches in a straight line: the way out of an obstacle's reach, not through the obstacle.
std::optional<Eigen::Vector3d> Escape(const CollisionChecker& checker, const Occupancy& occupancy, const RobotShape& robot, const Eigen::Vector3d& start,
                                      double max_m) {
  RobotShape thin = robot;
  thin.radius_m = 0.5 * robot.radius_m;
  constexpr double kRingM = 0.05;
  constexpr int kBearings = 32;
  for (int k = 1; k * kRingM <= max_m + 1e-9; ++k) {
    for (int b = 0; b < kBearings; ++b) {
      const double a = 2 * M_PI * b / kBearings;
      const Eigen::Vector3d q = start + k * kRingM * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
      if (checker.Free(q) && collision::SegmentFree(occupancy, thin, start, q)) return q;
    }
  }
  return std::nullopt;
}

}  // namespace

Result<RefineResult> Refine(const RefineProblem& p, const RefineOptions& o) {
  const auto t0 = Steady::now();
  if (auto ok = Validate(p); !ok) return Error{ok.error()};
  SeedOmpl(o.seed);
  std::mt19937_64 rng(o.seed);
  const CollisionChecker checker(p.occupancy, p.robot);
  // A start inside an obstacle's reach (the robot stopped by a curb the traversability refused,
  // by a mark its bumper left), with escape_m > 0: the plan starts at the way out, and the path
  // goes there first. Without one every leg from the start is cut (reported in `blocked`).
  Eigen::Vector3d start = p.start;
  std::optional<Eigen::Vector3d> escape;
  if (!checker.Free(p.start) && o.escape_m > 0) escape = Escape(checker, p.occupancy, p.robot, p.start, o.escape_m);
  if (escape) start = *escape;

  std::vector<std::vector<std::pair<int, double>>> adj(p.graph.vertices.size());
  for (const auto& e : p.graph.edges) {
    adj[static_cast<std::size_t>(e.a)].push_back({e.b, e.cost});
    adj[static_cast<std::size_t>(e.b)].push_back({e.a, e.cost});
  }
  // V_info with the start first, each on a vertex: of those at most kJoinSlackM farther than its
  // nearest, the nearest with an edge that the straight way to is free; else its nearest. (The
  // nearest alone may be one whose edges a refusal or a blocked way cut, or lie across a hedge:
  // the start on it reached nothing, or had its first leg blocked where it stood.)
  constexpr double kJoinSlackM = 1.0;
  std::vector<Waypoint> all = {{WaypointKind::kStart, 0, start, -1}};
  for (std::size_t i = 0; i < p.intersections.size(); ++i) all.push_back({WaypointKind::kIntersection, static_cast<int>(i), p.intersections[i], -1});
  for (std::size_t i = 0; i < p.frontiers.size(); ++i) all.push_back({WaypointKind::kFrontier, static_cast<int>(i), p.frontiers[i], -1});
  for (std::size_t i = 0; i < p.loops.size(); ++i) all.push_back({WaypointKind::kLoop, static_cast<int>(i), p.loops[i], -1});
  for (auto& w : all) {
    double best = kInf;
    for (std::size_t v = 0; v < p.graph.vertices.size(); ++v) {
      const double d = (p.graph.vertices[v] - w.position).squaredNorm();
      if (d < best) best = d, w.vertex = static_cast<int>(v);
    }
    if (w.vertex < 0) return Error{"internal: a waypoint has no nearest vertex"};
    const double reach = std::sqrt(best) + kJoinSlackM;
    std::vector<std::pair<double, int>> near;
    for (std::size_t v = 0; v < p.graph.vertices.size(); ++v) {
      const double d = (p.graph.vertices[v] - w.position).norm();
      if (d <= reach && !adj[v].empty()) near.emplace_back(d, static_cast<int>(v));
    }
    std::sort(near.begin(), near.end());
    for (const auto& [d, v] : near) {
      if (checker.SegmentFree(w.position, p.graph.vertices[static_cast<std::size_t>(v)])) {
        w.vertex = v;
        break;
      }
    }
  }
  // One Dijkstra per distinct vertex (several waypoints often share one); the start's first, to
  // tell which waypoints it reaches.
  std::vector<std::vector<double>> tables_dist(1);
  std::vector<std::vector<int>> tables_pred(1);
  tables_dist.reserve(all.size());  // no reallocation later: dist0 below stays valid
  tables_pred.reserve(all.size());
  std::vector<int> table_of(p.graph.vertices.size(), -1);
  Dijkstra(adj, all[0].vertex, tables_dist[0], tables_pred[0]);
  table_of[static_cast<std::size_t>(all[0].vertex)] = 0;
  const std::vector<double>& dist0 = tables_dist[0];
  RefineResult r;
  std::vector<Waypoint> reach;
  int exit_in_reach = -1;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (dist0[static_cast<std::size_t>(all[i].vertex)] == kInf) {
      r.unreachable.push_back(all[i]);
      continue;
    }
    if (all[i].kind == WaypointKind::kIntersection && all[i].index == p.exit) exit_in_reach = static_cast<int>(reach.size());
    reach.push_back(all[i]);
  }
  // Costs between waypoints: connector to its vertex, graph distance, connector from the vertex.
  const std::size_t n = reach.size();
  std::vector<int> table(n);
  for (std::size_t i = 0; i < n; ++i) {
    int& t = table_of[static_cast<std::size_t>(reach[i].vertex)];
    if (t < 0) {
      t = static_cast<int>(tables_dist.size());
      tables_dist.emplace_back();
      tables_pred.emplace_back();
      Dijkstra(adj, reach[i].vertex, tables_dist.back(), tables_pred.back());
    }
    table[i] = t;
  }
  auto dist = [&](std::size_t i) -> const std::vector<double>& { return tables_dist[static_cast<std::size_t>(table[i])]; };
  auto pred = [&](std::size_t i) -> const std::vector<int>& { return tables_pred[static_cast<std::size_t>(table[i])]; };
  std::vector<double> flat(n * n, 0.0);
  auto connector = [&](const Waypoint& w) { return (w.position - p.graph.vertices[static_cast<std::size_t>(w.vertex)]).norm(); };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      flat[i * n + j] = flat[j * n + i] = connector(reach[i]) + dist(i)[static_cast<std::size_t>(reach[j].vertex)] + connector(reach[j]);
    }
  }
  const auto costs = tsp::CostMatrix::FromFlat(n, std::move(flat));
  if (!costs) return Error{"internal: " + costs.error()};
  tsp::TspProblem tp;
  tp.start = 0;
  tp.end = (exit_in_reach > 0) ? exit_in_reach : -1;
  const auto tour = tsp::SolveTsp(*costs, tp, o.tsp);
  if (!tour) return Error{tour.error()};
  for (int i : tour->order) r.order.push_back(reach[static_cast<std::size_t>(i)]);
  r.tour_cost = tour->cost;

  // Legs along the graph, checked, repaired or cut, smoothed.
  Eigen::Vector3d lo = p.occupancy.origin, hi = p.occupancy.origin + p.occupancy.resolution_m * Eigen::Vector3d(p.occupancy.nx, p.occupancy.ny, p.occupancy.nz);
  for (const auto& v : p.graph.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  for (const auto& w : all) lo = lo.cwiseMin(w.position), hi = hi.cwiseMax(w.position);
  const OmplSpace space(checker, lo - Eigen::Vector3d::Constant(0.5), hi + Eigen::Vector3d::Constant(0.5));
  r.path.push_back(p.start);
  if (escape) {
    r.path.push_back(*escape);
    r.escaped_m = (*escape - p.start).norm();
  }
  bool cut = false;
  for (std::size_t k = 0; k + 1 < tour->order.size() && !cut; ++k) {
    const auto from = static_cast<std::size_t>(tour->order[k]), to = static_cast<std::size_t>(tour->order[k + 1]);
    std::vector<int> vertices;
    for (int v = reach[to].vertex; v >= 0; v = pred(from)[static_cast<std::size_t>(v)]) vertices.push_back(v);
    std::reverse(vertices.begin(), vertices.end());
    std::vector<Eigen::Vector3d> leg = {reach[from].position};
    for (int v : vertices) leg.push_back(p.graph.vertices[static_cast<std::size_t>(v)]);
    leg.push_back(reach[to].position);
    std::vector<Eigen::Vector3d> clean = {leg[0]};
    for (const auto& q : leg) {
      if (!SamePoint(q, clean.back())) clean.push_back(q);
    }
    // Check each segment; a blocked one is re-planned with RRT-Connect from its start to the next
    // free point of the leg (the graph may run through what is now an obstacle), or the path is
    // cut there.
    std::vector<Eigen::Vector3d> valid = {clean[0]};
    for (std::size_t i = 0; i + 1 < clean.size() && !cut;) {
      const Eigen::Vector3d a = clean[i];
      if (checker.SegmentFree(a, clean[i + 1])) {
        valid.push_back(clean[++i]);
        continue;
      }
      std::size_t j = i + 1;
      while (j < clean.size() && !checker.Free(clean[j])) ++j;
      std::string reason;
      if (!checker.Free(a)) {
        reason = "the start of the segment is inside an obstacle or outside the occupancy grid";
      } else if (j == clean.size()) {
        reason = kWaypointInObstacle;
      } else {
        // A ground robot: the detour stays within the heights of its two ends.
        Eigen::Vector3d dlo = lo - Eigen::Vector3d::Constant(0.5), dhi = hi + Eigen::Vector3d::Constant(0.5);
        dlo.z() = std::min(a.z(), clean[j].z()) - 0.05;
        dhi.z() = std::max(a.z(), clean[j].z()) + 0.05;
        const OmplSpace detour(checker, dlo, dhi, rng());
        auto pdef = std::make_shared<ob::ProblemDefinition>(detour.si());
        ob::ScopedState<> sa(detour.si()), sb(detour.si());
        detour.Set(sa.get(), a);
        detour.Set(sb.get(), clean[j]);
        pdef->setStartAndGoalStates(sa, sb);
        og::RRTConnect planner(detour.si());
        planner.setNearestNeighbors<ompl::NearestNeighborsLinear>();  // GNAT's pivots draw from the process-wide generator
        planner.setProblemDefinition(pdef);
        planner.setup();
        ob::IterationTerminationCondition iterations(static_cast<unsigned>(std::max(1, o.repair_iterations)));
        const ob::PlannerTerminationCondition stop =
            ob::plannerOrTerminationCondition(ob::timedPlannerTerminationCondition(o.repair_ms / 1000.0), iterations);
        if (planner.solve(stop) == ob::PlannerStatus::EXACT_SOLUTION) {
          const auto pts = Shortcut(OmplSpace::Points(*pdef->getSolutionPath()->as<og::PathGeometric>()), checker, rng);
          bool ok = true;
          for (std::size_t q = 0; q + 1 < pts.size() && ok; ++q) ok = checker.SegmentFree(pts[q], pts[q + 1]);
          if (ok) {
            valid.insert(valid.end(), pts.begin() + 1, pts.end());
            i = j;
            continue;
          }
        }
        reason = "blocked; no collision-free detour found in " + std::to_string(o.repair_iterations) + " RRT-Connect iterations";
      }
      r.blocked.push_back({a, clean[std::min(j, clean.size() - 1)], reason});
      cut = true;
    }
    // Shortcut and smooth the leg, keeping its ends (the waypoints are visited), verified.
    if (o.smooth && valid.size() > 2) {
      og::PathGeometric path = space.Path(Shortcut(valid, checker, rng));
      og::PathSimplifier(space.si()).smoothBSpline(path, 3);
      const auto pts = OmplSpace::Points(path);
      bool ok = pts.size() >= 2 && SamePoint(pts.front(), valid.front()) && (pts.back() - valid.back()).norm() < 1e-6;
      for (std::size_t j = 0; j + 1 < pts.size() && ok; ++j) ok = checker.SegmentFree(pts[j], pts[j + 1]);
      if (ok) valid = pts;
    }
    for (std::size_t i = 1; i < valid.size(); ++i) {
      if (!SamePoint(valid[i], r.path.back())) r.path.push_back(valid[i]);
    }
  }
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) r.path_length_m += (r.path[i + 1] - r.path[i]).norm();
  r.milliseconds = std::chrono::duration<double, std::milli>(Steady::now() - t0).count();
  return r;
}

}  // namespace cairn::refiner
