#include "convert.hpp"

#include <cmath>
#include <string>

#include "cairn/wire/sample.hpp"

namespace cairn::allocator {
namespace {

std::string N(std::size_t v) { return std::to_string(v); }

}  // namespace

Result<Call> FromRequest(const cairn_planning_AllocateRequest& q) {
  Call c;
  const auto robots = wire::Elements(q.robots);
  if (robots.empty()) return Error{"robots: at least one robot"};
  if (robots.size() > kMaxRobots) return Error{"robots: " + N(robots.size()) + " exceed " + N(kMaxRobots)};
  c.robots = static_cast<std::uint32_t>(robots.size());
  const std::size_t n = robots.size() + q.task_count;
  if (n > kMaxNodes) return Error{"task_count: " + N(q.task_count) + " tasks and " + N(robots.size()) + " robots exceed " + N(kMaxNodes) + " nodes"};
  const auto cost = wire::Elements(q.cost), coords = wire::Elements(q.coordinates);
  if (!cost.empty() && !coords.empty()) return Error{"cost and coordinates: give one of them"};
  if (!cost.empty()) {
    if (cost.size() != n * n) return Error{"cost: " + N(cost.size()) + " values, expected " + N(n) + " x " + N(n) + " (robots + tasks)"};
    for (std::size_t i = 0; i < cost.size(); ++i) {
      if (cost[i] > kMaxCost) return Error{"cost[" + N(i / n) + "][" + N(i % n) + "] is beyond 1e9"};
    }
    auto m = tsp::CostMatrix::FromFlat(n, std::vector<double>(cost.begin(), cost.end()));
    if (!m) return Error{"cost: " + m.error()};
    c.problem.costs = std::move(*m);
  } else if (!coords.empty()) {
    const std::uint32_t d = q.coordinate_dims;
    if (d != 2 && d != 3) return Error{"coordinate_dims: " + N(d) + " (2 or 3)"};
    if (coords.size() != n * d) return Error{"coordinates: " + N(coords.size()) + " values, expected " + N(n) + " x " + N(d)};
    std::vector<double> flat(n * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < d; ++k) {
        if (!std::isfinite(coords[i * d + k]) || std::abs(coords[i * d + k]) > kMaxCoordinate) {
          return Error{"coordinates[" + N(i * d + k) + "] is not finite or beyond 1e7"};
        }
      }
      for (std::size_t j = 0; j < i; ++j) {
        double s = 0;
        for (std::size_t k = 0; k < d; ++k) s += (coords[i * d + k] - coords[j * d + k]) * (coords[i * d + k] - coords[j * d + k]);
        flat[i * n + j] = flat[j * n + i] = std::sqrt(s);
      }
    }
    auto m = tsp::CostMatrix::FromFlat(n, std::move(flat));
    if (!m) return Error{"coordinates: " + m.error()};
    c.problem.costs = std::move(*m);
  } else {
    return Error{"cost or coordinates: one of them is required"};
  }
  if (!std::isfinite(q.lambda) || q.lambda < 0) return Error{"lambda: must be finite and >= 0"};
  if (q.budget_ms > kMaxBudgetMs) return Error{"budget_ms: " + N(q.budget_ms) + " exceeds " + N(kMaxBudgetMs)};
  const bool mtsp = q.mode == cairn_planning_MTSP;
  c.problem.closed = mtsp || q.closed_routes;
  c.problem.sum_weight = 1;
  c.problem.max_weight = mtsp ? 0.0 : q.lambda;
  for (std::uint32_t t = 0; t < q.task_count; ++t) c.problem.tasks.push_back(static_cast<int>(c.robots + t));
  const auto demand = wire::Elements(q.demand), capacity = wire::Elements(q.capacity), limit = wire::Elements(q.max_route_cost);
  if (!demand.empty() && demand.size() != q.task_count) return Error{"demand: " + N(demand.size()) + " values for " + N(q.task_count) + " tasks"};
  if (!capacity.empty() && capacity.size() != robots.size()) return Error{"capacity: " + N(capacity.size()) + " values for " + N(robots.size()) + " robots"};
  if (!demand.empty() && capacity.empty()) return Error{"capacity: needed with demand"};
  if (!limit.empty() && limit.size() != robots.size()) return Error{"max_route_cost: " + N(limit.size()) + " values for " + N(robots.size()) + " robots"};
  for (std::size_t i = 0; i < demand.size(); ++i) {
    if (!std::isfinite(demand[i]) || demand[i] < 0) return Error{"demand[" + N(i) + "] must be finite and >= 0"};
  }
  c.problem.demand.assign(demand.begin(), demand.end());
  for (std::uint32_t k = 0; k < c.robots; ++k) {
    mdvrp::Vehicle v;
    v.depot = static_cast<int>(k);
    if (!capacity.empty()) {
      if (!(capacity[k] > 0)) return Error{"capacity[" + N(k) + "] must be > 0"};
      v.capacity = capacity[k];
    }
    if (!limit.empty()) {
      if (!(limit[k] > 0)) return Error{"max_route_cost[" + N(k) + "] must be > 0"};
      v.max_length = limit[k];
    }
    c.problem.vehicles.push_back(v);
  }
  const auto warm = wire::Elements(q.warm_start);
  if (!warm.empty()) {
    if (warm.size() != robots.size()) return Error{"warm_start: " + N(warm.size()) + " routes for " + N(robots.size()) + " robots"};
    for (std::size_t k = 0; k < warm.size(); ++k) {
      std::vector<int> r;
      for (std::uint32_t t : wire::Elements(warm[k].tasks)) {
        if (t >= q.task_count) return Error{"warm_start[" + N(k) + "]: task " + N(t) + " is not in 0.." + N(q.task_count) + " - 1"};
        r.push_back(static_cast<int>(c.robots + t));
      }
      c.problem.warm_start.push_back(std::move(r));
    }
  }
  // budget_ms 0 with an iteration count: no clock at all, so the same request gives the same plan
  // on any machine (lockstep missions repeat); budget_ms 0 alone keeps the 50 ms default.
  if (q.max_iterations > 1'000'000) return Error{"max_iterations: " + N(q.max_iterations) + " exceeds 1000000"};
  c.options.max_iterations = q.max_iterations;
  c.options.budget_ms = q.budget_ms == 0 ? (q.max_iterations > 0 ? 0.0 : 50.0) : q.budget_ms;
  c.options.seed = q.seed;
  return c;
}

void ToReply(const Call& c, const mdvrp::Solution& s, cairn_planning_AllocateReply& r) {
  auto routes = wire::Resize(r.routes, static_cast<std::uint32_t>(s.routes.size()));
  for (std::size_t k = 0; k < s.routes.size(); ++k) {
    std::vector<std::uint32_t> tasks;
    for (int v : s.routes[k]) tasks.push_back(static_cast<std::uint32_t>(v) - c.robots);
    wire::Assign(routes[k].tasks, std::span<const std::uint32_t>(tasks));
  }
  wire::Assign(r.route_cost, std::span<const double>(s.lengths));
  std::vector<std::uint32_t> unassigned;
  for (int v : s.unassigned) unassigned.push_back(static_cast<std::uint32_t>(v) - c.robots);
  wire::Assign(r.unassigned, std::span<const std::uint32_t>(unassigned));
  r.objective = s.objective;
  r.max_route_cost = s.max;
  r.proven_optimal = s.exact;
  r.iterations = static_cast<std::uint32_t>(s.iterations);
  r.solve_ms = s.milliseconds;
}

}  // namespace cairn::allocator
