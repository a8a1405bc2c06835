// Odometry like a LiDAR-inertial front end's: the true motion with a constant distance-scale
// error, a yaw-rate bias doing a random walk, white noise on position and heading, and a z drift
// proportional to distance. Roll and pitch stay true (gravity makes them observable). The odometry
// frame is level, at the robot's start position and heading (a LiDAR-inertial front end aligns its
// frame with gravity; a robot starting on a slope does not tilt its map by the slope). Default
// magnitudes give about 1-2 % of distance travelled, what the paper's standalone Fast-LIO2 shows.
//
// Per metre ds travelled forward and dpsi turned in time dt (body frame increments):
//   ds_odom   = (1 + s) ds + n_p,            s ~ N(0, scale_sigma^2) once,  n_p ~ N(0, xy_noise^2 |ds|)
//   dpsi_odom = dpsi + b dt + n_psi,         n_psi ~ N(0, yaw_noise^2 |ds|)
//   b(t) = b0 + yaw_bias_walk W(t),          b0 ~ N(0, yaw_bias_sigma^2)
//   z_odom    = z_true + k_z * distance,     k_z ~ N(0, z_rate_sigma^2) once
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "cairn/sim/rng.hpp"

namespace cairn::sim {

struct DriftParams {
  double scale_sigma = 0.008;     ///< distance scale error, 1 sigma
  double yaw_bias_sigma = 5e-5;   ///< initial yaw-rate bias [rad/s]
  double yaw_bias_walk = 1e-5;    ///< bias random walk [rad/s/sqrt(s)]
  double yaw_noise = 3e-4;        ///< heading noise [rad/sqrt(m)]
  double xy_noise = 2e-3;         ///< position noise [m/sqrt(m)]
  double z_rate_sigma = 0.002;    ///< z drift per metre, 1 sigma [m/m]

  static DriftParams None() { return {0, 0, 0, 0, 0, 0}; }
  /// Every error times k (0: perfect odometry).
  DriftParams Scaled(double k) const { return {k * scale_sigma, k * yaw_bias_sigma, k * yaw_bias_walk, k * yaw_noise, k * xy_noise, k * z_rate_sigma}; }
};

class OdometrySim {
 public:
  /// `seed` and `robot` pick this robot's errors (same pair, same drift).
  OdometrySim(const DriftParams& params, std::uint64_t seed, std::uint64_t robot);

  /// Integrates the true motion from T_world_prev to T_world_now over dt.
  void Update(const Eigen::Isometry3d& T_world_prev, const Eigen::Isometry3d& T_world_now, double dt);

  /// Pose of the base in the odometry frame (at the start: its roll and pitch only).
  const Eigen::Isometry3d& T_odom_base() const { return T_odom_base_; }
  /// Covariance of T_odom_base, ROS order (x, y, z, rot x, rot y, rot z), 6x6.
  Eigen::Matrix<double, 6, 6> Covariance() const;

  double distance_m() const { return distance_; }
  double scale_error() const { return scale_; }
  double yaw_bias() const { return bias_; }

 private:
  DriftParams p_;
  Stream rng_;
  double scale_, bias_, z_rate_;
  double distance_ = 0, time_ = 0;
  double x_ = 0, y_ = 0, yaw_ = 0, z_ = 0;
  Eigen::Isometry3d T_odom_base_ = Eigen::Isometry3d::Identity();
  bool started_ = false;
  Eigen::Isometry3d T_world_start_ = Eigen::Isometry3d::Identity();
};

}  // namespace cairn::sim
