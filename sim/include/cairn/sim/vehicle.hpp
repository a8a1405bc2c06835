// A ground vehicle: unicycle kinematics with speed, acceleration and turn-rate limits, following a
// path by pure pursuit. It never enters what the navigation grid says is blocked, nor another
// robot's footprint: a blocked vehicle stops and says why.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "cairn/sim/navgrid.hpp"

namespace cairn::sim {

struct VehicleParams {
  double max_speed_mps = 1.2;
  double max_accel_mps2 = 1.0;
  double max_yaw_rate = 1.0;      ///< [rad/s]
  double max_yaw_accel = 3.0;     ///< [rad/s^2]
  double length_m = 0.8, width_m = 0.6, height_m = 0.5;  ///< body box
  double sensor_height_m = 0.75;  ///< LiDAR above the ground [m]
  double lookahead_m = 1.2;
  double goal_tolerance_m = 0.3;
};

enum class DriveMode : std::uint8_t { kIdle, kMoving, kBlocked, kArrived };
const char* ToString(DriveMode mode);

struct VehicleState {
  double x = 0, y = 0, yaw = 0;  ///< planar pose in the world [m, rad]
  double v = 0, w = 0;           ///< speed and turn rate [m/s, rad/s]
  double z = 0, roll = 0, pitch = 0;
  double odometer_m = 0;         ///< distance driven
  DriveMode mode = DriveMode::kIdle;
  std::string reason;            ///< why it is blocked
  std::uint64_t path_id = 0;
};

class Vehicle {
 public:
  Vehicle(const VehicleParams& params, const Pose2& start, const NavGrid& nav);

  /// Follows `waypoints` (world x, y) from now on; an empty path stops the vehicle.
  void SetPath(std::vector<Eigen::Vector2d> waypoints, std::uint64_t id);
  /// Advances by dt [s] (sub-stepped); `others` are the other robots' positions.
  void Step(double dt, const NavGrid& nav, const std::vector<Eigen::Vector2d>& others);

  const VehicleState& state() const { return s_; }
  const VehicleParams& params() const { return p_; }
  /// Ground truth pose of the base (centre of the body's bottom face), z up.
  Eigen::Isometry3d T_world_base() const;
  Eigen::Isometry3d T_world_sensor() const;

 private:
  void SubStep(double dt, const NavGrid& nav, const std::vector<Eigen::Vector2d>& others);
  void Settle(const NavGrid& nav);

  VehicleParams p_;
  VehicleState s_;
  std::vector<Eigen::Vector2d> path_;
  std::size_t progress_ = 0;  ///< index of the path segment reached
};

}  // namespace cairn::sim
