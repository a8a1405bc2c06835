#include "cairn/topo/subgraph.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "cairn/topo/spatial_hash.hpp"

namespace cairn::topo {

SubgraphBuilder::SubgraphBuilder(SubgraphConfig config) : config_(config) {}

std::size_t SubgraphBuilder::edge_count() const {
  std::size_t n = 0;
  for (const auto& [v, adj] : adjacency_) n += adj.size();
  return n / 2;
}

const std::unordered_map<std::uint32_t, double>& SubgraphBuilder::Adjacent(std::uint32_t v) const {
  static const std::unordered_map<std::uint32_t, double> kNone;
  const auto it = adjacency_.find(v);
  return it == adjacency_.end() ? kNone : it->second;
}

void SubgraphBuilder::Apply(const SubgraphDelta& d) {
  for (const TopoVertex& v : d.vertices) {
    vertices_[v.id] = v;
    next_id_ = std::max(next_id_, v.id + 1);
  }
  for (std::uint32_t id : d.removed) {
    for (const auto& [n, c] : Adjacent(id)) adjacency_[n].erase(id);
    adjacency_.erase(id);
    vertices_.erase(id);
  }
  for (const TopoEdge& e : d.removed_edges) {
    if (adjacency_.count(e.a)) adjacency_[e.a].erase(e.b);
    if (adjacency_.count(e.b)) adjacency_[e.b].erase(e.a);
  }
  for (const TopoEdge& e : d.edges) {
    if (!vertices_.count(e.a) || !vertices_.count(e.b)) continue;
    adjacency_[e.a][e.b] = e.cost;
    adjacency_[e.b][e.a] = e.cost;
  }
  seq_ = std::max(seq_, d.seq);
}

SubgraphDelta SubgraphBuilder::Update(std::uint32_t keyframe, const Eigen::Isometry3d& T_map_keyframe, const VoxelMap& map,
                                      const TraversabilityGrid& grid, const KeyframePose& poses) {
  SubgraphDelta delta;
  delta.keyframe = keyframe;
  const double s = config_.vertex_spacing_m, half = 0.5 * config_.horizon_m, radius = config_.robot.radius_m;
  const Eigen::Vector2d centre = T_map_keyframe.translation().head<2>();
  const Eigen::Vector2d lo = centre - Eigen::Vector2d::Constant(half), hi = centre + Eigen::Vector2d::Constant(half);
  auto in_horizon = [&](const Eigen::Vector3d& p) { return (p.head<2>().array() >= lo.array()).all() && (p.head<2>().array() <= hi.array()).all(); };
  // Whether the grid's word on p may remove what is there (seen from near enough).
  auto may_remove = [&](const Eigen::Vector3d& p) { return config_.removal_radius_m <= 0 || (p.head<2>() - centre).norm() <= config_.removal_radius_m; };

  // Where the vertices are now.
  std::unordered_map<std::uint32_t, Eigen::Vector3d> position;
  SpatialHash hash(s);
  const auto at = [&](std::uint32_t id) -> const Eigen::Vector3d& { return position.at(id); };
  for (const auto& [id, v] : vertices_) {
    const auto T = poses(v.anchor_keyframe);
    if (!T) continue;
    const Eigen::Vector3d p = *T * v.offset;
    position[id] = p;
    hash.Insert(id, p);
  }

  // Occupied voxels around the horizon for the FCL checks.
  float z_min = std::numeric_limits<float>::infinity(), z_max = -z_min;
  for (float z : grid.ground_z) {
    if (!std::isnan(z)) z_min = std::min(z_min, z), z_max = std::max(z_max, z);
  }
  if (!(z_min <= z_max)) z_min = z_max = static_cast<float>(T_map_keyframe.translation().z());
  const Eigen::Vector2d margin = Eigen::Vector2d::Constant(config_.edge_max_m + 1.0);
  const collision::Occupancy occupancy = map.Occupied({lo.x() - margin.x(), lo.y() - margin.y(), z_min - 0.5},
                                                      {hi.x() + margin.x(), hi.y() + margin.y(), z_max + config_.robot.height_m + 0.5});
  // The sweeps straight on the occupancy bits (collision::SegmentFree): FCL's answer without
  // building its objects and tree for every update.
  const auto sweep_free = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return collision::SegmentFree(occupancy, config_.robot, a, b); };
  // A new edge needs its whole sweep seen traversable; an existing one goes only when the sweep is
  // seen blocked. Ground that is unknown for now, or cut off from the robot by something in
  // between, says nothing about the edge (dropping such edges split the graph into islands that
  // came and went as the robot moved: 206 components of 1181 nodes at 113 s in urban-S).
  auto edge_valid = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return grid.SegmentTraversable(a.head<2>(), b.head<2>(), radius) && sweep_free(a, b);
  };
  auto edge_blocked = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return grid.SegmentBlocked(a.head<2>(), b.head<2>(), radius) || !sweep_free(a, b);
  };

  // Vertices whose footprint is now seen blocked from near.
  for (const auto& [id, p] : position) {
    const CellLabel here = grid.LabelAt(p.head<2>());
    if (!in_horizon(p) || !may_remove(p) || here == CellLabel::kUnknown || here == CellLabel::kUnreachable) continue;
    if (grid.FootprintBlocked(p.head<2>(), radius)) delta.removed.push_back(id);
  }
  std::sort(delta.removed.begin(), delta.removed.end());
  for (std::uint32_t id : delta.removed) {
    hash.Erase(id, position[id]);
    position.erase(id);
  }

  // New vertices on the lattice where no vertex is near.
  const Eigen::Isometry3d T_keyframe_map = T_map_keyframe.inverse();
  for (double y = std::ceil(lo.y() / s) * s; y <= hi.y(); y += s) {
    for (double x = std::ceil(lo.x() / s) * s; x <= hi.x(); x += s) {
      const Eigen::Vector2d site(x, y);
      if (!grid.FootprintTraversable(site, radius)) continue;
      const Eigen::Vector2i c = grid.CellOf(site);
      const Eigen::Vector3d p(x, y, grid.ground_z[grid.Index(c.x(), c.y())]);
      if (hash.AnyWithin(p, 0.5 * s, at)) continue;
      TopoVertex v{next_id_++, keyframe, T_keyframe_map * p};
      delta.vertices.push_back(v);
      position[v.id] = p;
      hash.Insert(v.id, p);
    }
  }

  // Edges: existing ones in the horizon re-checked, missing ones near the horizon's vertices tried.
  std::set<std::pair<std::uint32_t, std::uint32_t>> tried;
  for (const auto& [id, p] : position) {
    if (!in_horizon(p)) continue;
    for (std::uint32_t n : hash.Within(p, config_.edge_max_m, at)) {
      if (n == id) continue;
      const auto key = std::minmax(id, n);
      if (!tried.insert(key).second) continue;
      const Eigen::Vector3d& q = position.at(n);
      const auto adj = adjacency_.find(id);
      const bool existing = adj != adjacency_.end() && adj->second.count(n);
      if (existing && may_remove(p) && may_remove(q) && edge_blocked(p, q)) delta.removed_edges.push_back({key.first, key.second, (p - q).norm()});
      if (!existing && edge_valid(p, q)) delta.edges.push_back({key.first, key.second, (p - q).norm()});
    }
  }
  if (delta.empty()) return delta;  // nothing to say: no sequence number spent
  delta.seq = seq_ + 1;
  Apply(delta);
  return delta;
}

}  // namespace cairn::topo
