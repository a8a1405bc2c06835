#include "cairn/cloud_io/codec.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <zstd.h>

#include "cairn/cloud_io/cloud_io.hpp"
#include "support/repo_data.hpp"

namespace cairn::cloud_io {
namespace {

std::vector<std::int16_t> Quantize(const std::vector<Eigen::Vector3f>& points, double quantum_m) {
  std::vector<std::int16_t> q;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    for (int a = 0; a < 3; ++a) q.push_back(static_cast<std::int16_t>(std::lround(p[a] / quantum_m)));
  }
  return q;
}

/// A 16-ring spinning LiDAR inside a 30 m x 20 m room, in firing order.
std::vector<Eigen::Vector3f> RoomScan() {
  std::vector<Eigen::Vector3f> points;
  for (int c = 0; c < 900; ++c) {
    const double yaw = 2 * std::numbers::pi * c / 900;
    for (int ring = 0; ring < 16; ++ring) {
      const double pitch = (-15.0 + 2.0 * ring) * std::numbers::pi / 180;
      const Eigen::Vector3d d(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch));
      double t = std::numeric_limits<double>::infinity();
      if (d.x() != 0) t = std::min(t, ((d.x() > 0 ? 18.0 : -12.0)) / d.x());
      if (d.y() != 0) t = std::min(t, ((d.y() > 0 ? 8.0 : -12.0)) / d.y());
      if (d.z() < 0) t = std::min(t, -0.8 / d.z());
      points.push_back((t * d).cast<float>());
    }
  }
  return points;
}

TEST(CloudCodec, RoundTripsEveryValueInOrder) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> any(std::numeric_limits<std::int16_t>::min(), std::numeric_limits<std::int16_t>::max());
  std::vector<std::int16_t> q = {-32768, 32767, 0, 32767, -32768, -1, 1, -32768, 32767};  // steps that wrap
  for (int i = 0; i < 3000; ++i) q.push_back(static_cast<std::int16_t>(any(rng)));
  const auto packed = EncodeQuantized(q);
  ASSERT_TRUE(packed.ok()) << packed.error();
  const auto back = DecodeQuantized(*packed, q.size() / 3);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(*back, q);

  const auto empty = EncodeQuantized({});
  ASSERT_TRUE(empty.ok()) << empty.error();
  const auto none = DecodeQuantized(*empty, 0);
  ASSERT_TRUE(none.ok()) << none.error();
  EXPECT_TRUE(none->empty());
}

TEST(CloudCodec, CloudsPackedTheOldWayStillDecode) {
  const auto q = Quantize(RoomScan(), 0.01);
  std::vector<std::uint8_t> z(ZSTD_compressBound(q.size() * 2));
  const std::size_t n = ZSTD_compress(z.data(), z.size(), q.data(), q.size() * 2, 3);
  ASSERT_FALSE(ZSTD_isError(n));
  z.resize(n);
  const auto back = DecodeQuantized(z, q.size() / 3, Packing::kZstd);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(*back, q);
  z.resize(n - 2);
  EXPECT_EQ(DecodeQuantized(z, q.size() / 3, Packing::kZstd).error(), "cloud codec: zstd data is corrupt");
}

TEST(CloudCodec, AScanInFiringOrderPacksFarTighterThanShuffled) {
  const auto q = Quantize(RoomScan(), 0.01);
  const auto ordered = EncodeQuantized(q);
  ASSERT_TRUE(ordered.ok()) << ordered.error();
  std::vector<std::int16_t> shuffled = q;
  std::vector<std::size_t> order(q.size() / 3);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937(3));
  for (std::size_t i = 0; i < order.size(); ++i) std::copy_n(q.begin() + static_cast<std::ptrdiff_t>(3 * order[i]), 3, shuffled.begin() + static_cast<std::ptrdiff_t>(3 * i));
  const auto scattered = EncodeQuantized(shuffled);
  ASSERT_TRUE(scattered.ok()) << scattered.error();
  const double per_point = static_cast<double>(ordered->size()) / static_cast<double>(order.size());
  EXPECT_LT(per_point, 3.0) << "bytes per point, of 6 raw";
  EXPECT_LT(2 * ordered->size(), scattered->size());
  const auto back = DecodeQuantized(*ordered, order.size());
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(*back, q);
}

TEST(CloudCodec, RealScanPacksUnderHalfItsRawSize) {
  CAIRN_REQUIRE_DATA(path, "scan_pairs/source.ply");
  const auto c = ReadCloud(path);
  ASSERT_TRUE(c.ok()) << c.error();
  const auto q = Quantize(c->points, 0.01);
  const auto packed = EncodeQuantized(q);
  ASSERT_TRUE(packed.ok()) << packed.error();
  EXPECT_LT(2 * packed->size(), q.size() * sizeof(std::int16_t));
  const auto back = DecodeQuantized(*packed, q.size() / 3);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(*back, q);
}

TEST(CloudCodec, BadDataNamesTheProblem) {
  EXPECT_EQ(EncodeQuantized(std::vector<std::int16_t>{1, 2}).error(), "cloud codec: 2 values are not whole xyz points");
  const std::vector<std::int16_t> q = {1, 2, 3, 4, 5, 6};
  const auto packed = EncodeQuantized(q);
  ASSERT_TRUE(packed.ok()) << packed.error();
  EXPECT_EQ(DecodeQuantized(*packed, 3).error(), "cloud codec: compressed data does not hold 3 points");
  EXPECT_EQ(DecodeQuantized(std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8}, 2).error(), "cloud codec: compressed data does not hold 2 points");
  std::vector<std::uint8_t> corrupt = *packed;
  corrupt.resize(corrupt.size() - 2);
  EXPECT_FALSE(DecodeQuantized(corrupt, 2).ok());
}

}  // namespace
}  // namespace cairn::cloud_io
