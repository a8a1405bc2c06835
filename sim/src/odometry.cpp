#include "cairn/sim/odometry.hpp"

#include <cmath>

namespace cairn::sim {
namespace {

double YawOf(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

}  // namespace

OdometrySim::OdometrySim(const DriftParams& params, std::uint64_t seed, std::uint64_t robot)
    : p_(params), rng_(Hash(seed, 0x0d0ull), robot) {
  scale_ = p_.scale_sigma * rng_.Normal();
  bias_ = p_.yaw_bias_sigma * rng_.Normal();
  z_rate_ = p_.z_rate_sigma * rng_.Normal();
}

void OdometrySim::Update(const Eigen::Isometry3d& T_world_prev, const Eigen::Isometry3d& T_world_now, double dt) {
  if (!started_) {
    started_ = true;
    T_world_start_ = T_world_prev;
  }
  // True planar increment in the body frame of the previous pose.
  const double yaw_prev = YawOf(T_world_prev.linear()), yaw_now = YawOf(T_world_now.linear());
  const Eigen::Vector3d dp = T_world_now.translation() - T_world_prev.translation();
  const double c = std::cos(yaw_prev), s = std::sin(yaw_prev);
  const double fwd = c * dp.x() + s * dp.y(), lat = -s * dp.x() + c * dp.y();
  const double dpsi = std::atan2(std::sin(yaw_now - yaw_prev), std::cos(yaw_now - yaw_prev));
  const double ds = std::hypot(fwd, lat);

  // Errors: scale, noise per metre, the bias integrated over the interval.
  const double f = 1.0 + scale_;
  const double sq = std::sqrt(ds);
  const double fwd_o = f * fwd + p_.xy_noise * sq * rng_.Normal();
  const double lat_o = f * lat + p_.xy_noise * sq * rng_.Normal();
  const double dpsi_o = dpsi + bias_ * dt + p_.yaw_noise * sq * rng_.Normal();
  bias_ += p_.yaw_bias_walk * std::sqrt(dt) * rng_.Normal();

  const double co = std::cos(yaw_), so = std::sin(yaw_);
  x_ += co * fwd_o - so * lat_o;
  y_ += so * fwd_o + co * lat_o;
  yaw_ += dpsi_o;
  distance_ += ds;
  time_ += dt;

  // z: the true height change relative to the start, plus a drift per metre.
  const double z_true = T_world_now.translation().z() - T_world_start_.translation().z();
  z_ = z_true + z_rate_ * distance_;

  // Roll and pitch are kept true, against gravity: the frame is level, as the positions above are
  // (horizontal increments, the true height change), not tilted as the start pose stood.
  const Eigen::Matrix3d R_now = T_world_now.linear();
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(-YawOf(R_now), Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_now;
  T_odom_base_.linear() = Eigen::AngleAxisd(yaw_, Eigen::Vector3d::UnitZ()).toRotationMatrix() * tilt;
  T_odom_base_.translation() = Eigen::Vector3d(x_, y_, z_);
}

Eigen::Matrix<double, 6, 6> OdometrySim::Covariance() const {
  // What the errors above produce, to first order, for a path of length d over time t.
  const double d = distance_, t = time_;
  const double var_yaw = p_.yaw_noise * p_.yaw_noise * d + std::pow(p_.yaw_bias_sigma * t, 2) +
                         p_.yaw_bias_walk * p_.yaw_bias_walk * t * t * t / 3.0;
  const double var_xy = std::pow(p_.scale_sigma * d, 2) + p_.xy_noise * p_.xy_noise * d + var_yaw * d * d / 3.0;
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  cov(0, 0) = cov(1, 1) = std::max(var_xy, 1e-8);
  cov(2, 2) = std::max(std::pow(p_.z_rate_sigma * d, 2), 1e-8);
  cov(3, 3) = cov(4, 4) = 1e-6;  // roll, pitch: observed through gravity
  cov(5, 5) = std::max(var_yaw, 1e-10);
  return cov;
}

}  // namespace cairn::sim
