// Quantized point clouds on the radio: coordinates as int16 steps (xyz interleaved, in the
// cloud's own order) packed for zstd.
//
// A keyframe cloud keeps the LiDAR's scan order through the voxel filter, so each point lies near
// the one before it: every coordinate goes out as the difference from the previous point's
// (modulo 2^16, zigzag, so small steps either way are small numbers), the low bytes of all x, then
// their high bytes, then y and z the same way. The high-byte planes are almost all zeros and the
// low ones repeat, which zstd packs far better than raw interleaved int16. Lossless: decoding gives
// back the same values in the same order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::cloud_io {

enum class Packing {
  kZstd,         ///< the raw interleaved int16 through zstd (what clouds were sent as before)
  kDeltaPlanes,  ///< EncodeQuantized's: deltas in byte planes through zstd
};

/// Deltas, byte planes, then zstd at `level`. `xyz.size()` must be a multiple of 3.
Result<std::vector<std::uint8_t>> EncodeQuantized(std::span<const std::int16_t> xyz, int level = 3);
/// The `points` points packed one way or the other; errors name data that does not hold them.
Result<std::vector<std::int16_t>> DecodeQuantized(std::span<const std::uint8_t> data, std::size_t points, Packing packing = Packing::kDeltaPlanes);

}  // namespace cairn::cloud_io
