// Shortest-path costs over a snapshot of the fused graph, for the many one-to-many queries of
// one allocation (from every robot and every task to every other). The snapshot's adjacency is
// contiguous (compressed rows), and a query stops as soon as the nodes it asks for are settled:
// Dijkstra's settled costs are final, so the answers are those of FusedGraph::Distances.
#pragma once

#include <cstdint>
#include <vector>

#include "cairn/topo/fused_graph.hpp"

namespace cairn::topo {

class GraphDistances {
 public:
  /// Copies the graph's edges (the graph may change afterwards; the snapshot does not).
  explicit GraphDistances(const FusedGraph& graph);

  /// Path costs from node `from` to each of `targets` (infinity where a target is unreachable,
  /// not a node of the graph, or `from` is not alive).
  std::vector<double> From(int from, const std::vector<int>& targets) const;

 private:
  std::vector<std::uint8_t> alive_;
  std::vector<std::uint32_t> first_;  ///< node n's edges are [first_[n], first_[n + 1])
  std::vector<std::int32_t> to_;
  std::vector<double> cost_;
};

}  // namespace cairn::topo
