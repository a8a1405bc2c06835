// Blocks by integer coordinates (2-D or 3-D), owned: an open-addressing hash table with linear
// probing, for the voxel map's hot paths (a ray's every step looks its block up). A block, once
// added, stays at its address until the table is destroyed; blocks are never removed.
//
// Why not std::unordered_map: a lookup there is a modulo by a prime and a node to chase; here it
// is a multiply, a mask and, mostly, one slot of a contiguous array (load factor at most 1/2).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace cairn::topo {

/// A hash of integer coordinates: each times an odd 64-bit constant, the high bits folded down
/// (neighbouring coordinates land far apart under a power-of-two mask).
template <int N>
std::size_t CoordHash(const Eigen::Matrix<int, N, 1>& c) {
  static_assert(N == 2 || N == 3, "coordinates of a plane or of space");
  constexpr std::uint64_t kMul[3] = {0x9e3779b97f4a7c15ull, 0xc2b2ae3d27d4eb4full, 0x165667b19e3779f9ull};
  std::uint64_t h = 0;
  for (int a = 0; a < N; ++a) h ^= static_cast<std::uint64_t>(static_cast<std::uint32_t>(c[a])) * kMul[a];
  return static_cast<std::size_t>(h ^ (h >> 29));
}

template <int N, class Block>
class BlockTable {
 public:
  using Coord = Eigen::Matrix<int, N, 1>;

  /// The block at c, or nullptr.
  const Block* Find(const Coord& c) const {
    if (slots_.empty()) return nullptr;
    for (std::size_t i = Hash(c) & mask_;; i = (i + 1) & mask_) {
      const Slot& s = slots_[i];
      if (s.index == kEmpty) return nullptr;
      if (s.coord == c) return blocks_[s.index].get();
    }
  }
  /// The block at c, value-initialised when it was not there.
  Block& FindOrAdd(const Coord& c) {
    if (2 * (blocks_.size() + 1) > slots_.size()) Grow();
    std::size_t i = Hash(c) & mask_;
    for (; slots_[i].index != kEmpty; i = (i + 1) & mask_) {
      if (slots_[i].coord == c) return *blocks_[slots_[i].index];
    }
    slots_[i] = {c, static_cast<std::uint32_t>(blocks_.size())};
    blocks_.push_back(std::make_unique<Block>());
    return *blocks_.back();
  }
  std::size_t size() const { return blocks_.size(); }
  /// Bytes held: the slots, the block pointers and the blocks.
  std::size_t MemoryBytes() const { return slots_.capacity() * sizeof(Slot) + blocks_.capacity() * sizeof(void*) + blocks_.size() * sizeof(Block); }

 private:
  static constexpr std::uint32_t kEmpty = 0xffffffffu;
  struct Slot {
    Coord coord = Coord::Zero();
    std::uint32_t index = kEmpty;
  };

  static std::size_t Hash(const Coord& c) { return CoordHash<N>(c); }
  void Grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(old.empty() ? 64 : 2 * old.size(), Slot{});
    mask_ = slots_.size() - 1;
    for (const Slot& s : old) {
      if (s.index == kEmpty) continue;
      std::size_t i = Hash(s.coord) & mask_;
      while (slots_[i].index != kEmpty) i = (i + 1) & mask_;
      slots_[i] = s;
    }
  }

  std::vector<Slot> slots_;  ///< size a power of two (or empty)
  std::size_t mask_ = 0;
  std::vector<std::unique_ptr<Block>> blocks_;
};

}  // namespace cairn::topo
