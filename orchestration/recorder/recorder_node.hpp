// The recorder service: collects what a mission's results are made of (ground truth, raw
// odometry and estimated trajectories per robot, traffic over time, every service's metrics) and
// writes them when asked to Finalize: metrics.json, trajectories/<robot>.{est,odom,gt}.tum,
// traffic.csv and traffic.svg.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "cairn/mesh/clock.hpp"
#include "cairn/mesh/service_host.hpp"
#include "cairn/radio.reflect.hpp"
#include "cairn/recorder.reflect.hpp"
#include "cairn/sim.reflect.hpp"
#include "cairn/team.reflect.hpp"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "nav_msgs/msg/Path.reflect.hpp"

namespace cairn::recorder {

struct RecorderOptions {
  std::vector<std::string> robots;
  std::string out_dir;
  double sample_s = 1.0;  ///< traffic sampling period [s sim time]
  double coverage_goal = 0.9;  ///< exploration time: when the coverage first reaches this
};

/// One TUM line: time [s], position, quaternion (x, y, z, w).
struct PoseSample {
  double t;
  std::array<double, 3> p;
  std::array<double, 4> q;
};

class RecorderNode {
 public:
  RecorderNode(mesh::ServiceHost& host, RecorderOptions options);

 private:
  struct Track {
    std::unique_ptr<mesh::Reader<nav_msgs_msg_dds__Odometry_>> odom_reader, gt_reader;
    std::unique_ptr<mesh::Reader<nav_msgs_msg_dds__Path_>> est_reader;
    std::vector<PoseSample> odom, gt, est;
  };
  void OnTick(const cairn_clock_Tick& tick);
  void DrainTracks();
  void DrainCoverage();
  /// The loop closures the robots announce (through the radio or directly), for the plot.
  void DrainLoops();
  void AddLoop(const cairn_team_LoopClosure& loop);
  /// Asks the simulator to draw the ground-truth trajectories over the world.
  std::string RenderTrajectories();
  void SampleTraffic();
  mesh::Status Finalize(const cairn_recorder_FinalizeRequest& request, cairn_recorder_FinalizeReply& reply);
  nlohmann::json ServiceMetrics();

  mesh::ServiceHost& host_;
  RecorderOptions options_;
  mesh::ClockFollower clock_;
  mesh::RpcClient radio_;
  mesh::RpcClient sim_;
  std::unique_ptr<mesh::Reader<cairn_sim_Coverage>> coverage_reader_;
  nlohmann::json last_coverage_;
  std::vector<std::pair<double, double>> coverage_;  ///< (t, fraction)
  std::map<std::string, Track> tracks_;
  std::vector<std::unique_ptr<mesh::Reader<cairn_radio_Packet>>> sent_;  ///< what each robot gave the radio
  std::unique_ptr<mesh::Reader<cairn_team_LoopClosure>> loops_direct_;   ///< direct team mode
  std::set<std::tuple<std::string, std::uint32_t, std::string, std::uint32_t>> loops_;  ///< (robot, keyframe) pairs
  std::int64_t now_ns_ = 0;
  std::int64_t next_sample_ns_ = 0;
  nlohmann::json last_radio_;  ///< last radio Stats, as JSON
  /// Cumulative radio payload bytes per category over sim time: category -> (t, bytes).
  std::map<std::string, std::vector<std::pair<double, double>>> traffic_;
};

/// Writes samples as a TUM trajectory file ("t x y z qx qy qz qw" per line).
bool WriteTum(const std::string& path, const std::vector<PoseSample>& samples);

}  // namespace cairn::recorder
