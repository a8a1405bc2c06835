// The simulator: a world, its scene and navigation grid, and the robots in it (vehicle,
// odometry, LiDAR). Pure and deterministic: the same world, config and commands give the same
// poses, odometry and scans, whatever the thread count.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cairn/sim/lidar.hpp"
#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/odometry.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/vehicle.hpp"
#include "cairn/sim/world.hpp"

namespace cairn::sim {

struct SimRobotSpec {
  std::string id;
  Pose2 start;
  LidarModel lidar;
  VehicleParams vehicle;
  DriftParams drift;
};

struct SimConfig {
  std::uint64_t seed = 1;
  NavParams nav;
  bool scan_noise = true;
  double coverage_radius_m = 10.0;  ///< how far a scan counts as having seen the ground
  int coverage_every = 5;           ///< scans per coverage update (coverage changes slowly)
};

class Simulator {
 public:
  Simulator(World world, SimConfig config, std::vector<SimRobotSpec> robots);

  /// Moves every robot by dt [s] and updates their odometry.
  void Step(double dt);
  /// The robot's next scan, cast at its current pose (and counted for coverage).
  Scan TakeScan(std::size_t robot);
  void SetPath(std::size_t robot, std::vector<Eigen::Vector2d> waypoints, std::uint64_t id);
  /// A path in the robot's odometry frame. The controller steers by belief: a waypoint goes where
  /// the true vehicle ends up when its odometry says it is there. Call again (same id) every step
  /// to re-anchor it as the odometry drifts.
  void FollowInOdometryFrame(std::size_t robot, const std::vector<Eigen::Vector3d>& waypoints_odom, std::uint64_t id);

  std::size_t robot_count() const { return robots_.size(); }
  const std::string& robot_id(std::size_t i) const { return robots_[i].spec.id; }
  const Vehicle& vehicle(std::size_t i) const { return robots_[i].vehicle; }
  const OdometrySim& odometry(std::size_t i) const { return robots_[i].odometry; }
  const LidarModel& lidar(std::size_t i) const { return robots_[i].spec.lidar; }
  std::uint64_t scans_taken(std::size_t i) const { return robots_[i].scans; }

  const World& world() const { return world_; }
  const Scene& scene() const { return *scene_; }
  const NavGrid& nav() const { return *nav_; }
  double time_s() const { return time_; }

  /// Explorable area seen by any robot, and the share of the explorable area it is.
  double CoveredArea() const;
  double Coverage() const;
  double CoveredAreaOf(std::size_t robot) const;
  /// Per nav cell (NavGrid::Index): whether some robot's LiDAR has seen its explorable ground.
  const std::vector<std::uint8_t>& team_seen() const { return team_seen_; }

 private:
  struct Robot {
    SimRobotSpec spec;
    BeamTable beams;
    Vehicle vehicle;
    OdometrySim odometry;
    std::uint64_t scans = 0;
    std::vector<std::uint8_t> seen;  // per nav cell
    std::size_t seen_cells = 0;
  };
  void UpdateBodies();
  void MarkCoverage(Robot& r, std::size_t index, const Scan& scan, const Eigen::Isometry3d& T_world_sensor);

  World world_;
  SimConfig config_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<NavGrid> nav_;
  std::vector<Robot> robots_;
  std::vector<std::uint8_t> team_seen_;
  std::size_t team_seen_cells_ = 0;
  double time_ = 0;
};

}  // namespace cairn::sim
