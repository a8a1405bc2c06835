#include "cairn/topo/graph_distances.hpp"

#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace cairn::topo {

GraphDistances::GraphDistances(const FusedGraph& graph) {
  const int n = graph.node_capacity();
  alive_.resize(static_cast<std::size_t>(n));
  first_.reserve(static_cast<std::size_t>(n) + 1);
  first_.push_back(0);
  for (int u = 0; u < n; ++u) {
    alive_[static_cast<std::size_t>(u)] = graph.Alive(u) ? 1 : 0;
    for (const auto& [v, c] : graph.Adjacent(u)) {
      to_.push_back(v);
      cost_.push_back(c);
    }
    first_.push_back(static_cast<std::uint32_t>(to_.size()));
  }
}

std::vector<double> GraphDistances::From(int from, const std::vector<int>& targets) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::size_t n = alive_.size();
  std::vector<double> out(targets.size(), kInf);
  if (from < 0 || static_cast<std::size_t>(from) >= n || !alive_[static_cast<std::size_t>(from)]) return out;
  // Targets still to settle, counted once each however often they are asked for.
  std::vector<std::uint8_t> wanted(n, 0);
  std::size_t left = 0;
  for (const int t : targets) {
    if (t < 0 || static_cast<std::size_t>(t) >= n || wanted[static_cast<std::size_t>(t)]) continue;
    wanted[static_cast<std::size_t>(t)] = 1;
    ++left;
  }
  std::vector<double> d(n, kInf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  d[static_cast<std::size_t>(from)] = 0;
  open.push({0.0, from});
  while (!open.empty() && left > 0) {
    const auto [du, u] = open.top();
    open.pop();
    const std::size_t su = static_cast<std::size_t>(u);
    if (du > d[su]) continue;
    if (wanted[su]) {
      wanted[su] = 0;
      --left;
    }
    for (std::uint32_t e = first_[su]; e < first_[su + 1]; ++e) {
      const std::size_t v = static_cast<std::size_t>(to_[e]);
      if (du + cost_[e] < d[v]) {
        d[v] = du + cost_[e];
        open.push({d[v], to_[e]});
      }
    }
  }
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const int t = targets[i];
    if (t >= 0 && static_cast<std::size_t>(t) < n) out[i] = d[static_cast<std::size_t>(t)];
  }
  return out;
}

}  // namespace cairn::topo
