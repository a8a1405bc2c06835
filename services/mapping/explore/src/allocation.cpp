#include "cairn/explore/allocation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cairn/topo/graph_distances.hpp"

namespace cairn::explore {
namespace {

std::string Where(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f)", p.x(), p.y(), p.z());
  return buf;
}

}  // namespace

std::vector<TeamTask> MergeTasks(std::vector<TeamTask> tasks, double radius_m) {
  std::stable_sort(tasks.begin(), tasks.end(), [](const TeamTask& a, const TeamTask& b) { return a.gain_m3 > b.gain_m3; });
  std::vector<TeamTask> kept;
  for (const TeamTask& t : tasks) {
    const bool near = std::any_of(kept.begin(), kept.end(), [&](const TeamTask& k) { return (k.position - t.position).norm() < radius_m; });
    if (!near) kept.push_back(t);
  }
  return kept;
}

Result<Allocation> BuildAllocation(const topo::FusedGraph& graph, const std::vector<Eigen::Vector3d>& robots, const std::vector<TeamTask>& tasks,
                                   const AllocationOptions& options) {
  if (robots.empty()) return Error{"allocation: no robots"};
  Allocation a;
  for (std::size_t k = 0; k < robots.size(); ++k) {
    if (!robots[k].allFinite()) return Error{"allocation: robot " + std::to_string(k) + " position is not finite"};
    const int n = graph.NearestConnected(robots[k], options.snap_m);
    if (n < 0) a.off_graph.push_back(k);
    a.robot_nodes.push_back(n);
  }
  // Costs from every robot (none from one off the graph) to the robots and to every task's node;
  // a task reached by none is left out.
  const topo::GraphDistances distances(graph);
  std::vector<int> candidates = a.robot_nodes;
  for (const TeamTask& task : tasks) candidates.push_back(task.position.allFinite() ? graph.NearestConnected(task.position, options.snap_m) : -1);
  std::vector<std::vector<double>> from_robot;
  for (const int n : a.robot_nodes) from_robot.push_back(distances.From(n, candidates));
  const std::size_t R = robots.size();
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    const int n = candidates[R + t];
    const bool reached = n >= 0 && std::any_of(from_robot.begin(), from_robot.end(), [&](const std::vector<double>& d) { return std::isfinite(d[R + t]); });
    if (!reached) {
      a.unreachable.push_back(t);
      continue;
    }
    a.task_nodes.push_back(n);
    a.task_index.push_back(t);
  }
  const std::size_t T = a.task_nodes.size(), N = R + T;
  std::vector<int> nodes = a.robot_nodes;
  nodes.insert(nodes.end(), a.task_nodes.begin(), a.task_nodes.end());
  // A robot that cannot reach a task pays a cost no route takes (1e6 m: still finite for the solver).
  constexpr double kNoWay = 1e6;
  std::vector<double> costs(N * N, 0.0);
  for (std::size_t i = 0; i < N; ++i) {
    std::vector<double> d;
    if (i < R) {
      for (std::size_t j = 0; j < N; ++j) d.push_back(from_robot[i][j < R ? j : R + a.task_index[j - R]]);
    } else {
      d = distances.From(nodes[i], nodes);
    }
    for (std::size_t j = 0; j < N; ++j) {
      const double c = i == j ? 0.0 : d[j];
      costs[i * N + j] = std::isfinite(c) ? c : kNoWay;
    }
  }
  // Shortest paths on an undirected graph are symmetric up to rounding: make them exactly so.
  for (std::size_t i = 0; i < N; ++i) {
    for (std::size_t j = i + 1; j < N; ++j) costs[i * N + j] = costs[j * N + i] = std::min(costs[i * N + j], costs[j * N + i]);
  }
  // The turn a robot makes toward its first task (both entries: an open route never drives a
  // task-to-depot edge, so the matrix stays symmetric).
  if (!options.closed && options.turn_cost_m_per_rad > 0) {
    for (std::size_t k = 0; k < R && k < options.headings.size(); ++k) {
      if (!options.headings[k] || a.robot_nodes[k] < 0) continue;
      for (std::size_t j = R; j < N; ++j) {
        const Eigen::Vector2d d = (tasks[a.task_index[j - R]].position - robots[k]).head<2>();
        if (d.norm() < 1e-6 || costs[k * N + j] >= kNoWay) continue;
        const double turn = std::abs(std::remainder(std::atan2(d.y(), d.x()) - *options.headings[k], 2 * M_PI));
        costs[k * N + j] = costs[j * N + k] = costs[k * N + j] + options.turn_cost_m_per_rad * turn;
      }
    }
  }
  auto matrix = tsp::CostMatrix::FromFlat(N, std::move(costs));
  if (!matrix) return Error{"allocation: " + matrix.error()};
  mdvrp::Problem& p = a.problem;
  p.costs = std::move(*matrix);
  for (std::size_t k = 0; k < R; ++k) p.vehicles.push_back({static_cast<int>(k)});
  for (std::size_t t = 0; t < T; ++t) p.tasks.push_back(static_cast<int>(R + t));
  p.closed = options.closed;
  p.max_weight = options.closed ? 0.0 : options.lambda;
  return a;
}

std::vector<std::size_t> OnTheWay(const topo::FusedGraph& graph, const Eigen::Vector3d& from, const Eigen::Vector3d& to, const std::vector<Eigen::Vector3d>& places,
                                  double max_detour_m, std::size_t keep, double snap_m) {
  std::vector<std::size_t> out;
  const int a = graph.NearestConnected(from, snap_m), b = graph.NearestConnected(to, snap_m);
  if (a < 0 || b < 0) return out;
  const std::vector<double> d_from = graph.Distances(a), d_to = graph.Distances(b);
  const double direct = d_from[static_cast<std::size_t>(b)];
  if (!std::isfinite(direct)) return out;
  for (std::size_t i = 0; i < places.size() && out.size() < keep; ++i) {
    const int n = graph.NearestConnected(places[i], snap_m);
    if (n < 0) continue;
    const double via = d_from[static_cast<std::size_t>(n)] + d_to[static_cast<std::size_t>(n)];
    if (std::isfinite(via) && via - direct <= max_detour_m) out.push_back(i);
  }
  return out;
}

Result<std::vector<Eigen::Vector3d>> GraphPath(const topo::FusedGraph& graph, const Eigen::Vector3d& from, const Eigen::Vector3d& to, double snap_m) {
  const int a = graph.NearestConnected(from, snap_m), b = graph.NearestConnected(to, snap_m);
  if (a < 0) return Error{"path: start " + Where(from) + " is off the graph"};
  if (b < 0) return Error{"path: goal " + Where(to) + " is off the graph"};
  const auto path = graph.ShortestPath(a, b);
  if (!path) return Error{"path: no way on the graph from " + Where(from) + " to " + Where(to)};
  std::vector<Eigen::Vector3d> out;
  for (int n : path->nodes) out.push_back(graph.Position(n));
  return out;
}

}  // namespace cairn::explore
