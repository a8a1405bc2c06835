// The team's topological graph as one robot knows it: its own deltas and its peers', fused by
// the paper's Algorithm 1. An incoming vertex is placed through its anchor keyframe's current
// estimate in this robot's replicated pose graph; if a node lies within merge_radius_m the
// vertex becomes another name of that node (no duplicate), else it becomes a node. An incoming
// edge joins the nodes of its endpoints unless it exists or the collision check (against this
// robot's own map, where it has one) refuses it.
//
// Deltas are applied per robot in sequence order: a later one waits until the gap is filled
// (MissingRanges says what to ask for), a repeated one is ignored, and one whose anchors are not
// yet known (the keyframe's odometry is still on its way) waits for them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "cairn/topo/spatial_hash.hpp"
#include "cairn/topo/subgraph.hpp"

namespace cairn::topo {

struct FusionConfig {
  double merge_radius_m = 0.6;  ///< vertices closer than this are one place
};

/// Current estimate of keyframe k of robot r in this robot's map frame.
using AnchorPose = std::function<std::optional<Eigen::Isometry3d>(const std::string& robot, std::uint32_t keyframe)>;
/// Whether the straight segment between two points is free in this robot's own map (true where
/// it knows nothing: the sender checked against its map).
using EdgeCheck = std::function<bool(const Eigen::Vector3d& a, const Eigen::Vector3d& b)>;

struct FusionStats {
  std::size_t deltas = 0, duplicates = 0, waiting = 0;
  std::size_t vertices_added = 0, vertices_merged = 0, vertices_moved = 0, vertices_removed = 0;
  std::size_t edges_added = 0, edges_existing = 0, edges_blocked = 0, edges_bad = 0, edges_removed = 0;
  std::size_t edges_cut = 0;  ///< by Cut: edges this robot's local plans found blocked
};

struct GraphPath {
  std::vector<int> nodes;
  double cost = 0;
};

class FusedGraph {
 public:
  explicit FusedGraph(FusionConfig config = {});

  /// Offers a delta of `robot`; applies it and any waiting successors that become ready.
  void Offer(const std::string& robot, const SubgraphDelta& delta, const AnchorPose& anchors, const EdgeCheck& check);
  /// Retries deltas that waited for anchors (call when keyframe odometry arrives).
  void Retry(const AnchorPose& anchors, const EdgeCheck& check);
  /// Re-places every node from its anchor (call after the pose graph changes).
  void Refresh(const AnchorPose& anchors);

  /// Per robot, the sequence ranges [from, to] it has not applied although later ones came.
  std::vector<std::pair<std::string, std::pair<std::uint64_t, std::uint64_t>>> MissingRanges() const;
  /// Per robot whose next delta came but waits for its anchors' keyframes, the range [from, to] of
  /// the deltas that came in sequence from it and wait (behind it, or for their own anchors).
  std::vector<std::pair<std::string, std::pair<std::uint64_t, std::uint64_t>>> WaitingForAnchors() const;
  std::uint64_t LastApplied(const std::string& robot) const;

  int Nearest(const Eigen::Vector3d& p, double max_distance_m) const;  ///< node or -1
  /// The nearest node with an edge, or -1: where a robot or a task joins the graph (an isolated
  /// node, e.g. one whose edges a refusal cut, leads nowhere).
  int NearestConnected(const Eigen::Vector3d& p, double max_distance_m) const;
  /// Alive nodes with an edge within max_distance_m of p in x-y, in no particular order.
  std::vector<int> ConnectedWithinXy(const Eigen::Vector3d& p, double max_distance_m) const;
  /// Node of a robot's vertex, or -1.
  int NodeOf(const std::string& robot, std::uint32_t vertex) const;
  std::optional<GraphPath> ShortestPath(int from, int to) const;  ///< A*
  /// Removes the edge between two nodes (here only: what this robot's map shows blocks it); false
  /// when there is none. A later delta that brings the edge again joins the nodes again.
  bool Cut(int a, int b);
  /// Path costs from one node to every node (inf where unreachable), Dijkstra.
  std::vector<double> Distances(int from) const;
  /// Per node (node_capacity() of them), its connected component, numbered from 0 in node order;
  /// -1 for a dead node.
  std::vector<int> Components() const;

  std::size_t node_count() const { return alive_; }
  std::size_t edge_count() const;
  bool Alive(int node) const { return node >= 0 && node < static_cast<int>(nodes_.size()) && nodes_[static_cast<std::size_t>(node)].alive; }
  const Eigen::Vector3d& Position(int node) const { return nodes_[static_cast<std::size_t>(node)].position; }
  const std::unordered_map<int, double>& Adjacent(int node) const { return nodes_[static_cast<std::size_t>(node)].adjacent; }
  int node_capacity() const { return static_cast<int>(nodes_.size()); }
  /// The robot and vertex id that place a node (its first name), if it is alive.
  std::optional<std::pair<std::string, std::uint32_t>> FirstMember(int node) const {
    if (!Alive(node)) return std::nullopt;
    const Member& m = nodes_[static_cast<std::size_t>(node)].members.front();
    return std::pair{m.robot, m.vertex.id};
  }
  const FusionStats& stats() const { return stats_; }

 private:
  struct Member {
    std::string robot;
    TopoVertex vertex;
  };
  struct Node {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    std::vector<Member> members;  ///< first one places the node
    std::unordered_map<int, double> adjacent;
    bool alive = true;
  };
  struct RobotLog {
    std::uint64_t applied = 0;
    std::map<std::uint64_t, SubgraphDelta> waiting;
  };
  bool Ready(const std::string& robot, const SubgraphDelta& d, const AnchorPose& anchors) const;
  void Apply(const std::string& robot, const SubgraphDelta& d, const AnchorPose& anchors, const EdgeCheck& check);
  void Drain(const std::string& robot, const AnchorPose& anchors, const EdgeCheck& check);
  void RemoveMember(int node, const std::string& robot, std::uint32_t vertex);
  static std::uint64_t Name(std::size_t robot_index, std::uint32_t vertex) { return (static_cast<std::uint64_t>(robot_index) << 32) | vertex; }
  std::size_t RobotIndex(const std::string& robot);

  FusionConfig config_;
  std::vector<Node> nodes_;
  std::size_t alive_ = 0;
  std::unordered_map<std::uint64_t, int> node_of_;  ///< (robot index, vertex) -> node
  std::map<std::string, std::size_t> robot_index_;
  std::map<std::string, RobotLog> logs_;
  SpatialHash hash_;
  FusionStats stats_;
};

}  // namespace cairn::topo
