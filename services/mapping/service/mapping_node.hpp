// cairn-mapping's DDS adapter: one robot's Mapper on the mission clock (lockstep stage 2).
// Per tick: the robot's scans and odometry in (rt/<robot>/points, rt/<robot>/odom), the team's
// messages in (TeamLink), the Mapper's records appended to the store before anything it says
// goes out, its messages sent, and its trajectory estimate published (rt/<robot>/trajectory)
// when it changed; its frontier viewpoints (V_task) go to the team at 1 Hz, and with --explore
// the exploration tick (explore::Explorer over the planning services) sends rt/<robot>/plan. On start the store is replayed, so a restarted service continues where it
// stopped (kill -9 included).
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "cairn/explore/absence.hpp"
#include "cairn/explore/explorer.hpp"
#include "cairn/mapper/mapper.hpp"
#include "cairn/mesh/clock.hpp"
#include "cairn/mesh/service_host.hpp"
#include "cairn/mesh/team.hpp"
#include "cairn/sim.reflect.hpp"
#include "cairn/store/record_store.hpp"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "nav_msgs/msg/Path.reflect.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"

namespace cairn::mapping_service {

struct NodeOptions {
  std::string robot;
  bool lockstep = true;
  mesh::TeamMode team_mode = mesh::TeamMode::kRelay;
  std::string store_path;  ///< empty: nothing persisted
  bool explore = false;    ///< run the exploration tick: allocate, select loops, refine, drive
  std::string allocator;   ///< the planning service instances to call (default <robot>/<service>)
  std::string loop_selector;
  std::string refiner;
  explore::ExploreOptions exploration;
  double absent_after_s = 5.0;  ///< a peer silent this long (sim time) leaves the allocation; its tasks are shared out
  /// Unorganized scans (a driver's PointCloud2 of height 1) binned into this range image; none:
  /// only organized scans are taken (the simulator's).
  std::optional<place_recognition::BeamLayout> lidar;
};

struct RecoveryStats {
  std::size_t records = 0, keyframes = 0, loops = 0, deltas = 0;
};

class MappingNode {
 public:
  /// Opens the store and replays it; an error (bad store, another robot's) stops the service.
  static Result<std::unique_ptr<MappingNode>> Create(mesh::ServiceHost& host, NodeOptions options, mapper::MapperConfig config);

  const RecoveryStats& recovered() const { return recovered_; }

 private:
  MappingNode(mesh::ServiceHost& host, NodeOptions options, mapper::MapperConfig config);
  void JoinClock();
  void Pump();
  void OnTick(const cairn_clock_Tick& tick);
  void TakeSensors();
  void DrainSensors();
  bool SensorsComplete(std::int64_t tick_ns) const;
  void TakeTeam();
  void Flush();
  void PublishTrajectory(std::int64_t stamp_ns);
  void PublishTasks(std::int64_t now_ns);
  void Explore(std::int64_t now_ns);
  void TakeRefusals(std::int64_t now_ns);
  void PublishState(std::int64_t now_ns);
  void Count(const std::string& what, const std::string& error);
  void UpdateCounters();

  mesh::ServiceHost& host_;
  NodeOptions options_;
  mapper::Mapper mapper_;
  std::unique_ptr<store::RecordStore> store_;
  mesh::TeamLink team_;
  std::unique_ptr<mesh::ClockFollower> clock_;  ///< joined last: after recovery and once the team link is up
  mesh::Reader<sensor_msgs_msg_dds__PointCloud2_> points_;
  mesh::Reader<nav_msgs_msg_dds__Odometry_> odom_;
  mesh::Writer<nav_msgs_msg_dds__Path_> trajectory_;
  std::map<std::int64_t, Eigen::Isometry3d> odometry_;                       ///< recent odometry by stamp [ns]
  std::deque<std::pair<std::int64_t, place_recognition::OrganizedScan>> scans_;  ///< waiting for their odometry
  std::deque<cairn_clock_Tick> pending_;  ///< ticks waiting for the radio's deliveries and the sensors
  std::int64_t last_scan_ns_ = -1, scan_period_ns_ = 0;  ///< the scans' cadence, as seen
  std::chrono::steady_clock::time_point waiting_since_;
  std::int64_t next_tasks_ns_ = 0;
  std::int64_t now_ns_ = 0;  ///< the tick being worked
  std::vector<frontier::Viewpoint> own_tasks_;
  std::map<std::string, explore::PeerReport> peers_;  ///< what each peer said last, in its frame
  std::map<std::string, std::int64_t> heard_ns_;  ///< each peer's last task message (sim time)
  std::unique_ptr<explore::Planners> planners_;
  explore::Explorer explorer_;
  explore::AbsenceWatch absences_;  ///< peers counted absent, and when their tasks were shared out
  explore::TickPlan last_plan_;
  std::unique_ptr<mesh::Reader<cairn_sim_VehicleStatus>> vehicle_;  ///< the base's controller: refusals
  std::int64_t status_ns_ = -1;  ///< stamp of the latest vehicle status
  bool blocked_ = false;         ///< ... and whether it says blocked by an obstacle
  std::unique_ptr<mesh::Writer<cairn_sim_CommandsSent>> commands_;  ///< lockstep: the end-of-tick marker for the simulator
  std::uint64_t plan_id_ = 0;    ///< stamp of the last plan written [ns]
  std::unique_ptr<mesh::Writer<cairn_team_RobotState>> state_;  ///< cairn/robots/<robot>/state, every tick
  cairn_team_RobotMode mode_ = cairn_team_IDLE;  ///< from the last exploration tick
  std::int64_t next_refusal_ns_ = 0;
  std::size_t refusals_ = 0;
  std::unique_ptr<mesh::Writer<nav_msgs_msg_dds__Path_>> plan_;
  std::uint64_t plans_ = 0, plans_refined_ = 0, plans_escaped_ = 0, loop_waypoints_ = 0;
  double planning_ms_total_ = 0;
  std::size_t published_keyframes_ = 0;
  std::size_t published_solves_ = 0;
  std::map<std::string, std::size_t> errors_;
  std::set<std::string> reasons_;  ///< refusal messages logged already
  RecoveryStats recovered_;
  std::mutex counters_mutex_;  ///< Metrics runs on the RPC dispatch thread
  std::vector<std::pair<std::string, double>> counters_;
};

}  // namespace cairn::mapping_service
