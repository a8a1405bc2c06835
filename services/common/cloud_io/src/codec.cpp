#include "cairn/cloud_io/codec.hpp"

#include <string>

#include <zstd.h>

namespace cairn::cloud_io {
namespace {

std::uint16_t ZigZag(std::uint16_t d) {
  const auto s = static_cast<std::int16_t>(d);
  return static_cast<std::uint16_t>((static_cast<std::uint32_t>(d) << 1) ^ (s < 0 ? 0xFFFFu : 0u));
}

std::uint16_t UnZigZag(std::uint16_t z) { return static_cast<std::uint16_t>((z >> 1) ^ (0u - (z & 1u))); }

}  // namespace

Result<std::vector<std::uint8_t>> EncodeQuantized(std::span<const std::int16_t> xyz, int level) {
  if (xyz.size() % 3 != 0) return Error{"cloud codec: " + std::to_string(xyz.size()) + " values are not whole xyz points"};
  const std::size_t n = xyz.size() / 3;
  std::vector<std::uint8_t> planes(2 * xyz.size());
  for (std::size_t a = 0; a < 3; ++a) {
    std::uint8_t* low = planes.data() + 2 * a * n;
    std::uint8_t* high = low + n;
    std::uint16_t previous = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto v = static_cast<std::uint16_t>(xyz[3 * i + a]);
      const std::uint16_t z = ZigZag(static_cast<std::uint16_t>(v - previous));
      previous = v;
      low[i] = static_cast<std::uint8_t>(z & 0xFFu);
      high[i] = static_cast<std::uint8_t>(z >> 8);
    }
  }
  std::vector<std::uint8_t> out(ZSTD_compressBound(planes.size()));
  const std::size_t size = ZSTD_compress(out.data(), out.size(), planes.data(), planes.size(), level);
  if (ZSTD_isError(size)) return Error{std::string("cloud codec: zstd: ") + ZSTD_getErrorName(size)};
  out.resize(size);
  return out;
}

Result<std::vector<std::int16_t>> DecodeQuantized(std::span<const std::uint8_t> data, std::size_t points, Packing packing) {
  const std::size_t raw = 6 * points;
  const unsigned long long size = ZSTD_getFrameContentSize(data.data(), data.size());
  if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN || size != raw) {
    return Error{"cloud codec: compressed data does not hold " + std::to_string(points) + " points"};
  }
  std::vector<std::int16_t> xyz(3 * points);
  std::vector<std::uint8_t> planes(packing == Packing::kZstd ? 0 : raw);  // kZstd decompresses straight into xyz
  const std::size_t n = ZSTD_decompress(packing == Packing::kZstd ? static_cast<void*>(xyz.data()) : planes.data(), raw, data.data(), data.size());
  if (ZSTD_isError(n) || n != raw) return Error{"cloud codec: zstd data is corrupt"};
  if (packing == Packing::kZstd) return xyz;
  for (std::size_t a = 0; a < 3; ++a) {
    const std::uint8_t* low = planes.data() + 2 * a * points;
    const std::uint8_t* high = low + points;
    std::uint16_t previous = 0;
    for (std::size_t i = 0; i < points; ++i) {
      previous = static_cast<std::uint16_t>(previous + UnZigZag(static_cast<std::uint16_t>(low[i] | (high[i] << 8))));
      xyz[3 * i + a] = static_cast<std::int16_t>(previous);
    }
  }
  return xyz;
}

}  // namespace cairn::cloud_io
