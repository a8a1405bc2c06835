// The robot's own sparse topological graph (paper Sec. III-C) and its incremental deltas.
//
// Vertices sit on a lattice of vertex_spacing_m in the map frame, where the robot's footprint is
// traversable; each is anchored to the keyframe current when it was made (an offset in that
// keyframe's frame), so a pose-graph correction moves it with the keyframe. Edges join vertices
// up to edge_max_m apart whose segment keeps the footprint traversable and the robot's cylinder
// free of occupied voxels (FCL). Every update inside the L x L horizon yields a delta: new
// vertices, new edges, vertices and edges that are no longer valid (a vertex goes when its
// ground is seen blocked, not when it is unknown or cut off from the robot for now). Deltas are numbered from 1
// without gaps, so a peer that missed some can ask for them again.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <optional>
#include <unordered_map>
#include <vector>

#include "cairn/collision/collision.hpp"
#include "cairn/topo/traversability.hpp"
#include "cairn/topo/voxel_map.hpp"

namespace cairn::topo {

struct TopoVertex {
  std::uint32_t id = 0;
  std::uint32_t anchor_keyframe = 0;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< in the anchor keyframe's frame [m]
};

struct TopoEdge {
  std::uint32_t a = 0, b = 0;
  double cost = 0;  ///< [m]
};

struct SubgraphDelta {
  std::uint64_t seq = 0;       ///< per robot, from 1
  std::uint32_t keyframe = 0;  ///< the keyframe whose update produced it
  std::vector<TopoVertex> vertices;
  std::vector<TopoEdge> edges;
  std::vector<std::uint32_t> removed;    ///< vertices no longer traversable (their edges go too)
  std::vector<TopoEdge> removed_edges;   ///< edges now blocked between vertices that stay

  bool empty() const { return vertices.empty() && edges.empty() && removed.empty() && removed_edges.empty(); }
};

struct SubgraphConfig {
  double vertex_spacing_m = 1.0;  ///< lattice pitch [m]
  double edge_max_m = 1.5;        ///< longest edge (the lattice diagonal fits) [m]
  double horizon_m = 40.0;        ///< L: side of the square around the robot that is updated [m]
  /// A vertex or an edge goes only when it is seen blocked from at most this far (the keyframe's
  /// distance to it) [m]; 0: anywhere in the horizon. The grid's heights at range are the means of
  /// a few hits from keyframes whose small tilt errors differ (0.2 degrees is 7 cm at 20 m against
  /// a 4 cm step test): flat ground seen from afar reads as steps and obstacles in rings, and
  /// removing what was built on it from near split the graph.
  double removal_radius_m = 10.0;
  /// Footprint radius, body height, and the clearance below which FCL ignores voxels: the ground
  /// voxel under a vertex reaches up to one voxel above the ground, so the clearance is a step
  /// plus a voxel; lower things are the traversability grid's to refuse.
  collision::RobotShape robot{0.35, 0.8, 0.3};
};

/// Current pose of one of the robot's own keyframes in the map frame.
using KeyframePose = std::function<std::optional<Eigen::Isometry3d>(std::uint32_t keyframe)>;

class SubgraphBuilder {
 public:
  explicit SubgraphBuilder(SubgraphConfig config = {});

  /// Updates the graph in the horizon around `T_map_keyframe` (the keyframe's current estimate)
  /// from the map and its traversability grid (which must cover the horizon), and returns what
  /// changed. `poses` places earlier vertices.
  SubgraphDelta Update(std::uint32_t keyframe, const Eigen::Isometry3d& T_map_keyframe, const VoxelMap& map, const TraversabilityGrid& grid,
                       const KeyframePose& poses);

  /// Re-applies a stored delta (recovery after a restart); deltas must come in order.
  void Apply(const SubgraphDelta& delta);

  std::size_t vertex_count() const { return vertices_.size(); }
  std::size_t edge_count() const;
  std::uint64_t last_seq() const { return seq_; }
  const std::unordered_map<std::uint32_t, TopoVertex>& vertices() const { return vertices_; }
  /// Neighbours of a vertex with edge costs.
  const std::unordered_map<std::uint32_t, double>& Adjacent(std::uint32_t v) const;
  const SubgraphConfig& config() const { return config_; }

 private:
  SubgraphConfig config_;
  std::unordered_map<std::uint32_t, TopoVertex> vertices_;
  std::unordered_map<std::uint32_t, std::unordered_map<std::uint32_t, double>> adjacency_;
  std::uint32_t next_id_ = 0;
  std::uint64_t seq_ = 0;
};

}  // namespace cairn::topo
