// A ground vehicle: unicycle kinematics with speed, acceleration and turn-rate limits, following a
// path by pure pursuit. It never enters what the navigation grid says is blocked, nor another
// robot's footprint. Like a real base's local planner over its live costmap, it finds its own way
// around an obstacle on the path (a parked car, a curb's corner, a robot that does not move off)
// within a few metres, over the navigation grid, and rejoins the path behind it; where there is
// none it stops and says why.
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
  double detour_radius_m = 10.0;  ///< how far the local planner looks for a way around (0: never)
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
  /// A way from here around what blocks the path, back onto it behind the obstacle (false: none
  /// within detour_radius_m).
  bool PlanDetour(const NavGrid& nav, const std::vector<Eigen::Vector2d>& others);
  /// Speed and turn rate toward `target` by pure pursuit, turning on the spot when it lies more
  /// than `turn_above` [rad] off the heading, slow enough to stop in `stop_in` [m].
  void Steer(const Eigen::Vector2d& target, double turn_above, double stop_in, double& v_des, double& w_des, double& heading_error) const;

  VehicleParams p_;
  VehicleState s_;
  std::vector<Eigen::Vector2d> path_;
  std::size_t progress_ = 0;  ///< index of the path segment reached
  std::vector<Eigen::Vector2d> detour_;  ///< the local planner's way around, empty when on the path
  std::size_t detour_next_ = 0;          ///< the detour vertex driven to
  std::size_t rejoin_ = 0;               ///< the path segment the detour ends on
  double since_detour_s_ = 1e9;          ///< time since the last detour search [s]
  double waiting_s_ = 0;                 ///< how long another robot has stood in the way [s]
};

}  // namespace cairn::sim
