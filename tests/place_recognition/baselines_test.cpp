#include <gtest/gtest.h>

#include "cairn/place_recognition/lidar_iris.hpp"
#include "cairn/place_recognition/scan_context.hpp"
#include "scan_fixture.hpp"

namespace cairn::place_recognition {
namespace {

OrganizedScan Points(const std::vector<Eigen::Vector3f>& pts) {
  OrganizedScan s;
  s.rows = 1;
  s.cols = static_cast<int>(pts.size());
  s.xyz = pts;
  for (const auto& p : pts) s.range.push_back(p.norm());
  return s;
}

// The reference's binning: ring = ceil(r / 80 * 20), sector = ceil(theta / 360 * 60), both
// clamped to >= 1 and made 0-based; the bin keeps the highest z + 2 m.
TEST(ScanContext, BinsLikeTheReference) {
  const ScanContextPlusPlus sc;
  const auto ctx = sc.Context(Points({{10, 1, -1.0f}, {10, 1, 0.5f}, {-30, -0.01f, 1.0f}, {90, 0, 0}}), Eigen::Vector2f::Zero());
  ASSERT_EQ(ctx.size(), 1200u);
  // (10, 1): r 10.05 -> ring 3 -> index 2; theta 5.7 deg -> sector 1 -> index 0; max z 0.5 + 2.
  EXPECT_FLOAT_EQ(ctx[2 * 60 + 0], 2.5f);
  // (-30, -0.01): r 30 -> ring ceil(7.5) = 8 -> 7; theta 180.02 deg -> ceil(30.003) = 31 -> 30.
  EXPECT_FLOAT_EQ(ctx[7 * 60 + 30], 3.0f);
  // Beyond 80 m: nothing; the rest stays 0.
  int filled = 0;
  for (float v : ctx) filled += v != 0;
  EXPECT_EQ(filled, 2);
}

TEST(ScanContext, RotationIsFoundAndDistanceVanishes) {
  const testing::UrbanScans urban;
  const ScanContextPlusPlus sc;
  const OrganizedScan s = urban.At(1, 2, 0.2);
  const Descriptor d = sc.Describe(s);
  EXPECT_EQ(d.key.size(), 20u);
  EXPECT_EQ(d.alternate_data.size(), 2u);  // the query's root-shifted versions, +-2 m
  EXPECT_FALSE(d.store_alternates);
  for (int sectors : {1, 17, 30, 59}) {
    const Descriptor r = sc.Describe(testing::RotateColumns(s, 30 * sectors));  // 30 columns = one 6 deg sector
    const auto [dist, shift] = sc.ContextDistance(d.data, r.data);
    EXPECT_LT(dist, 0.02) << sectors;
    EXPECT_LT(sc.Distance(d, r), 0.02);
  }
  const Descriptor far = sc.Describe(urban.At(-20, 18, 0.0, 3));
  EXPECT_GT(sc.Distance(d, far), 0.1);
}

TEST(LidarIris, ImageBitsAreHeightSlices) {
  const auto img = LidarIris::IrisImage(Points({{10.5f, 0, -1.2f}, {10.5f, 0, 0.3f}, {-3, -0.01f, 2.5f}}));
  // (10.5, 0): ring 10, yaw 0 + 180 -> column 180; z -1.2 -> slice ceil(3.8) = 4, z 0.3 -> 6.
  EXPECT_EQ(img[10 * 360 + 180], (1 << 4) | (1 << 6));
  // (-3, -0.01): ring 3, yaw -179.8 + 180 = 0.19 -> column 0; z 2.5 -> slice ceil(7.5) = 8 -> 7.
  EXPECT_EQ(img[3 * 360 + 0], 1 << 7);
}

TEST(LidarIris, RotationAndReverseAreFound) {
  const testing::UrbanScans urban;
  const LidarIris iris;
  const OrganizedScan s = urban.At(1, 2, 0.2);
  const Descriptor d = iris.Describe(s);
  for (int degrees : {7, 90, 180, 300}) {
    const Descriptor r = iris.Describe(testing::RotateColumns(s, 5 * degrees));  // 5 columns per degree
    EXPECT_LT(iris.Distance(d, r), 0.05) << degrees;
  }
  const Descriptor far = iris.Describe(urban.At(-20, 18, 0.0, 3));
  EXPECT_GT(iris.Distance(d, far), 0.2);
  EXPECT_EQ(iris.WireBytes(), 80u * 360 + 2u * 640 * 360 / 8);
}

}  // namespace
}  // namespace cairn::place_recognition
