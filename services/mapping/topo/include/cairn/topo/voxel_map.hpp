// A sparse 3-D occupancy map built from LiDAR rays: every voxel keeps hit and miss counts and
// the sum of its hits' heights. Counts (not log-odds) make integration exactly reversible: a
// keyframe integrated with weight +1 at its old pose and -1 removes what it added, so that a
// pose-graph correction re-places a keyframe's rays without rebuilding the map.
//
// Storage: blocks of 8^3 voxels in a hash map. A ray marks the voxels it crosses as missed
// (3-D DDA, Amanatides & Woo) and its end voxel as hit; points whose end voxel is shared cast one
// ray (the first), with each point's hit counted. A ray descending onto a hit leaves the voxels
// at or below its end's layer alone (grazing rays would erode the ground). Voxel states:
//   unknown   never crossed nor hit
//   occupied  hits >= occupied_ratio * (hits + misses) and hits > 0 (a robot that drove
//             through leaves misses, so moving things fade out)
//   free      otherwise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "cairn/collision/collision.hpp"
#include "cairn/topo/block_table.hpp"

namespace cairn::topo {

struct VoxelMapConfig {
  double resolution_m = 0.2;    ///< voxel edge [m]
  double max_ray_m = 30.0;      ///< rays are integrated up to this range; beyond it only misses to it [m]
  double occupied_ratio = 0.3;  ///< share of hits among observations that makes a voxel occupied
};

enum class VoxelState : std::uint8_t { kUnknown, kFree, kOccupied };

struct Voxel {
  std::uint16_t hits = 0, misses = 0;
  float z_sum = 0;  ///< sum of the hits' heights in the map frame [m]
};

/// A vertical cylinder whose points are dropped before integration (another robot: robots are
/// not walls).
struct Exclusion {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< bottom centre [m]
  double radius_m = 0.6;
  double height_m = 1.5;
};

struct IntegrationStats {
  std::size_t points = 0;    ///< finite points given
  std::size_t rays = 0;      ///< rays cast (one per distinct end voxel)
  std::size_t excluded = 0;  ///< points inside an exclusion or at the sensor
};

class VoxelMap {
 public:
  using Key = Eigen::Vector3i;

  explicit VoxelMap(VoxelMapConfig config = {});

  /// Adds (weight +1) or removes (weight -1) a scan's rays. `points_sensor` in the sensor frame;
  /// NaN / inf points (no return) are skipped.
  IntegrationStats Integrate(const std::vector<Eigen::Vector3f>& points_sensor, const Eigen::Isometry3d& T_map_sensor, int weight = 1,
                             const std::vector<Exclusion>& exclusions = {});

  /// Adds (or removes) ground under the robot: the voxels at `ground` height within radius are
  /// hit once, as if seen. A LiDAR does not see the few metres around its own base, but the
  /// wheels stand there.
  void AddFootprint(const Eigen::Vector3d& ground, double radius_m, int weight = 1);
  /// Makes the voxels of a horizontal disc (centre's layer, radius; the centre's voxel always) occupied, whatever rays said
  /// before: a bumper's word against the scans'. Each voxel gets the hits that keep it occupied
  /// through as many misses again as it has had (at least `min_misses`), so that it fades only
  /// when new scans see through it as often as all before did. Hits at the centre's height.
  void MarkOccupied(const Eigen::Vector3d& centre, double radius_m, int min_misses = 20);
  /// Adds (or removes) laid ground at points (sensor frame; NaN skipped): ground known where no
  /// ray ended (GroundBetweenRings), the rays over it being the scan's own. It is kept apart from
  /// the voxels, per column at the map's resolution (a count and a height sum): the
  /// traversability uses it only where the column has no observed ground. No voxel changes.
  void AddLaidGround(const std::vector<Eigen::Vector3f>& points_sensor, const Eigen::Isometry3d& T_map_sensor, int weight = 1);
  /// The mean height of the ground laid in column (x, y) (voxel keys), NaN where none.
  float LaidGround(int x, int y) const;
  std::size_t laid_block_count() const { return laid_.size(); }

  Key KeyOf(const Eigen::Vector3d& p) const;
  Eigen::Vector3d Centre(const Key& k) const;
  VoxelState State(const Key& k) const;
  /// The voxel, or nullptr when it was never observed.
  const Voxel* Find(const Key& k) const;

  /// Calls f(key, voxel) for every observed voxel with lo <= key <= hi (block by block).
  template <class F>
  void ForEachObserved(const Key& lo, const Key& hi, F&& f) const {
    for (int bz = lo.z() >> 3; bz <= hi.z() >> 3; ++bz) {
      for (int by = lo.y() >> 3; by <= hi.y() >> 3; ++by) {
        for (int bx = lo.x() >> 3; bx <= hi.x() >> 3; ++bx) {
          const Block* block = blocks_.Find(Key(bx, by, bz));
          if (block == nullptr) continue;
          for (int i = 0; i < kBlock * kBlock * kBlock; ++i) {
            const Voxel& v = block->voxels[static_cast<std::size_t>(i)];
            if (v.hits == 0 && v.misses == 0) continue;
            const Key k(bx * kBlock + i % kBlock, by * kBlock + (i / kBlock) % kBlock, bz * kBlock + i / (kBlock * kBlock));
            if ((k.array() < lo.array()).any() || (k.array() > hi.array()).any()) continue;
            f(k, v);
          }
        }
      }
    }
  }
  bool IsOccupied(const Voxel& v) const { return v.hits > 0 && v.hits >= config_.occupied_ratio * (v.hits + v.misses); }

  /// The occupied voxels of a box as a dense grid (for FCL checks and the refiner's request).
  collision::Occupancy Occupied(const Eigen::Vector3d& min, const Eigen::Vector3d& max) const;

  const VoxelMapConfig& config() const { return config_; }
  double resolution() const { return config_.resolution_m; }
  std::size_t block_count() const { return blocks_.size(); }
  std::size_t MemoryBytes() const;

 private:
  /// f(voxel) for the voxels of centre's layer whose centres lie within radius_m of it (and the
  /// centre's own voxel where with_centre).
  template <typename F>
  void ForEachInDisc(const Eigen::Vector3d& centre, double radius_m, bool with_centre, F&& f);
  static constexpr int kBlock = 8;
  struct Block {
    std::array<Voxel, kBlock * kBlock * kBlock> voxels{};
  };
  /// Index of voxel k within its block.
  static std::size_t Offset(const Key& k) { return static_cast<std::size_t>(((k.z() & 7) * kBlock + (k.y() & 7)) * kBlock + (k.x() & 7)); }
  /// The voxel at k, its block made when missing (a ray stays in one block for several steps:
  /// the last block is kept at hand).
  Voxel& At(const Key& k) { return BlockAt(Key(k.x() >> 3, k.y() >> 3, k.z() >> 3)).voxels[Offset(k)]; }
  /// The block at block coordinates b, made when missing.
  Block& BlockAt(const Key& b) { return last_block_ != nullptr && b == last_key_ ? *last_block_ : SwitchBlock(b); }
  Block& SwitchBlock(const Key& b);

  /// Laid ground of 8 x 8 columns.
  struct LaidBlock {
    std::array<std::int32_t, kBlock * kBlock> count{};
    std::array<float, kBlock * kBlock> z_sum{};
  };

  VoxelMapConfig config_;
  BlockTable<3, Block> blocks_;
  BlockTable<2, LaidBlock> laid_;
  Block* last_block_ = nullptr;  ///< the block of the last access (rays stay in one block for a while)
  Key last_key_{INT32_MIN, INT32_MIN, INT32_MIN};
};

}  // namespace cairn::topo
