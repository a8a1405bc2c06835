// cairn-sim's DDS adapter: the Simulator on the mission clock (lockstep stage 0). Per tick it
// applies the latest path commands, steps the world, and publishes odometry, scans, TF, ground
// truth and vehicle status; every second it publishes coverage.
#pragma once

#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cairn/mesh/clock.hpp"
#include "cairn/mesh/service_host.hpp"
#include "cairn/sim.reflect.hpp"
#include "cairn/sim/simulator.hpp"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "nav_msgs/msg/Path.reflect.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"
#include "tf2_msgs/msg/TFMessage.reflect.hpp"

namespace cairn::sim {

struct SimNodeOptions {
  double scan_hz = 10;   ///< scans per robot per sim second (at most one per tick)
  bool lockstep = true;
  /// Lockstep with planning robots: tick k+1 is stepped only once every robot's marker for tick k
  /// (cairn/sim/<robot>/commands) and the plan it names are here, so runs repeat exactly.
  bool await_commands = false;
};

class SimNode {
 public:
  SimNode(mesh::ServiceHost& host, Simulator& sim, SimNodeOptions options);

 private:
  struct RobotIo {
    std::unique_ptr<mesh::Writer<nav_msgs_msg_dds__Odometry_>> odom, truth;
    std::unique_ptr<mesh::Writer<sensor_msgs_msg_dds__PointCloud2_>> points;
    std::unique_ptr<mesh::Writer<cairn_sim_VehicleStatus>> status;
    std::unique_ptr<mesh::Reader<nav_msgs_msg_dds__Path_>> plan;
    /// The current plan in its own frame ("world", "<robot>/odom" or "map") and its id.
    std::vector<Eigen::Vector3d> plan_points;
    std::string plan_frame;
    std::uint64_t plan_id = 0;
    Eigen::Isometry3d T_map_odom = Eigen::Isometry3d::Identity();
    double next_scan_s = 0;
    std::int64_t last_status_ns = -1;
    DriveMode last_mode = DriveMode::kIdle;
    std::string rejection;  ///< why the last plan was refused, until a good one arrives
    std::unique_ptr<mesh::Reader<cairn_sim_CommandsSent>> commands;
    std::uint64_t plan_stamp = 0;     ///< header stamp of the last plan taken (kept or refused)
    std::uint64_t marker_tick = 0;    ///< the robot's last end-of-tick marker ...
    std::uint64_t marker_plan = 0;    ///< ... and the plan it names
    bool awaited = true;              ///< false after its marker timed out, until one comes again
  };

  void Pump();
  /// Whether robot i's commands for the tick before `tick` are all here (takes what arrived).
  bool CommandsIn(std::size_t i, std::uint64_t tick);
  void OnTick(const cairn_clock_Tick& tick);
  void TakeCommands(std::size_t i, RobotIo& io);
  void TakeMarkers(RobotIo& io);  ///< the robots' end-of-tick markers that arrived
  void ApplyPlan(std::size_t i, RobotIo& io);
  void Publish(std::size_t i, RobotIo& io, std::int64_t stamp_ns, bool scan);
  void PublishCoverage(std::int64_t stamp_ns);
  mesh::Status Info(cairn_sim_InfoReply& reply);
  mesh::Status Render(const cairn_sim_RenderRequest& request, cairn_sim_RenderReply& reply);

  mesh::ServiceHost& host_;
  Simulator& sim_;
  SimNodeOptions options_;
  mesh::ClockFollower clock_;
  std::vector<RobotIo> robots_;
  std::unique_ptr<mesh::Writer<tf2_msgs_msg_dds__TFMessage_>> tf_;
  std::unique_ptr<mesh::Reader<tf2_msgs_msg_dds__TFMessage_>> tf_in_;  ///< map -> <robot>/odom
  std::unique_ptr<mesh::Writer<cairn_sim_Coverage>> coverage_;
  std::int64_t now_ns_ = 0;
  std::int64_t next_coverage_ns_ = 0;
  std::deque<cairn_clock_Tick> pending_;  ///< ticks waiting for the robots' commands
  std::chrono::steady_clock::time_point waiting_since_;
};

/// The scan as an organized PointCloud2 (fields x y z intensity time: float32, ring: uint16; 24 bytes
/// a point; NaN where nothing returned).
void ToPointCloud2(const Scan& scan, const std::string& frame, std::int64_t stamp_ns, sensor_msgs_msg_dds__PointCloud2_& out);

}  // namespace cairn::sim
