#include "cairn/topo/fused_graph.hpp"

#include <algorithm>
#include <limits>
#include <queue>

namespace cairn::topo {
namespace {
const double kInf = std::numeric_limits<double>::infinity();
}

FusedGraph::FusedGraph(FusionConfig config) : config_(config), hash_(std::max(0.1, config.merge_radius_m)) {}

std::size_t FusedGraph::RobotIndex(const std::string& robot) {
  const auto [it, fresh] = robot_index_.try_emplace(robot, robot_index_.size());
  return it->second;
}

std::size_t FusedGraph::edge_count() const {
  std::size_t n = 0;
  for (const Node& node : nodes_) n += node.alive ? node.adjacent.size() : 0;
  return n / 2;
}

bool FusedGraph::Cut(int a, int b) {
  if (!Alive(a) || !Alive(b) || a == b || !nodes_[static_cast<std::size_t>(a)].adjacent.erase(b)) return false;
  nodes_[static_cast<std::size_t>(b)].adjacent.erase(a);
  ++stats_.edges_cut;
  return true;
}

std::uint64_t FusedGraph::LastApplied(const std::string& robot) const {
  const auto it = logs_.find(robot);
  return it == logs_.end() ? 0 : it->second.applied;
}

int FusedGraph::NodeOf(const std::string& robot, std::uint32_t vertex) const {
  const auto r = robot_index_.find(robot);
  if (r == robot_index_.end()) return -1;
  const auto it = node_of_.find(Name(r->second, vertex));
  return it == node_of_.end() ? -1 : it->second;
}

void FusedGraph::Offer(const std::string& robot, const SubgraphDelta& delta, const AnchorPose& anchors, const EdgeCheck& check) {
  RobotLog& log = logs_[robot];
  if (delta.seq <= log.applied || log.waiting.count(delta.seq)) {
    ++stats_.duplicates;
    return;
  }
  log.waiting.emplace(delta.seq, delta);
  Drain(robot, anchors, check);
}

void FusedGraph::Retry(const AnchorPose& anchors, const EdgeCheck& check) {
  for (auto& [robot, log] : logs_) Drain(robot, anchors, check);
}

bool FusedGraph::Ready(const std::string& robot, const SubgraphDelta& d, const AnchorPose& anchors) const {
  for (const TopoVertex& v : d.vertices) {
    if (!anchors(robot, v.anchor_keyframe)) return false;
  }
  return true;
}

void FusedGraph::Drain(const std::string& robot, const AnchorPose& anchors, const EdgeCheck& check) {
  RobotLog& log = logs_[robot];
  while (!log.waiting.empty() && log.waiting.begin()->first == log.applied + 1 && Ready(robot, log.waiting.begin()->second, anchors)) {
    Apply(robot, log.waiting.begin()->second, anchors, check);
    log.waiting.erase(log.waiting.begin());
    ++log.applied;
  }
  stats_.waiting = 0;
  for (const auto& [r, l] : logs_) stats_.waiting += l.waiting.size();
}

std::vector<std::pair<std::string, std::pair<std::uint64_t, std::uint64_t>>> FusedGraph::MissingRanges() const {
  std::vector<std::pair<std::string, std::pair<std::uint64_t, std::uint64_t>>> out;
  for (const auto& [robot, log] : logs_) {
    std::uint64_t next = log.applied + 1;
    for (const auto& [seq, d] : log.waiting) {
      if (seq > next) out.push_back({robot, {next, seq - 1}});
      next = seq + 1;
    }
  }
  return out;
}

std::vector<std::pair<std::string, std::pair<std::uint64_t, std::uint64_t>>> FusedGraph::WaitingForAnchors() const {
  std::vector<std::pair<std::string, std::pair<std::uint64_t, std::uint64_t>>> out;
  for (const auto& [robot, log] : logs_) {
    if (log.waiting.empty() || log.waiting.begin()->first != log.applied + 1) continue;
    std::uint64_t last = log.applied;
    for (const auto& [seq, d] : log.waiting) {
      if (seq != last + 1) break;
      last = seq;
    }
    out.push_back({robot, {log.applied + 1, last}});
  }
  return out;
}

void FusedGraph::RemoveMember(int node, const std::string& robot, std::uint32_t vertex) {
  Node& n = nodes_[static_cast<std::size_t>(node)];
  const auto it = std::find_if(n.members.begin(), n.members.end(), [&](const Member& m) { return m.robot == robot && m.vertex.id == vertex; });
  if (it == n.members.end()) return;
  n.members.erase(it);
  node_of_.erase(Name(robot_index_.at(robot), vertex));
  ++stats_.vertices_removed;
  if (!n.members.empty()) return;
  for (const auto& [other, cost] : n.adjacent) nodes_[static_cast<std::size_t>(other)].adjacent.erase(node);
  n.adjacent.clear();
  n.alive = false;
  hash_.Erase(static_cast<std::uint32_t>(node), n.position);
  --alive_;
}

void FusedGraph::Apply(const std::string& robot, const SubgraphDelta& d, const AnchorPose& anchors, const EdgeCheck& check) {
  ++stats_.deltas;
  const std::size_t ri = RobotIndex(robot);
  const auto at = [&](std::uint32_t id) -> const Eigen::Vector3d& { return nodes_[id].position; };
  for (std::uint32_t id : d.removed) {
    const auto it = node_of_.find(Name(ri, id));
    if (it != node_of_.end()) RemoveMember(it->second, robot, id);
  }
  for (const TopoVertex& v : d.vertices) {
    const Eigen::Vector3d p = *anchors(robot, v.anchor_keyframe) * v.offset;
    const auto known = node_of_.find(Name(ri, v.id));
    if (known != node_of_.end()) {  // the sender re-anchored it
      Node& n = nodes_[static_cast<std::size_t>(known->second)];
      for (Member& m : n.members) {
        if (m.robot == robot && m.vertex.id == v.id) m.vertex = v;
      }
      if (n.members.front().robot == robot && n.members.front().vertex.id == v.id) {
        hash_.Erase(static_cast<std::uint32_t>(known->second), n.position);
        n.position = p;
        hash_.Insert(static_cast<std::uint32_t>(known->second), p);
      }
      ++stats_.vertices_moved;
      continue;
    }
    const std::int64_t near = hash_.Nearest(p, config_.merge_radius_m, at);
    if (near >= 0) {
      nodes_[static_cast<std::size_t>(near)].members.push_back({robot, v});
      node_of_[Name(ri, v.id)] = static_cast<int>(near);
      ++stats_.vertices_merged;
      continue;
    }
    const int id = static_cast<int>(nodes_.size());
    Node n;
    n.position = p;
    n.members.push_back({robot, v});
    nodes_.push_back(std::move(n));
    node_of_[Name(ri, v.id)] = id;
    hash_.Insert(static_cast<std::uint32_t>(id), p);
    ++alive_;
    ++stats_.vertices_added;
  }
  for (const TopoEdge& e : d.removed_edges) {
    const int a = NodeOf(robot, e.a), b = NodeOf(robot, e.b);
    if (a < 0 || b < 0 || a == b || !nodes_[static_cast<std::size_t>(a)].adjacent.count(b)) continue;
    nodes_[static_cast<std::size_t>(a)].adjacent.erase(b);
    nodes_[static_cast<std::size_t>(b)].adjacent.erase(a);
    ++stats_.edges_removed;
  }
  for (const TopoEdge& e : d.edges) {
    const int a = NodeOf(robot, e.a), b = NodeOf(robot, e.b);
    if (a < 0 || b < 0) {
      ++stats_.edges_bad;
      continue;
    }
    if (a == b) continue;
    Node& na = nodes_[static_cast<std::size_t>(a)];
    if (na.adjacent.count(b)) {
      ++stats_.edges_existing;
      continue;
    }
    Node& nb = nodes_[static_cast<std::size_t>(b)];
    if (check && !check(na.position, nb.position)) {
      ++stats_.edges_blocked;
      continue;
    }
    const double cost = (na.position - nb.position).norm();
    na.adjacent[b] = cost;
    nb.adjacent[a] = cost;
    ++stats_.edges_added;
  }
}

void FusedGraph::Refresh(const AnchorPose& anchors) {
  hash_.Clear();
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    Node& n = nodes_[i];
    if (!n.alive) continue;
    const Member& m = n.members.front();
    if (const auto T = anchors(m.robot, m.vertex.anchor_keyframe)) n.position = *T * m.vertex.offset;
    hash_.Insert(static_cast<std::uint32_t>(i), n.position);
  }
  for (Node& n : nodes_) {
    for (auto& [other, cost] : n.adjacent) cost = (n.position - nodes_[static_cast<std::size_t>(other)].position).norm();
  }
}

int FusedGraph::Nearest(const Eigen::Vector3d& p, double max_distance_m) const {
  const auto at = [&](std::uint32_t id) -> const Eigen::Vector3d& { return nodes_[id].position; };
  return static_cast<int>(hash_.Nearest(p, max_distance_m, at));
}

std::vector<int> FusedGraph::ConnectedWithinXy(const Eigen::Vector3d& p, double max_distance_m) const {
  const auto at = [&](std::uint32_t id) -> const Eigen::Vector3d& { return nodes_[id].position; };
  std::vector<int> out;
  for (std::uint32_t id : hash_.WithinXy(p, max_distance_m, at)) {
    const int n = static_cast<int>(id);
    if (Alive(n) && !Adjacent(n).empty()) out.push_back(n);
  }
  return out;
}

int FusedGraph::NearestConnected(const Eigen::Vector3d& p, double max_distance_m) const {
  const int n = Nearest(p, max_distance_m);
  if (n < 0 || !Adjacent(n).empty()) return n;
  // Rare (the nearest node is isolated): every node in reach.
  int best = -1;
  double best_d = max_distance_m;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (!nodes_[i].alive || nodes_[i].adjacent.empty()) continue;
    const double d = (nodes_[i].position - p).norm();
    if (d <= best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

std::optional<GraphPath> FusedGraph::ShortestPath(int from, int to) const {
  if (!Alive(from) || !Alive(to)) return std::nullopt;
  const Eigen::Vector3d& goal = Position(to);
  std::vector<double> g(nodes_.size(), kInf);
  std::vector<int> parent(nodes_.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  g[static_cast<std::size_t>(from)] = 0;
  open.push({(Position(from) - goal).norm(), from});
  while (!open.empty()) {
    const auto [f, u] = open.top();
    open.pop();
    if (u == to) break;
    if (f - (Position(u) - goal).norm() > g[static_cast<std::size_t>(u)] + 1e-9) continue;  // stale
    for (const auto& [v, c] : Adjacent(u)) {
      const double nd = g[static_cast<std::size_t>(u)] + c;
      if (nd < g[static_cast<std::size_t>(v)]) {
        g[static_cast<std::size_t>(v)] = nd;
        parent[static_cast<std::size_t>(v)] = u;
        open.push({nd + (Position(v) - goal).norm(), v});
      }
    }
  }
  if (g[static_cast<std::size_t>(to)] == kInf) return std::nullopt;
  GraphPath path;
  path.cost = g[static_cast<std::size_t>(to)];
  for (int v = to; v >= 0; v = parent[static_cast<std::size_t>(v)]) path.nodes.push_back(v);
  std::reverse(path.nodes.begin(), path.nodes.end());
  return path;
}

std::vector<double> FusedGraph::Distances(int from) const {
  std::vector<double> d(nodes_.size(), kInf);
  if (!Alive(from)) return d;
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  d[static_cast<std::size_t>(from)] = 0;
  open.push({0.0, from});
  while (!open.empty()) {
    const auto [du, u] = open.top();
    open.pop();
    if (du > d[static_cast<std::size_t>(u)]) continue;
    for (const auto& [v, c] : Adjacent(u)) {
      if (du + c < d[static_cast<std::size_t>(v)]) {
        d[static_cast<std::size_t>(v)] = du + c;
        open.push({du + c, v});
      }
    }
  }
  return d;
}

std::vector<int> FusedGraph::Components() const {
  std::vector<int> component(nodes_.size(), -1);
  int next = 0;
  std::vector<int> stack;
  for (int n = 0; n < node_capacity(); ++n) {
    if (!Alive(n) || component[static_cast<std::size_t>(n)] >= 0) continue;
    component[static_cast<std::size_t>(n)] = next;
    stack.assign(1, n);
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      for (const auto& [m, cost] : Adjacent(k)) {
        if (!Alive(m) || component[static_cast<std::size_t>(m)] >= 0) continue;
        component[static_cast<std::size_t>(m)] = next;
        stack.push_back(m);
      }
    }
    ++next;
  }
  return component;
}

}  // namespace cairn::topo
