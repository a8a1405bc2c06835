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
