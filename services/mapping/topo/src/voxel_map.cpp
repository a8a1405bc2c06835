#include "cairn/topo/voxel_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace cairn::topo {
namespace {

struct EndVoxel {
  Eigen::Vector3d end = Eigen::Vector3d::Zero();  ///< where the ray of this group ends (its first point)
  int hits = 0;         ///< points that ended here with a return
  float z_sum = 0;
  bool ray_ends_in_hit = false;
};

// A scan's points grouped by end voxel, the groups in the order of their first points: an
// open-addressing table of group indices sized for every point to have its own.
class EndGroups {
 public:
  explicit EndGroups(std::size_t points) {
    std::size_t n = 64;
    while (n < 2 * points) n *= 2;
    slots_.assign(n, -1);
    mask_ = n - 1;
    groups_.reserve(points / 4 + 16);
  }
  /// The group of key k; `fresh` says whether it was made now.
  EndVoxel& Get(const VoxelMap::Key& k, bool& fresh) {
    std::size_t i = CoordHash<3>(k) & mask_;
    for (; slots_[i] >= 0; i = (i + 1) & mask_) {
      if (groups_[static_cast<std::size_t>(slots_[i])].first == k) {
        fresh = false;
        return groups_[static_cast<std::size_t>(slots_[i])].second;
      }
    }
    slots_[i] = static_cast<std::int32_t>(groups_.size());
    fresh = true;
    return groups_.emplace_back(k, EndVoxel{}).second;
  }
  const std::vector<std::pair<VoxelMap::Key, EndVoxel>>& groups() const { return groups_; }

 private:
  std::vector<std::int32_t> slots_;
  std::size_t mask_ = 0;
  std::vector<std::pair<VoxelMap::Key, EndVoxel>> groups_;
};

std::uint16_t Add(std::uint16_t count, int delta) {
  return static_cast<std::uint16_t>(std::clamp(static_cast<int>(count) + delta, 0, 65535));
}

// Adds (or with negative counts removes) hits and their heights' sum to a voxel; a voxel left
// without hits keeps no height.
void CountHits(Voxel& v, int hits, float z_sum) {
  v.hits = Add(v.hits, hits);
  v.z_sum += z_sum;
  if (v.hits == 0) v.z_sum = 0;
}

}  // namespace

VoxelMap::VoxelMap(VoxelMapConfig config) : config_(config) {}

VoxelMap::Key VoxelMap::KeyOf(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = p / config_.resolution_m;
  return {static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())), static_cast<int>(std::floor(q.z()))};
}

Eigen::Vector3d VoxelMap::Centre(const Key& k) const { return (k.cast<double>() + Eigen::Vector3d::Constant(0.5)) * config_.resolution_m; }

VoxelMap::Block& VoxelMap::SwitchBlock(const Key& b) {
  last_block_ = &blocks_.FindOrAdd(b);
  last_key_ = b;
  return *last_block_;
}

const Voxel* VoxelMap::Find(const Key& k) const {
  const Block* block = blocks_.Find(Key(k.x() >> 3, k.y() >> 3, k.z() >> 3));
  if (block == nullptr) return nullptr;
  const Voxel& v = block->voxels[Offset(k)];
  return (v.hits == 0 && v.misses == 0) ? nullptr : &v;
}

VoxelState VoxelMap::State(const Key& k) const {
  const Voxel* v = Find(k);
  if (v == nullptr) return VoxelState::kUnknown;
  return IsOccupied(*v) ? VoxelState::kOccupied : VoxelState::kFree;
}

IntegrationStats VoxelMap::Integrate(const std::vector<Eigen::Vector3f>& points_sensor, const Eigen::Isometry3d& T_map_sensor, int weight,
                                     const std::vector<Exclusion>& exclusions) {
  IntegrationStats stats;
  const Eigen::Vector3d o = T_map_sensor.translation();
  EndGroups ends(points_sensor.size());
  for (const Eigen::Vector3f& ps : points_sensor) {
    if (!ps.allFinite()) continue;
    ++stats.points;
    const Eigen::Vector3d p = T_map_sensor * ps.cast<double>();
    const double d = (p - o).norm();
    bool excluded = d < 1e-3;
    for (const Exclusion& e : exclusions) {
      if (excluded) break;
      excluded = (p.head<2>() - e.centre.head<2>()).squaredNorm() <= e.radius_m * e.radius_m && p.z() >= e.centre.z() - 0.1 &&
                 p.z() <= e.centre.z() + e.height_m;
    }
    if (excluded) {
      ++stats.excluded;
      continue;
    }
    const bool hit = d <= config_.max_ray_m;
    const Eigen::Vector3d end = hit ? p : Eigen::Vector3d(o + (p - o) * (config_.max_ray_m / d));
    bool fresh = false;
    EndVoxel& group = ends.Get(KeyOf(end), fresh);
    if (fresh) {
      group.end = end;
      group.ray_ends_in_hit = hit;
    }
    if (hit) {
      ++group.hits;
      group.z_sum += static_cast<float>(p.z());
    }
  }
  // Rays: every voxel from the sensor's up to (not including) the end voxel is missed.
  const double res = config_.resolution_m;
  const Key start = KeyOf(o);
  for (const auto& [end_key, group] : ends.groups()) {
    ++stats.rays;
    const Eigen::Vector3d dir = group.end - o;
    Key k = start;
    Eigen::Vector3i step;
    Eigen::Vector3d t_max, t_delta;
    for (int a = 0; a < 3; ++a) {
      if (dir[a] > 0) {
        step[a] = 1;
        t_max[a] = ((k[a] + 1) * res - o[a]) / dir[a];
        t_delta[a] = res / dir[a];
      } else if (dir[a] < 0) {
        step[a] = -1;
        t_max[a] = (k[a] * res - o[a]) / dir[a];
        t_delta[a] = -res / dir[a];
      } else {
        step[a] = 0;
        t_max[a] = t_delta[a] = std::numeric_limits<double>::infinity();
      }
    }
    const int max_steps = (end_key - start).cwiseAbs().sum() + 1;
    // A ray that comes down onto the ground runs inside the ground's voxel layer for metres
    // before it ends (a -3 deg beam from 0.8 m: the last 4 m in a 0.2 m layer); counting those
    // as misses would erode the ground that other beams hit, so a descending ray that ends in a
    // hit does not miss voxels at or below its end's layer (nor any after the first: it only
    // descends).
    const bool guard = group.ray_ends_in_hit && dir.z() < 0;
    // The walk on scalars (the axis chosen without indexing, so that nothing goes through
    // memory); k's block is looked up only where a voxel is written, k's index in it kept.
    int kx = k.x(), ky = k.y(), kz = k.z();
    const int ex = end_key.x(), ey = end_key.y(), ez = end_key.z();
    double tx = t_max.x(), ty = t_max.y(), tz = t_max.z();
    int bx = kx >> 3, by = ky >> 3, bz = kz >> 3;
    Block* block = nullptr;
    int index = static_cast<int>(Offset(k));
    const auto advance = [&](int& kc, int s, int& bc, int stride) {
      kc += s;
      if ((kc & (kBlock - 1)) == (s > 0 ? 0 : kBlock - 1)) {  // into the next block
        bc += s;
        block = nullptr;
        index = static_cast<int>(Offset(Key(kx, ky, kz)));
      } else {
        index += s * stride;
      }
    };
    for (int n = 0; n < max_steps && (kx != ex || ky != ey || kz != ez); ++n) {
      if (guard && kz <= ez) break;
      if (block == nullptr) block = &BlockAt(Key(bx, by, bz));
      Voxel& v = block->voxels[static_cast<std::size_t>(index)];
      v.misses = Add(v.misses, weight);
      // The axis whose boundary comes first; ties to x, then y. A boundary past the end means
      // rounding: the end voxel is reached.
      if (ty < tx ? tz < ty : tz < tx) {
        if (tz > 1.0) break;
        tz += t_delta.z();
        advance(kz, step.z(), bz, kBlock * kBlock);
      } else if (ty < tx) {
        if (ty > 1.0) break;
        ty += t_delta.y();
        advance(ky, step.y(), by, kBlock);
      } else {
        if (tx > 1.0) break;
        tx += t_delta.x();
        advance(kx, step.x(), bx, 1);
      }
    }
    Voxel& v = At(end_key);
    if (group.hits > 0) CountHits(v, weight * group.hits, static_cast<float>(weight) * group.z_sum);
    if (!group.ray_ends_in_hit) v.misses = Add(v.misses, weight);
  }
  return stats;
}

template <typename F>
void VoxelMap::ForEachInDisc(const Eigen::Vector3d& centre, double radius_m, bool with_centre, F&& f) {
  const int r = static_cast<int>(std::ceil(radius_m / config_.resolution_m));
  const Key c = KeyOf(centre);
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const Key k = c + Key(dx, dy, 0);
      if ((Centre(k) - centre).head<2>().norm() > radius_m && !(with_centre && dx == 0 && dy == 0)) continue;
      f(At(k));
    }
  }
}

void VoxelMap::AddFootprint(const Eigen::Vector3d& ground, double radius_m, int weight) {
  ForEachInDisc(ground, radius_m, false, [&](Voxel& v) { CountHits(v, weight, static_cast<float>(weight * ground.z())); });
}

void VoxelMap::MarkOccupied(const Eigen::Vector3d& centre, double radius_m, int min_misses) {
  const double ratio = config_.occupied_ratio;
  ForEachInDisc(centre, radius_m, true, [&](Voxel& v) {
    // Occupied through `more` misses: hits >= ratio * (hits + misses + more).
    const double more = std::max(v.misses, static_cast<std::uint16_t>(std::max(0, min_misses)));
    const int need = ratio >= 1.0 ? 65535 : static_cast<int>(std::ceil(ratio * (v.misses + more) / (1.0 - ratio)));
    const int add = std::max(1, need - static_cast<int>(v.hits));
    CountHits(v, add, static_cast<float>(add * centre.z()));
  });
}

void VoxelMap::AddLaidGround(const std::vector<Eigen::Vector3f>& points_sensor, const Eigen::Isometry3d& T_map_sensor, int weight) {
  for (const Eigen::Vector3f& ps : points_sensor) {
    if (!ps.allFinite()) continue;
    const Eigen::Vector3d p = T_map_sensor * ps.cast<double>();
    const Key k = KeyOf(p);
    LaidBlock& block = laid_.FindOrAdd(Eigen::Vector2i(k.x() >> 3, k.y() >> 3));
    const std::size_t i = static_cast<std::size_t>((k.y() & 7) * kBlock + (k.x() & 7));
    block.count[i] = std::max(0, block.count[i] + weight);
    block.z_sum[i] = block.count[i] == 0 ? 0.0f : block.z_sum[i] + static_cast<float>(weight * p.z());
  }
}

float VoxelMap::LaidGround(int x, int y) const {
  const LaidBlock* block = laid_.Find(Eigen::Vector2i(x >> 3, y >> 3));
  if (block == nullptr) return std::numeric_limits<float>::quiet_NaN();
  const std::size_t i = static_cast<std::size_t>((y & 7) * kBlock + (x & 7));
  const std::int32_t n = block->count[i];
  return n > 0 ? block->z_sum[i] / static_cast<float>(n) : std::numeric_limits<float>::quiet_NaN();
}

collision::Occupancy VoxelMap::Occupied(const Eigen::Vector3d& min, const Eigen::Vector3d& max) const {
  const Key lo = KeyOf(min), hi = KeyOf(max);
  const Eigen::Vector3i n = (hi - lo).cwiseMax(0) + Eigen::Vector3i::Ones();
  collision::Occupancy out = collision::Occupancy::Empty(lo.cast<double>() * config_.resolution_m, config_.resolution_m, n.x(), n.y(), n.z());
  ForEachObserved(lo, hi, [&](const Key& k, const Voxel& v) {
    if (!IsOccupied(v)) return;
    const Key g = k - lo;
    out.Set(g.x(), g.y(), g.z());
  });
  return out;
}

std::size_t VoxelMap::MemoryBytes() const {
  return blocks_.MemoryBytes() + laid_.MemoryBytes();
}

}  // namespace cairn::topo
