// Symmetric TSP over a cost matrix: a closed tour, or a path from a fixed start (to a fixed end,
// or ending anywhere), which is what local planning needs (robot -> viewpoints -> exit).
//
// Small instances (up to exact_max_nodes) are solved exactly by Held-Karp dynamic programming.
// Larger ones: nearest-neighbour construction, then local search with 2-opt and Or-opt (segments
// of 1-3 places moved, either orientation) over K-nearest-neighbour candidate lists with
// don't-look bits, then iterated local search: a segment-local double-bridge kick, local search
// from the kicked places, kept when not worse. Paths are solved as tours through one extra place
// joined at cost 0 to the fixed ends and at a large constant cost to every other place, so every
// move works on both.
//
// Deterministic for a given seed when it stops on max_kicks; with a time budget the number of
// kicks (and so the tour) depends on the machine.
#pragma once

#include <cstdint>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/tsp/cost_matrix.hpp"

namespace cairn::tsp {

struct TspProblem {
  int start = -1;  ///< -1: a closed tour; else the path's first place
  int end = -1;    ///< with start: the path's last place (-1: wherever it is cheapest to stop)
};

struct TspOptions {
  double budget_ms = 5;            ///< wall time for the iterated local search (0: no limit)
  std::uint64_t max_kicks = 0;     ///< kicks at most (0: no limit); budget_ms 0 with 0 here means no kicks
  int neighbours = 10;             ///< candidate-list length
  int exact_max_nodes = 12;        ///< Held-Karp up to this many places
  std::uint64_t seed = 1;
};

struct TspResult {
  std::vector<int> order;   ///< every place once; a path starts at start (and ends at end)
  double cost = 0;          ///< closed: including the return edge; path: without one
  bool exact = false;       ///< solved by Held-Karp (optimal)
  std::uint64_t kicks = 0;  ///< ILS kicks tried
  double milliseconds = 0;
};

/// Errors: a start or end outside the matrix, an end without a start, start == end.
Result<TspResult> SolveTsp(const CostMatrix& costs, const TspProblem& problem = {}, const TspOptions& options = {});

/// The cost of `order` (closed adds the return to the first place).
double TourCost(const CostMatrix& costs, const std::vector<int>& order, bool closed);

}  // namespace cairn::tsp
