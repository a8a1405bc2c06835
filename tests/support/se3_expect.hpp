// SE(3) tolerance checks for tests: translation [m] and rotation angle [rad] apart.
#pragma once

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>

namespace cairn::testing {

inline ::testing::AssertionResult PoseNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol_t, double tol_r) {
  const double dt = (a.translation() - b.translation()).norm();
  const double dr = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
  if (dt <= tol_t && std::abs(dr) <= tol_r) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "poses differ by " << dt << " m and " << dr << " rad (tolerance " << tol_t << " m, "
                                       << tol_r << " rad)";
}

}  // namespace cairn::testing
