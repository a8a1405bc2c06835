#include "cairn/pose_graph/consistency.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <unordered_map>

namespace cairn::pose_graph {
namespace {

// Chains of odometry edges: per node, its chain and the cumulative variances along it (so the
// segment between two nodes has the difference).
struct Chains {
  struct At {
    std::size_t chain = 0;
    double var_t = 0;  ///< summed mean translation variance of the odometry steps from the chain start [m^2]
    double var_r = 0;  ///< ... rotation [rad^2]
    double length = 0; ///< path length from the chain start [m]
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< dead reckoning from the chain start
  };
  std::unordered_map<NodeId, At> at;
};

Chains BuildChains(const PoseGraph& g) {
  // Odometry adjacency; walk each chain from its first node (no incoming odometry edge).
  std::unordered_map<NodeId, const Edge*> next;
  std::unordered_map<NodeId, int> incoming;
  for (const Edge& e : g.edges) {
    if (e.kind != EdgeKind::kOdometry) continue;
    next[e.from] = &e;
    ++incoming[e.to];
  }
  Chains c;
  std::size_t chain = 0;
  for (const auto& [id, T] : g.nodes) {
    if (incoming.count(id) || c.at.count(id)) continue;
    Chains::At a{chain, 0, 0, 0, Eigen::Isometry3d::Identity()};
    NodeId cur = id;
    c.at[cur] = a;
    for (auto it = next.find(cur); it != next.end() && !c.at.count(it->second->to); it = next.find(cur)) {
      const Edge& e = *it->second;
      const geometry::Matrix6d cov = e.information.inverse();
      a.var_t += cov.topLeftCorner<3, 3>().trace() / 3.0;
      a.var_r += cov.bottomRightCorner<3, 3>().trace() / 3.0;
      a.length += e.T_from_to.translation().norm();
      a.pose = a.pose * e.T_from_to;
      cur = e.to;
      c.at[cur] = a;
    }
    ++chain;
  }
  // Nodes on odometry cycles (no start) become chains of their own.
  for (const auto& [id, T] : g.nodes) {
    if (!c.at.count(id)) c.at[id] = {chain++, 0, 0, 0, Eigen::Isometry3d::Identity()};
  }
  return c;
}

// Covariance of the relative pose between two nodes of one chain, from the segment between them.
geometry::Matrix6d SegmentCovariance(const Chains::At& a, const Chains::At& b, double lever) {
  const double vt = std::abs(b.var_t - a.var_t), vr = std::abs(b.var_r - a.var_r), len = std::abs(b.length - a.length);
  geometry::Matrix6d S = geometry::Matrix6d::Zero();
  // Heading noise over a segment of length L moves its end by ~ L * dtheta, on average L^2 vr / 3.
  S.diagonal().head<3>().setConstant(vt + lever * vr * len * len / 3.0);
  S.diagonal().tail<3>().setConstant(vr);
  return S;
}

// Maximum clique by branch and bound (Carraghan-Pardalos order, colour-free bound), falling back
// to the greedy answer when the branch budget runs out.
std::vector<int> MaxClique(const std::vector<std::vector<bool>>& adj, std::size_t budget) {
  const int n = static_cast<int>(adj.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::vector<int> degree(n, 0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) degree[i] += adj[i][j];
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) { return degree[a] != degree[b] ? degree[a] > degree[b] : a < b; });
  std::vector<int> best;
  {  // greedy seed
    for (int v : order) {
      if (std::all_of(best.begin(), best.end(), [&](int u) { return adj[u][v]; })) best.push_back(v);
    }
  }
  std::size_t branches = 0;
  std::vector<int> current;
  auto expand = [&](auto& self, std::vector<int>& candidates) -> void {
    while (!candidates.empty()) {
      if (current.size() + candidates.size() <= best.size() || ++branches > budget) return;
      const int v = candidates.back();
      candidates.pop_back();
      std::vector<int> next;
      for (int u : candidates) {
        if (adj[v][u]) next.push_back(u);
      }
      current.push_back(v);
      if (next.empty()) {
        if (current.size() > best.size()) best = current;
      } else {
        self(self, next);
      }
      current.pop_back();
    }
  };
  std::vector<int> all(order.rbegin(), order.rend());  // pop_back takes the highest degree first
  expand(expand, all);
  std::sort(best.begin(), best.end());
  return best;
}

}  // namespace

ConsistencyResult ConsistentLoops(const PoseGraph& g, const ConsistencyOptions& o) {
  const Chains chains = BuildChains(g);
  // Loops grouped by their (ordered) pair of chains; each oriented so `from` is on the first chain.
  struct Loop {
    std::size_t edge;
    NodeId a, b;
    Eigen::Isometry3d T_ab;
    geometry::Matrix6d cov;
  };
  std::map<std::pair<std::size_t, std::size_t>, std::vector<Loop>> groups;
  ConsistencyResult result;
  for (std::size_t i = 0; i < g.edges.size(); ++i) {
    const Edge& e = g.edges[i];
    if (e.kind != EdgeKind::kLoop) continue;
    std::size_t ca = chains.at.at(e.from).chain, cb = chains.at.at(e.to).chain;
    Loop l{i, e.from, e.to, e.T_from_to, e.information.inverse()};
    if (ca > cb) {
      std::swap(ca, cb);
      std::swap(l.a, l.b);
      l.T_ab = e.T_from_to.inverse();
      const geometry::Matrix6d Ad = geometry::Adjoint(e.T_from_to);  // covariance of the inverse
      l.cov = Ad * l.cov * Ad.transpose();
    }
    groups[{ca, cb}].push_back(l);
  }
  result.groups = groups.size();
  auto odom = [&](NodeId from, NodeId to) {
    return Eigen::Isometry3d(chains.at.at(from).pose.inverse() * chains.at.at(to).pose);
  };
  auto consistent = [&](const Eigen::Isometry3d& cycle, const geometry::Matrix6d& cov) {
    const geometry::Vector6d xi = geometry::Log(cycle);
    return xi.dot(cov.ldlt().solve(xi)) < o.chi2;
  };
  for (auto& [pair, loops] : groups) {
    const bool intra = pair.first == pair.second;
    std::vector<bool> alive(loops.size(), true);
    if (intra) {
      // Alone: T_ab must match the odometry from a to b.
      for (std::size_t k = 0; k < loops.size(); ++k) {
        const Loop& l = loops[k];
        const Eigen::Isometry3d cycle = l.T_ab.inverse() * odom(l.a, l.b);
        alive[k] = consistent(cycle, l.cov + SegmentCovariance(chains.at.at(l.a), chains.at.at(l.b), o.rotation_lever));
      }
    }
    // Pairwise: T_a1b1 * odom(b1 -> b2) * T_a2b2^-1 * odom(a2 -> a1) = I.
    const std::size_t n = loops.size();
    std::vector<std::vector<bool>> adj(n, std::vector<bool>(n, false));
    for (std::size_t p = 0; p < n; ++p) {
      if (!alive[p]) continue;
      for (std::size_t q = p + 1; q < n; ++q) {
        if (!alive[q]) continue;
        const Loop &l1 = loops[p], &l2 = loops[q];
        const Eigen::Isometry3d cycle = l1.T_ab * odom(l1.b, l2.b) * l2.T_ab.inverse() * odom(l2.a, l1.a);
        const geometry::Matrix6d cov = l1.cov + l2.cov + SegmentCovariance(chains.at.at(l1.a), chains.at.at(l2.a), o.rotation_lever) +
                                       SegmentCovariance(chains.at.at(l1.b), chains.at.at(l2.b), o.rotation_lever);
        adj[p][q] = adj[q][p] = consistent(cycle, cov);
      }
    }
    std::vector<int> clique;
    if (intra) {
      // Within one trajectory each loop that agrees with the odometry stands on its own; the clique
      // only settles conflicts among them.
      std::vector<int> idx;
      for (std::size_t k = 0; k < n; ++k) {
        if (alive[k]) idx.push_back(static_cast<int>(k));
      }
      std::vector<std::vector<bool>> sub(idx.size(), std::vector<bool>(idx.size(), false));
      for (std::size_t p = 0; p < idx.size(); ++p) {
        for (std::size_t q = 0; q < idx.size(); ++q) sub[p][q] = adj[idx[p]][idx[q]];
      }
      for (int k : MaxClique(sub, o.max_branches)) clique.push_back(idx[k]);
      if (clique.size() < 2) {
        clique.clear();
        for (int k : idx) clique.push_back(k);  // nothing to compare them with: the unary test decides
      }
    } else {
      clique = MaxClique(adj, o.max_branches);
      if (clique.size() < o.min_clique) clique.clear();
    }
    std::vector<bool> keep(n, false);
    for (int k : clique) keep[k] = true;
    for (std::size_t k = 0; k < n; ++k) (keep[k] ? result.kept : result.rejected).push_back(loops[k].edge);
  }
  std::sort(result.kept.begin(), result.kept.end());
  std::sort(result.rejected.begin(), result.rejected.end());
  return result;
}

}  // namespace cairn::pose_graph
