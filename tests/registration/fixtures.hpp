// Helpers of the registration tests: the real scan pair's files and perturbations.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include <gtest/gtest.h>

#include "cairn/cloud_io/cloud_io.hpp"
#include "cairn/geometry/trajectory.hpp"
#include "cairn/registration/cloud.hpp"

namespace cairn::registration {

inline Points Load(const std::string& path) {
  auto f = cloud_io::ReadCloud(path);
  EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error());
  return f.ok() ? Sanitize(f->points).points : Points{};
}

inline Eigen::Isometry3d ReadMatrix(const std::string& path) {
  auto T = geometry::ReadTransform(path);
  EXPECT_TRUE(T.ok()) << (T.ok() ? "" : T.error());
  return T.ok() ? *T : Eigen::Isometry3d::Identity();
}

inline Eigen::Isometry3d Perturbation(double dx, double dy, double dz, double roll_deg, double pitch_deg, double yaw_deg) {
  const double d = M_PI / 180;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_deg * d, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(dx, dy, dz);
  return T;
}

}  // namespace cairn::registration
