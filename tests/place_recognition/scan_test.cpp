#include "cairn/place_recognition/scan.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace cairn::place_recognition {
namespace {

TEST(Scan, ProjectionFollowsTheSpinningLidarLayout) {
  // 4 rows of 7.5 deg from +15 to -15 deg, 8 columns: column c looks along pi - 2 pi (c + 0.5) / 8.
  const std::vector<Eigen::Vector3f> pts = {
      {-10, -0.1f, 0.5f},     // behind, 2.9 deg up: azimuth -pi + 0.01 -> column 7, row 1
      {10, 0.1f, 0.5f},       // ahead: azimuth 0.01 -> column 3, row 1
      {5, 0.05f, 0.25f},      // the same cell, nearer: kept
      {1, 10, -2.5f},         // left, 14 deg down: azimuth 1.47 -> column 2, row 3
      {std::nanf(""), 0, 0},  // dropped
  };
  const OrganizedScan s = ProjectToRangeImage(pts, 4, 8, 15, -15);
  EXPECT_EQ(s.returns(), 3u);
  EXPECT_NEAR(s.Range(1, 7), std::sqrt(100.01 + 0.25), 1e-4);
  EXPECT_NEAR(s.Range(1, 3), std::sqrt(25.0025 + 0.0625), 1e-4);
  EXPECT_NEAR(s.Range(3, 2), std::sqrt(1 + 100 + 6.25), 1e-4);
  EXPECT_EQ(s.xyz[1 * 8 + 3], Eigen::Vector3f(5, 0.05f, 0.25f));
  EXPECT_TRUE(Validate(s).ok());
}

// Rows centred on the beams: 4 beams at +15, +5, -5, -15 deg; a point on each beam lands in its
// row (the plain projection over +-15 deg would put the outer beams on the image's edges).
TEST(Scan, ProjectionToBeamsCentresTheRowsOnTheBeams) {
  std::vector<Eigen::Vector3f> pts;
  for (const double deg : {15.0, 5.0, -5.0, -15.0}) pts.push_back({10, 0.1f, static_cast<float>(10 * std::tan(deg * M_PI / 180))});
  const OrganizedScan s = ProjectToBeams(pts, 4, 8, 15, -15);
  ASSERT_EQ(s.returns(), 4u);
  for (int row = 0; row < 4; ++row) EXPECT_GT(s.Range(row, 3), 0) << row;
}

// A cloud with the driver's laser numbers: the ring is the row whichever way the rings count
// (Velodyne from the lowest beam, Ouster from the highest), the same image either way.
TEST(Scan, ProjectionByRingTakesTheRingAsTheRowEitherWayItCounts) {
  std::vector<Eigen::Vector3f> pts;
  std::vector<int> up, down;  // ring 0 the lowest beam / the highest
  for (int beam = 0; beam < 4; ++beam) {  // beam 0 the highest: +15, +5, -5, -15 deg
    const double elevation = (15.0 - 10.0 * beam) * M_PI / 180;
    for (int c = 0; c < 8; ++c) {
      const double azimuth = M_PI - 2 * M_PI * (c + 0.5) / 8;
      const double r = 5 + beam + 0.1 * c;
      pts.push_back(Eigen::Vector3d(r * std::cos(elevation) * std::cos(azimuth), r * std::cos(elevation) * std::sin(azimuth), r * std::sin(elevation)).cast<float>());
      up.push_back(3 - beam);
      down.push_back(beam);
    }
  }
  const auto a = ProjectByRing(pts, up, 4, 8), b = ProjectByRing(pts, down, 4, 8);
  ASSERT_TRUE(a.ok()) << a.error();
  ASSERT_TRUE(b.ok()) << b.error();
  for (int row = 0; row < 4; ++row) {
    for (int c = 0; c < 8; ++c) {
      EXPECT_NEAR(a->Range(row, c), 5 + row + 0.1 * c, 1e-4) << row << " " << c;
      EXPECT_EQ(a->Range(row, c), b->Range(row, c));
    }
  }
  up[5] = 4;
  EXPECT_EQ(ProjectByRing(pts, up, 4, 8).error(), "point 5: ring 4 outside the LiDAR's 4 rows");
  up.pop_back();
  EXPECT_EQ(ProjectByRing(pts, up, 4, 8).error(), "31 ring numbers for 32 points");
}

TEST(Scan, ValidateNamesTheProblem) {
  OrganizedScan s;
  EXPECT_EQ(Validate(s).error(), "scan is 0 x 0 (needs at least 2 rows and 8 columns)");
  s.rows = 2;
  s.cols = 8;
  s.range.assign(16, 0.0f);
  s.xyz.assign(15, Eigen::Vector3f::Zero());
  EXPECT_EQ(Validate(s).error(), "scan of 2 x 8 has 16 ranges and 15 points");
  s.xyz.assign(16, Eigen::Vector3f(std::nanf(""), 0, 0));
  EXPECT_EQ(Validate(s).error(), "scan has no returns");
  s.range[3] = 4;
  EXPECT_EQ(Validate(s).error(), "scan point 3 is not finite but has a range");
  s.range[3] = -1;
  EXPECT_EQ(Validate(s).error(), "scan range 3 is not a finite non-negative number");
}

}  // namespace
}  // namespace cairn::place_recognition
