// Odometry drift statistics over many runs match the configured error model.
#include <gtest/gtest.h>

#include <cmath>

#include "cairn/sim/odometry.hpp"

namespace cairn::sim {
namespace {

struct Drive {
  double along, lateral, yaw;  // final errors
};

// Straight along +x at 1 m/s for T seconds, 10 Hz updates.
Drive DriveStraight(const DriftParams& p, std::uint64_t seed, double T) {
  OdometrySim o(p, seed, 0);
  Eigen::Isometry3d prev = Eigen::Isometry3d::Identity();
  const double dt = 0.1;
  for (int k = 1; k <= static_cast<int>(T / dt); ++k) {
    Eigen::Isometry3d now = Eigen::Isometry3d::Identity();
    now.translation().x() = k * dt;
    o.Update(prev, now, dt);
    prev = now;
  }
  const Eigen::Isometry3d& e = o.T_odom_base();
  return {e.translation().x() - T, e.translation().y(), std::atan2(e.linear()(1, 0), e.linear()(0, 0))};
}

double Std(const std::vector<double>& v) {
  double m = 0, s = 0;
  for (double x : v) m += x;
  m /= v.size();
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

TEST(Odometry, ScaleErrorDominatesAlongTrack) {
  DriftParams p = DriftParams::None();
  p.scale_sigma = 0.01;
  std::vector<double> along;
  for (std::uint64_t seed = 1; seed <= 2000; ++seed) along.push_back(DriveStraight(p, seed, 100).along);
  EXPECT_NEAR(Std(along), 0.01 * 100, 0.1 * 1.0);  // sigma_s * D, within 10 %
}

TEST(Odometry, YawBiasAndItsRandomWalkGiveTheAnalyticHeadingAndLateralSpread) {
  DriftParams p = DriftParams::None();
  p.yaw_bias_sigma = 2e-4;
  p.yaw_bias_walk = 5e-5;
  const double T = 100, v = 1;
  std::vector<double> yaw, lat;
  for (std::uint64_t seed = 1; seed <= 2000; ++seed) {
    const Drive d = DriveStraight(p, seed, T);
    yaw.push_back(d.yaw);
    lat.push_back(d.lateral);
  }
  // psi(T) = b0 T + w int W:        var = (s0 T)^2 + sw^2 T^3 / 3
  // y(T) = v int psi:               var = v^2 ((s0 T^2 / 2)^2 + sw^2 T^5 / 20)
  const double s0 = p.yaw_bias_sigma, sw = p.yaw_bias_walk;
  const double yaw_sigma = std::sqrt(std::pow(s0 * T, 2) + sw * sw * std::pow(T, 3) / 3);
  const double lat_sigma = v * std::sqrt(std::pow(s0 * T * T / 2, 2) + sw * sw * std::pow(T, 5) / 20);
  EXPECT_NEAR(Std(yaw), yaw_sigma, 0.1 * yaw_sigma);
  EXPECT_NEAR(Std(lat), lat_sigma, 0.12 * lat_sigma);
}

TEST(Odometry, WhiteNoiseGrowsWithTheSquareRootOfDistance) {
  DriftParams p = DriftParams::None();
  p.yaw_noise = 1e-3;
  std::vector<double> yaw;
  for (std::uint64_t seed = 1; seed <= 2000; ++seed) yaw.push_back(DriveStraight(p, seed, 100).yaw);
  EXPECT_NEAR(Std(yaw), 1e-3 * std::sqrt(100.0), 0.1 * 1e-2);
}

TEST(Odometry, DefaultDriftIsOneToTwoPercentOfDistance) {
  const DriftParams p;
  for (double T : {100.0, 300.0}) {
    double sum2 = 0;
    const int n = 500;
    for (std::uint64_t seed = 1; seed <= n; ++seed) {
      const Drive d = DriveStraight(p, seed, T);
      sum2 += d.along * d.along + d.lateral * d.lateral;
    }
    const double rms_percent = 100 * std::sqrt(sum2 / n) / T;
    EXPECT_GT(rms_percent, 0.7) << T;
    EXPECT_LT(rms_percent, 2.5) << T;
  }
}

TEST(Odometry, SameSeedSameDriftOtherRobotOtherDrift) {
  const DriftParams p;
  EXPECT_EQ(OdometrySim(p, 5, 0).scale_error(), OdometrySim(p, 5, 0).scale_error());
  EXPECT_NE(OdometrySim(p, 5, 0).scale_error(), OdometrySim(p, 5, 1).scale_error());
  EXPECT_NE(OdometrySim(p, 5, 0).scale_error(), OdometrySim(p, 6, 0).scale_error());
}

TEST(Odometry, NoDriftIsExact) {
  const Drive d = DriveStraight(DriftParams::None(), 1, 50);
  EXPECT_NEAR(d.along, 0, 1e-9);
  EXPECT_NEAR(d.lateral, 0, 1e-9);
  EXPECT_NEAR(d.yaw, 0, 1e-12);
}

// From a start pitched up a 3 degree slope and rolled 2 degrees, up the slope and over a crest
// onto the level: without drift the odometry is the true motion in a level frame at the start's
// position and heading (the map of a robot starting on a slope is not tilted by it).
TEST(Odometry, TheFrameIsLevelWhereverTheRobotStarts) {
  const auto pose = [](double x, double y, double z, double yaw, double pitch, double roll) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, z);
    return T;
  };
  const double yaw = 0.7, slope = -3.0 * M_PI / 180.0, roll = 2.0 * M_PI / 180.0;  // nose up: negative pitch about y
  std::vector<Eigen::Isometry3d> path;
  for (int k = 0; k <= 200; ++k) {  // 20 m up the slope, then 20 m on the level
    const double s = 0.2 * k, up = std::min(s, 20.0);
    const bool level = s > 20.0;
    path.push_back(pose(3 + s * std::cos(yaw), -2 + s * std::sin(yaw), 1.5 + up * std::tan(-slope), yaw, level ? 0.0 : slope, level ? 0.0 : roll));
  }
  OdometrySim o(DriftParams::None(), 1, 0);
  const Eigen::Isometry3d T_world_level_start = pose(3, -2, 1.5, yaw, 0, 0);
  for (std::size_t k = 1; k < path.size(); ++k) {
    o.Update(path[k - 1], path[k], 0.2);
    const Eigen::Isometry3d expected = T_world_level_start.inverse() * path[k];
    EXPECT_LT((o.T_odom_base().translation() - expected.translation()).norm(), 1e-6) << "step " << k;
    EXPECT_LT(Eigen::AngleAxisd(o.T_odom_base().linear().transpose() * expected.linear()).angle(), 1e-9) << "step " << k;
  }
}

}  // namespace
}  // namespace cairn::sim
