// Global task allocation as a multi-depot vehicle routing problem (the paper's Eq. 8-14): every
// task viewpoint is visited by exactly one robot, each robot leaves its own depot (its current
// node) once, and the objective is
//   sum_weight * sum_k L_k + max_weight * L_max,    L_k = route cost of robot k (+ service),
// the paper's sum + lambda * L_max with sum_weight 1 and max_weight lambda. Routes are open (no
// return, Eq. 11) by default or closed (back to the depot). The paper's mTSP baseline is closed
// routes with max_weight 0; min-max mTSP is max_weight 1 with a small sum_weight.
//
// Solver: tiny instances (up to exact_max_tasks tasks, 3 vehicles) are enumerated exactly. Otherwise regret-2
// insertion builds a solution (or the warm start is repaired and kept), then local search with
// relocate, swap, 2-opt* (tails exchanged between routes) and intra-route 2-opt over
// K-nearest-neighbour lists, where L_max of a move is O(1) from the three longest routes; then
// ruin and recreate (a cluster of nearby tasks removed and re-inserted by regret, local search,
// accepted within a threshold that falls to 0 over the run) for the rest of the budget.
// Deterministic for a seed when it stops on max_iterations.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/tsp/cost_matrix.hpp"

namespace cairn::mdvrp {

struct Vehicle {
  int depot = 0;                                                 ///< node in the cost matrix
  double capacity = std::numeric_limits<double>::infinity();    ///< sum of demands it may carry
  double max_length = std::numeric_limits<double>::infinity();  ///< route cost + service limit
};

struct Problem {
  tsp::CostMatrix costs;            ///< between all nodes (depots and tasks)
  std::vector<Vehicle> vehicles;
  std::vector<int> tasks;           ///< nodes to visit, each once
  std::vector<double> demand;       ///< per task (empty: 0)
  std::vector<double> service;      ///< per task, added to its route's length (empty: 0)
  bool closed = false;              ///< routes return to their depot
  double sum_weight = 1;
  double max_weight = 0;            ///< lambda
  std::vector<std::vector<int>> warm_start;  ///< per vehicle, task nodes in order (empty: none)
};

struct Options {
  double budget_ms = 50;            ///< wall time (0: no limit)
  std::uint64_t max_iterations = 0; ///< ruin-and-recreate rounds at most (0: no limit; with budget 0: none)
  int neighbours = 20;
  int exact_max_tasks = 7;          ///< enumerate exactly up to this many tasks (with at most 3 vehicles)
  std::uint64_t seed = 1;
};

struct Solution {
  std::vector<std::vector<int>> routes;  ///< per vehicle: task nodes in visiting order (depot not listed)
  std::vector<double> lengths;           ///< L_k
  double sum = 0, max = 0, objective = 0;
  bool exact = false;
  std::vector<int> unassigned;           ///< tasks no vehicle could take within capacity / length
  std::uint64_t iterations = 0;
  double milliseconds = 0;
};

/// The mTSP of a single-depot instance (TSPLIB style): `robots` closed tours from node `depot`
/// covering every other node, min-max (the longest tour; a 1e-6 weight on the sum breaks ties)
/// or min-sum.
Problem MtspProblem(const tsp::CostMatrix& costs, int robots, bool minmax, int depot = 0);

/// Checks sizes, ids, weights and demands; solves. Infeasible tasks come back in `unassigned`.
Result<Solution> Solve(const Problem& problem, const Options& options = {});

/// L_k of one route under the problem's rules.
double RouteLength(const Problem& problem, int vehicle, const std::vector<int>& route);

}  // namespace cairn::mdvrp
