// A scripted team mapping run in one process: the simulator drives the robots along legs of
// waypoints, each robot's Mapper gets a scan whenever its odometry moved a keyframe's distance,
// and every message goes through team.idl (quantized and compressed as the service sends it,
// its CDR size counted per channel) to every other robot at once (an ideal radio). For the mapping tests
// and the communication / CPU figures (cairn-bench-mapping).
#pragma once

#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cairn/explore/explorer.hpp"
#include "cairn/geometry/trajectory.hpp"
#include "cairn/mapper/mapper.hpp"
#include "cairn/result.hpp"
#include "cairn/sim/simulator.hpp"
#include "metrics.hpp"
#include "radio/radio_model.hpp"

namespace cairn::evaluation {

/// The ring yard: an 80 m square with an off-centre block inside a ring road 15 m out and
/// buildings of many sizes beyond it (a square block at the centre would make opposite sides of
/// the ring one place turned by 180 deg).
sim::World RingWorld();

/// A robot with odometry that drifts mostly in heading, as LiDAR-inertial odometry does (scale
/// within 0.2 %): loops correct heading drift, nothing relative corrects scale.
sim::SimRobotSpec HeadingDriftRobot(const std::string& id, sim::Pose2 start, double yaw_drift_scale);

struct ChannelBytes {
  std::size_t messages = 0;
  std::size_t bytes = 0;            ///< CDR payload as sent (sum over messages, before copies to each peer)
  std::size_t delivered_bytes = 0;  ///< ... times the robots it is for (a broadcast reaches every other robot)
};

struct ExplorationStats {
  std::size_t plans = 0, refined = 0, kept = 0, escaped = 0, loop_waypoints = 0, idle_ticks = 0;
  std::size_t refusals = 0;  ///< the vehicle stopped at an obstacle the map did not show
  double allocate_ms = 0, select_ms = 0, refine_ms = 0;  ///< wall time, summed
  std::size_t errors = 0;
  std::string last_error;
  std::map<std::string, std::size_t> idle;  ///< ticks without a path, by reason
  std::size_t shared_goals = 0;  ///< (tick, robot pair) with both robots' goals within 2 m (the same place)
  std::size_t replans = 0;       ///< blocked goals re-allocated within their tick (explore::TickPlan::replans)
  std::size_t spent_found = 0;   ///< peers' tasks found spent in a robot's horizon (explore::TickPlan::spent_found)
  std::size_t spent_heard = 0;   ///< spent places heard from the peers
  std::map<std::string, std::size_t> goal_drops;  ///< goals given up, by why (explore::TickPlan::goal_dropped)
  std::map<std::string, std::size_t> blocked_by;  ///< ways blocked where the robot stood, by the local plan's reason (TickPlan::blocked_reason)
  /// Per robot (team order), its ticks by what it did: "driving", "backtracking", the idle reason
  /// (explore::TickPlan::idle_reason), "planning error", or "vehicle blocked: obstacle" / "vehicle
  /// blocked: robot" when it had a path but its vehicle stood blocked at the tick.
  std::vector<std::map<std::string, std::size_t>> states;
  /// Per robot, its runs of consecutive ticks in one state other than driving.
  struct Stretch {
    double from_s = 0, to_s = 0;  ///< the first and the last tick of the run [s]
    std::string state;
  };
  std::vector<std::vector<Stretch>> stretches;
};

/// One exploration tick as TeamRun::on_tick sees it: per robot (team order) its plan (its world
/// frame; default-constructed after a planning error) and its state (ExplorationStats::states).
struct TickSnapshot {
  double t_s = 0;
  std::vector<explore::TickPlan> plans;
  std::vector<std::string> states;
};

/// Whether a tick state counts as productive (the robot had a path and its vehicle moved on it).
bool Productive(const std::string& state);

/// A robot whose state was productive at every tick of the last window_s and that stands less
/// than min_m from where it stood at the window's start makes no progress (it turns or dithers
/// in place on a path it does not follow): its tick state is "no progress (<state>)", not
/// productive. Fed a robot's ticks in time order.
class ProgressWindow {
 public:
  explicit ProgressWindow(double window_s = 5.0, double min_m = 0.5) : window_s_(window_s), min_m_(min_m) {}
  std::string Judge(double t_s, const Eigen::Vector2d& at, const std::string& state);

 private:
  double window_s_, min_m_;
  std::deque<std::pair<double, Eigen::Vector2d>> stood_;  ///< (tick time, place) of the productive ticks in the window
};

class TeamRun {
 public:
  TeamRun(sim::World world, std::vector<sim::SimRobotSpec> specs, mapper::MapperConfig config, sim::SimConfig sim_config = {});

  /// Closed-loop exploration, the in-process counterpart of a mission with mapping and the three
  /// planners: every `tick_s` each robot's tasks go to the team (TaskViewpoints through the wire,
  /// sizes counted) and its Explorer plans over direct calls into the planning cores; the plan
  /// drives its vehicle in the odometry frame. Legs are then not used.
  void EnableExploration(explore::ExploreOptions options, double tick_s = 1.0);
  /// Run stops once the team's coverage reaches this (0: never early) ...
  double coverage_goal = 0;
  /// ... or once no robot has had a path for this long [s] (exploration only): finished() says
  /// "no task left" when every robot said so at the last tick, else "stalled: " and the states.
  double idle_end_s = 10;
  /// Called after every exploration tick (for traces).
  std::function<void(const TickSnapshot&)> on_tick;

  /// Waypoint legs per robot, driven one after another (a path that passes its own start
  /// confuses pure pursuit).
  std::vector<std::deque<std::vector<Eigen::Vector2d>>> legs;

  /// Whether robot `to` receives `message` from robot `from` (default: always): a link outage or
  /// loss in the tests.
  std::function<bool(std::size_t from, std::size_t to, const mapper::Outgoing& message)> deliver;

  /// The radio between the robots (delay, bandwidth, loss, range), as the mission's relay models
  /// it; without one every message arrives at once. Set before Run.
  void SetRadio(const radio::LinkConfig& config, std::uint64_t seed);

  /// Drives for `seconds` of sim time; an error names a message a mapper refused.
  Result<void> Run(double seconds);
  bool AllArrived() const;

  std::size_t size() const { return mappers_.size(); }
  mapper::Mapper& mapper(std::size_t i) { return *mappers_[i]; }
  const sim::Simulator& sim() const { return sim_; }
  sim::Simulator& sim() { return sim_; }
  const geometry::Trajectory& truth(std::size_t i) const { return truth_[i]; }
  /// Robot i's true pose at one of its keyframe stamps (within 1 ms); none for another stamp.
  std::optional<Eigen::Isometry3d> TruthAt(std::size_t i, double stamp_s) const;
  const geometry::Trajectory& odometry(std::size_t i) const { return odometry_[i]; }
  /// Per channel (team.idl names), what all robots sent.
  const std::map<std::string, ChannelBytes>& traffic() const { return traffic_; }
  /// The radio (SetRadio), or null for the ideal one.
  const radio::RadioModel* radio() const { return radio_.get(); }
  std::size_t keyframes() const;
  /// Ground-truth positions every step, per robot; coverage every second (t, fraction).
  const std::vector<Track>& tracks() const { return tracks_; }
  const std::vector<std::pair<double, double>>& coverage() const { return coverage_; }
  const ExplorationStats& exploration() const { return stats_; }
  /// Why Run stopped early ("coverage goal", "no task left"), empty when it ran its time.
  const std::string& finished() const { return finished_; }

 private:
  Result<void> Exchange();
  Result<void> Deliver(std::size_t from, std::size_t to, const char* channel, const mapper::Outgoing& message);
  /// Messages of one robot (channel, message) to every other robot.
  Result<void> DeliverToPeers(std::size_t from, const std::vector<std::pair<const char*, mapper::Outgoing>>& messages);
  void ExplorationTick();
  void MarkRefusals();

  sim::Simulator sim_;
  std::vector<std::unique_ptr<mapper::Mapper>> mappers_;
  std::vector<geometry::Trajectory> truth_, odometry_;
  std::vector<Eigen::Isometry3d> last_kf_odom_;
  std::map<std::string, ChannelBytes> traffic_;
  std::uint64_t path_id_ = 0;
  double kf_dist_m_, kf_yaw_deg_, kf_still_s_;  ///< the mappers' keyframe rules (a scan only when one is due)
  struct InFlight {
    std::size_t from;
    const char* channel;
    mapper::Outgoing message;
    int copies;
  };
  struct ReportInFlight {
    explore::PeerReport report;  ///< V_task as the receivers decode it
    int copies;
  };
  std::unique_ptr<radio::RadioModel> radio_;
  std::map<std::uint64_t, InFlight> in_flight_;
  std::map<std::uint64_t, ReportInFlight> reports_in_flight_;
  std::uint64_t next_message_ = 0;
  std::vector<explore::Explorer> explorers_;
  explore::LocalPlanners planners_;
  double tick_s_ = 1.0, next_tick_s_ = 0, last_busy_s_ = 0;
  std::vector<std::string> last_states_;  ///< per robot, its state at the last tick
  std::vector<ProgressWindow> progress_;  ///< per robot, over its vehicle's true places
  std::vector<std::map<std::string, explore::PeerReport>> peers_;  ///< per receiver: what each peer said last
  std::vector<std::vector<Eigen::Vector3d>> plans_;  ///< per robot, odometry frame
  std::vector<std::uint64_t> plan_ids_;              ///< per robot, the plan's id
  std::vector<double> next_mark_s_;                  ///< a refusal is marked at most every 2 s
  std::vector<Track> tracks_;
  std::vector<std::pair<double, double>> coverage_;
  ExplorationStats stats_;
  std::string finished_;
};

}  // namespace cairn::evaluation
