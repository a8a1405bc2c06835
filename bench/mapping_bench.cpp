// cairn-bench-mapping: what the mapping service sends and spends, on one scripted run of the
// ring yard (3 robots by default, each driving the whole ring from its own corner), in our mode
// (descriptors, odometry, clouds on request, subgraph deltas) and in the dense baseline (every
// keyframe cloud broadcast as well, DCL-SLAM style), on the same run:
//   - bytes per message type, in all and per keyframe (team.idl CDR payloads), as sent and as
//     received (a broadcast reaches every other robot, a request or reply one);
//   - mapping CPU time per keyframe (descriptor, map, traversability, subgraph, loop checks);
//   - loops and ATE against odometry per robot.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <map>

#include "cairn/mesh/team.hpp"
#include "report/svg_plot.hpp"
#include "team_run.hpp"

namespace {

using namespace cairn;

struct Outcome {
  std::map<std::string, evaluation::ChannelBytes> traffic;
  std::size_t keyframes = 0;
  double ms_mean = 0, ms_max = 0;
  std::vector<double> ate_est, ate_odom;
  std::size_t loops = 0;
  double seconds = 0;
};

Outcome RunOnce(int robots, double seconds, bool dense) {
  mapper::MapperConfig config;
  config.dense_baseline = dense;
  const std::vector<sim::Pose2> starts = {{-15, -15, 0}, {15, 15, M_PI}, {15, -15, M_PI / 2}, {-15, 15, -M_PI / 2}};
  const std::vector<std::vector<Eigen::Vector2d>> rings = {
      {{15, -15}, {15, 15}, {-15, 15}}, {{-15, 15}, {-15, -15}, {15, -15}}, {{15, 15}, {-15, 15}, {-15, -15}}, {{-15, -15}, {15, -15}, {15, 15}}};
  const std::vector<std::vector<Eigen::Vector2d>> closes = {{{-15, -15}, {-5, -15}}, {{15, 15}, {5, 15}}, {{15, -15}, {15, -5}}, {{-15, 15}, {-15, 5}}};
  std::vector<sim::SimRobotSpec> specs;
  for (int i = 0; i < robots; ++i) specs.push_back(evaluation::HeadingDriftRobot("r" + std::to_string(i + 1), starts[static_cast<std::size_t>(i)], 10));
  evaluation::TeamRun run(evaluation::RingWorld(), specs, config);
  for (int i = 0; i < robots; ++i) run.legs[static_cast<std::size_t>(i)] = {rings[static_cast<std::size_t>(i)], closes[static_cast<std::size_t>(i)]};
  const auto t0 = std::chrono::steady_clock::now();
  for (double t = 0; t < seconds; t += 10) {
    if (auto ok = run.Run(10); !ok) {
      std::fprintf(stderr, "run failed: %s\n", ok.error().c_str());
      std::exit(1);
    }
    std::fprintf(stderr, "\r  %s: %5.0f / %.0f s sim, %zu keyframes", dense ? "dense baseline" : "ours", t + 10, seconds, run.keyframes());
    if (run.AllArrived()) break;
  }
  std::fprintf(stderr, "\n");
  Outcome o;
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.traffic = run.traffic();
  o.keyframes = run.keyframes();
  double total_ms = 0;
  for (std::size_t i = 0; i < run.size(); ++i) {
    const auto& m = run.mapper(i);
    total_ms += m.stats().keyframe_ms_total;
    o.ms_max = std::max(o.ms_max, m.stats().keyframe_ms_max);
    o.loops += m.stats().loops_intra + m.stats().loops_inter_verified;
    const auto est = geometry::AbsoluteTrajectoryError(run.truth(i), m.Trajectory(m.robot()), 1e-3);
    const auto odo = geometry::AbsoluteTrajectoryError(run.truth(i), run.odometry(i), 1e-3);
    o.ate_est.push_back(est ? est->rmse : -1);
    o.ate_odom.push_back(odo ? odo->rmse : -1);
  }
  o.ms_mean = total_ms / static_cast<double>(std::max<std::size_t>(1, o.keyframes));
  return o;
}

std::map<std::string, double> ByCategory(const Outcome& o) {
  std::map<std::string, double> out;
  for (const auto& [channel, c] : o.traffic) {
    const auto* ch = mesh::FindTeamChannel(channel);
    out[ch ? ch->category : "other"] += static_cast<double>(c.delivered_bytes);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cairn-bench-mapping: bytes per message type and CPU per keyframe, ours vs the dense baseline"};
  int robots = 3;
  double seconds = 150;
  std::string svg = "mapping_traffic.svg", json_path;
  app.add_option("--robots", robots, "robots on the ring (2-4)")->capture_default_str()->check(CLI::Range(2, 4));
  app.add_option("--seconds", seconds, "sim time at most [s]")->capture_default_str()->check(CLI::Range(10.0, 1000.0));
  app.add_option("--svg", svg, "bar chart of bytes per keyframe by category")->capture_default_str();
  app.add_option("--json", json_path, "also write the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  const Outcome ours = RunOnce(robots, seconds, false), dense = RunOnce(robots, seconds, true);
  nlohmann::json out;
  for (const auto& [name, o] : {std::pair{"ours", &ours}, std::pair{"dense", &dense}}) {
    std::printf("%s: %zu keyframes, %zu loops, mapping %.1f ms per keyframe (max %.1f), %.1f s wall\n", name, o->keyframes, o->loops, o->ms_mean,
                o->ms_max, o->seconds);
    std::printf("  %-18s %9s %12s %14s %12s %14s\n", "channel", "messages", "sent B", "sent B/kf", "received B", "received B/kf");
    double total = 0, total_rx = 0;
    const double kf = static_cast<double>(o->keyframes);
    for (const auto& [channel, c] : o->traffic) {
      std::printf("  %-18s %9zu %12zu %14.1f %12zu %14.1f\n", channel.c_str(), c.messages, c.bytes, static_cast<double>(c.bytes) / kf, c.delivered_bytes,
                  static_cast<double>(c.delivered_bytes) / kf);
      total += static_cast<double>(c.bytes);
      total_rx += static_cast<double>(c.delivered_bytes);
      out[name]["channels"][channel] = {{"messages", c.messages}, {"bytes", c.bytes}, {"delivered_bytes", c.delivered_bytes}};
    }
    std::printf("  %-18s %9s %12.0f %14.1f %12.0f %14.1f   (%.2f MB sent, %.2f MB received)\n", "total", "", total, total / kf, total_rx, total_rx / kf,
                total / 1e6, total_rx / 1e6);
    for (std::size_t i = 0; i < o->ate_est.size(); ++i) {
      std::printf("  r%zu ATE %.3f m (odometry %.3f m)\n", i + 1, o->ate_est[i], o->ate_odom[i]);
    }
    out[name]["keyframes"] = o->keyframes;
    out[name]["total_bytes"] = total;
    out[name]["total_delivered_bytes"] = total_rx;
    out[name]["keyframe_ms_mean"] = o->ms_mean;
    out[name]["keyframe_ms_max"] = o->ms_max;
    out[name]["ate_m"] = o->ate_est;
    out[name]["ate_odometry_m"] = o->ate_odom;
  }
  const auto a = ByCategory(ours), b = ByCategory(dense);
  std::vector<std::string> cats;
  std::vector<double> va, vb;
  for (const auto& [cat, bytes] : b) {
    cats.push_back(cat);
    va.push_back((a.count(cat) ? a.at(cat) : 0.0) / 1e3 / static_cast<double>(ours.keyframes));
    vb.push_back(bytes / 1e3 / static_cast<double>(dense.keyframes));
  }
  double ta = 0, tb = 0;
  for (const auto& [c, v] : a) ta += v;
  for (const auto& [c, v] : b) tb += v;
  std::printf("received by the robots: ours %.2f MB, dense baseline %.2f MB (%.1fx)\n", ta / 1e6, tb / 1e6, tb / std::max(1.0, ta));
  std::ofstream(svg) << report::BarChart(cats, {{"ours", va}, {"dense baseline", vb}},
                                         {"Inter-robot traffic per keyframe", "category", "kB per keyframe"});
  std::printf("chart: %s\n", svg.c_str());
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  return 0;
}
