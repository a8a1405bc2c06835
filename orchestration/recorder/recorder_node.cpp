#include "recorder/recorder_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "cairn/mesh/discovery.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/mesh/team.hpp"
#include "cairn/wire/cdr.hpp"
#include "cairn/radio.reflect.hpp"
#include "cairn/wire/json.hpp"
#include "cairn/wire/sample.hpp"
#include "cairn/geometry/trajectory.hpp"
#include "metrics.hpp"
#include "report/svg_plot.hpp"

namespace cairn::recorder {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr std::chrono::milliseconds kRpcTimeout(3000);

double Seconds(const builtin_interfaces_msg_dds__Time_& t) { return t.sec + t.nanosec * 1e-9; }

PoseSample FromPose(double t, const geometry_msgs_msg_dds__Pose_& p) {
  return {t, {p.position.x, p.position.y, p.position.z}, {p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w}};
}

geometry::Trajectory ToTrajectory(const std::vector<PoseSample>& samples) {
  geometry::Trajectory out;
  for (const auto& s : samples) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(s.q[3], s.q[0], s.q[1], s.q[2]).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(s.p[0], s.p[1], s.p[2]);
    out.push_back({s.t, T});
  }
  return out;
}

void Append(std::vector<PoseSample>& track, const PoseSample& s) {
  if (!track.empty() && s.t <= track.back().t) return;  // duplicate or out of order stamp
  track.push_back(s);
}

}  // namespace

bool WriteTum(const std::string& path, const std::vector<PoseSample>& samples) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  for (const auto& s : samples) {
    std::fprintf(f, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", s.t, s.p[0], s.p[1], s.p[2], s.q[0], s.q[1], s.q[2], s.q[3]);
  }
  return std::fclose(f) == 0;
}

RecorderNode::RecorderNode(mesh::ServiceHost& host, RecorderOptions options)
    : host_(host),
      options_(std::move(options)),
      clock_(host.participant(), host.identity().instance(), mesh::stage::kRobots, /*lockstep=*/false),
      radio_(host.participant(), "radio"),
      sim_(host.participant(), "sim") {
  mesh::Participant& p = host.participant();
  for (const std::string& robot : options_.robots) {
    Track& t = tracks_[robot];
    t.odom_reader = std::make_unique<mesh::Reader<nav_msgs_msg_dds__Odometry_>>(p, mesh::RosTopic(robot, "odom"),
                                                                                mesh::QosProfile::kSensorStream);
    t.gt_reader = std::make_unique<mesh::Reader<nav_msgs_msg_dds__Odometry_>>(p, mesh::EvalTopic(robot, "ground_truth"),
                                                                              mesh::QosProfile::kSensorStream);
    t.est_reader = std::make_unique<mesh::Reader<nav_msgs_msg_dds__Path_>>(p, mesh::RosTopic(robot, "trajectory"),
                                                                           mesh::QosProfile::kReliableState);
    for (mesh::RawReader* r : {static_cast<mesh::RawReader*>(t.odom_reader.get()), static_cast<mesh::RawReader*>(t.gt_reader.get()),
                               static_cast<mesh::RawReader*>(t.est_reader.get())}) {
      host.executor().Watch(*r, [this] { DrainTracks(); });
    }
  }
  for (const auto& robot : options_.robots) {
    sent_.push_back(std::make_unique<mesh::Reader<cairn_radio_Packet>>(p, mesh::RadioTxTopic(robot), mesh::QosProfile::kEvent));
    host.executor().Watch(*sent_.back(), [this] { DrainLoops(); });
  }
  loops_direct_ = std::make_unique<mesh::Reader<cairn_team_LoopClosure>>(p, mesh::TeamTopic("loop_closure"), mesh::QosProfile::kEvent);
  host.executor().Watch(*loops_direct_, [this] { DrainLoops(); });
  coverage_reader_ = std::make_unique<mesh::Reader<cairn_sim_Coverage>>(p, "cairn/eval/coverage", mesh::QosProfile::kReliableState);
  host.executor().Watch(*coverage_reader_, [this] { DrainCoverage(); });
  host.executor().Watch(clock_.reader(), [this] {
    while (auto tick = clock_.Next()) OnTick(*tick);
  });
  host.rpc().Add<cairn_recorder_FinalizeRequest, cairn_recorder_FinalizeReply>(
      "Finalize", [this](const cairn_recorder_FinalizeRequest& q, cairn_recorder_FinalizeReply& r) { return Finalize(q, r); });
}

void RecorderNode::DrainTracks() {
  for (auto& entry : tracks_) {
    auto& t = entry.second;  // a reference, not a structured binding: the lambdas capture it
    t.odom_reader->Take([&](const nav_msgs_msg_dds__Odometry_& o, const dds_sample_info_t&) {
      Append(t.odom, FromPose(Seconds(o.header.stamp), o.pose.pose));
    });
    t.gt_reader->Take([&](const nav_msgs_msg_dds__Odometry_& o, const dds_sample_info_t&) {
      Append(t.gt, FromPose(Seconds(o.header.stamp), o.pose.pose));
    });
    t.est_reader->Take([&](const nav_msgs_msg_dds__Path_& path, const dds_sample_info_t&) {
      // The estimate is re-published whole after every optimization: keep the latest.
      t.est.clear();
      for (const auto& ps : wire::Elements(path.poses)) Append(t.est, FromPose(Seconds(ps.header.stamp), ps.pose));
    });
  }
}

void RecorderNode::DrainCoverage() {
  coverage_reader_->Take([&](const cairn_sim_Coverage& c, const dds_sample_info_t&) {
    const double t = static_cast<double>(c.stamp_ns) * 1e-9;
    if (coverage_.empty() || t > coverage_.back().first) coverage_.emplace_back(t, c.fraction);
    last_coverage_ = wire::ToJson(c);
  });
}

void RecorderNode::DrainLoops() {
  const auto& info = wire::Reflect<cairn_team_LoopClosure>::Info();
  for (auto& reader : sent_) {
    reader->Take([&](const cairn_radio_Packet& packet, const dds_sample_info_t&) {
      if (packet.kind != cairn_radio_DATA || wire::View(packet.channel) != "loop_closure") return;
      wire::Owned<cairn_team_LoopClosure> loop;
      if (!wire::Deserialize(info, std::span<const std::uint8_t>(packet.payload._buffer, packet.payload._length), loop.get())) return;
      AddLoop(*loop);
    });
  }
  loops_direct_->Take([&](const cairn_team_LoopClosure& loop, const dds_sample_info_t&) { AddLoop(loop); });
}

void RecorderNode::AddLoop(const cairn_team_LoopClosure& loop) {
  loops_.insert({std::string(wire::View(loop.robot_a)), loop.keyframe_a, std::string(wire::View(loop.robot_b)), loop.keyframe_b});
}

std::string RecorderNode::RenderTrajectories() {
  const auto& req_info = wire::Reflect<cairn_sim_RenderRequest>::Info();
  const auto& rep_info = wire::Reflect<cairn_sim_RenderReply>::Info();
  if (!sim_.Connected("Render", req_info, rep_info)) return {};
  wire::Owned<cairn_sim_RenderRequest> req;
  const std::string path = options_.out_dir + "/trajectories.png";
  wire::SetString(req->path, path);
  auto out = wire::Resize(req->trajectories, static_cast<std::uint32_t>(tracks_.size()));
  std::size_t k = 0;
  for (const auto& [robot, t] : tracks_) {
    wire::SetString(out[k].label, robot);
    auto pts = wire::Resize(out[k].points, static_cast<std::uint32_t>(t.gt.size()));
    for (std::size_t i = 0; i < t.gt.size(); ++i) pts[i] = {t.gt[i].p[0], t.gt[i].p[1], t.gt[i].p[2]};
    ++k;
  }
  // Loop closures as rings where the truth had the first keyframe of each pair (its stamp from
  // the robot's estimated trajectory, one pose per keyframe).
  std::vector<std::array<double, 3>> marks;
  for (const auto& [robot, keyframe, other, other_keyframe] : loops_) {
    const auto t = tracks_.find(robot);
    if (t == tracks_.end() || keyframe >= t->second.est.size() || t->second.gt.empty()) continue;
    const double stamp = t->second.est[keyframe].t;
    const auto at = std::lower_bound(t->second.gt.begin(), t->second.gt.end(), stamp, [](const PoseSample& s, double v) { return s.t < v; });
    marks.push_back((at == t->second.gt.end() ? t->second.gt.back() : *at).p);
  }
  auto m = wire::Resize(req->marks, static_cast<std::uint32_t>(marks.size()));
  for (std::size_t i = 0; i < marks.size(); ++i) m[i] = {marks[i][0], marks[i][1], marks[i][2]};
  wire::Owned<cairn_sim_RenderReply> rep;
  const mesh::Status st = sim_.Call("Render", *req, rep, std::chrono::milliseconds(30000));
  if (!st.ok()) {
    spdlog::warn("sim.Render: {}", st.ToString());
    return {};
  }
  return path;
}

void RecorderNode::OnTick(const cairn_clock_Tick& tick) {
  now_ns_ = tick.time_ns;
  if (now_ns_ >= next_sample_ns_) {
    next_sample_ns_ = now_ns_ + static_cast<std::int64_t>(options_.sample_s * 1e9);
    SampleTraffic();
  }
}

void RecorderNode::SampleTraffic() {
  if (!radio_.Connected("Stats", wire::Reflect<cairn_radio_StatsRequest>::Info(), wire::Reflect<cairn_radio_StatsReply>::Info())) {
    return;  // no radio in this mission (or not yet up)
  }
  wire::Owned<cairn_radio_StatsRequest> req;
  wire::Owned<cairn_radio_StatsReply> rep;
  if (!radio_.Call("Stats", *req, rep, kRpcTimeout).ok()) return;
  last_radio_ = wire::ToJson(*rep);
  last_radio_.erase("header");
  std::map<std::string, double> by_category;
  for (const auto& c : wire::Elements(rep->channels)) by_category[std::string(wire::View(c.category))] += static_cast<double>(c.tx_bytes);
  const double t = static_cast<double>(rep->sim_time_ns) * 1e-9;
  for (const auto& [cat, bytes] : by_category) traffic_[cat].push_back({t, bytes});
}

json RecorderNode::ServiceMetrics() {
  mesh::Directory dir(host_.participant());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  json out = json::object();
  for (const auto& r : dir.Live()) {
    if (r.instance == host_.identity().instance()) continue;
    mesh::RpcClient client(host_.participant(), r.instance);
    wire::Owned<cairn_rpc_MetricsRequest> req;
    wire::Owned<cairn_rpc_MetricsReply> rep;
    const mesh::Status st = client.Call("Metrics", *req, rep, kRpcTimeout);
    if (!st.ok()) {
      out[r.instance] = {{"error", st.ToString()}};
      continue;
    }
    json counters = json::object();
    for (const auto& c : wire::Elements(rep->counters)) counters[std::string(wire::View(c.name))] = c.value;
    json written = json::object();
    for (const auto& t : wire::Elements(rep->written)) {
      written[std::string(wire::View(t.topic))] = {{"type", std::string(wire::View(t.type_name))}, {"messages", t.messages}, {"bytes", t.bytes}};
    }
    out[r.instance] = {{"service", r.service}, {"robot", r.robot}, {"counters", counters}, {"written", written}};
  }
  return out;
}

mesh::Status RecorderNode::Finalize(const cairn_recorder_FinalizeRequest& q, cairn_recorder_FinalizeReply& r) {
  DrainTracks();
  DrainCoverage();
  SampleTraffic();
  std::error_code ec;
  fs::create_directories(fs::path(options_.out_dir) / "trajectories", ec);
  if (ec) return mesh::Status::Internal("cannot create " + options_.out_dir + "/trajectories: " + ec.message());
  std::vector<std::string> files;

  json trajectories = json::object();
  for (const auto& [robot, t] : tracks_) {
    json counts = json::object();
    for (const auto& [kind, samples] : {std::pair{"est", &t.est}, std::pair{"odom", &t.odom}, std::pair{"gt", &t.gt}}) {
      counts[kind] = samples->size();
      if (samples->empty()) continue;
      const std::string path = options_.out_dir + "/trajectories/" + robot + "." + kind + ".tum";
      if (!WriteTum(path, *samples)) return mesh::Status::Internal("cannot write " + path);
      files.push_back(path);
    }
    trajectories[robot] = counts;
  }

  // Traffic by category over sim time: CSV for tools, SVG for people.
  json traffic = json::object();
  if (!last_radio_.is_null()) {
    json by_category = json::object();
    json by_channel = json::object();
    for (const auto& c : last_radio_["channels"]) {
      const std::string cat = c["category"];
      const double tx = c["tx_bytes"].get<double>();
      by_category[cat] = by_category.value(cat, 0.0) + tx;
      by_channel[c["robot"].get<std::string>() + "/" + c["channel"].get<std::string>()] = c;
    }
    double total = 0;
    for (const auto& [cat, bytes] : by_category.items()) total += bytes.get<double>();
    const double sim_s = last_radio_["sim_time_ns"].get<double>() * 1e-9;
    traffic = {{"total_bytes", total}, {"total_mb", total / 1e6}, {"kb_per_s", sim_s > 0 ? total / 1e3 / sim_s : 0.0},
               {"by_category_bytes", by_category}, {"by_robot_channel", by_channel}, {"links", last_radio_["links"]},
               {"radio_config", last_radio_["config"]}};
    const std::string csv = options_.out_dir + "/traffic.csv";
    std::ofstream out(csv);
    out << "category,sim_time_s,cumulative_bytes\n";
    std::vector<report::Series> series;
    for (const auto& [cat, pts] : traffic_) {
      report::Series s{cat, {}};
      for (const auto& [t, b] : pts) {
        out << cat << "," << t << "," << b << "\n";
        s.points.push_back({t, b / 1e3});
      }
      series.push_back(std::move(s));
    }
    files.push_back(csv);
    const std::string svg = options_.out_dir + "/traffic.svg";
    std::ofstream(svg) << report::LineChart(series, {"Inter-robot traffic by message type (radio payload)", "sim time [s]",
                                                     "cumulative payload [kB]"});
    files.push_back(svg);
  }

  json coverage = json::object();
  if (!coverage_.empty()) {
    const std::string csv = options_.out_dir + "/coverage.csv";
    std::ofstream out(csv);
    out << "sim_time_s,coverage\n";
    report::Series s{"team", {}};
    for (const auto& [t, f] : coverage_) {
      out << t << "," << f << "\n";
      s.points.push_back({t, 100 * f});
    }
    files.push_back(csv);
    const std::string svg = options_.out_dir + "/coverage.svg";
    std::ofstream(svg) << report::LineChart({s}, {"Explored share of the explorable area", "sim time [s]", "coverage [%]"});
    files.push_back(svg);
    coverage = last_coverage_;
  }
  if (const std::string png = RenderTrajectories(); !png.empty()) files.push_back(png);

  // The shared metrics (DESIGN.md): distances and overlap from ground truth, ATE of the
  // estimate (and of the raw odometry) at the keyframes, exploration time from the coverage.
  json per_robot = json::object();
  std::vector<evaluation::Track> gts;
  std::vector<double> lengths;
  for (const auto& [robot, t] : tracks_) {
    evaluation::Track gt;
    for (const auto& s : t.gt) gt.push_back({s.t, Eigen::Vector3d(s.p[0], s.p[1], s.p[2])});
    const double length = evaluation::PathLength(gt);
    gts.push_back(std::move(gt));
    lengths.push_back(length);
    json row = {{"distance_m", length}};
    const geometry::Trajectory reference = ToTrajectory(t.gt);
    if (auto ate = geometry::AbsoluteTrajectoryError(reference, ToTrajectory(t.est), 0.01); ate) row["ate_m"] = ate->rmse;
    // The raw odometry at the estimate's stamps (the keyframes), as the estimate is compared.
    geometry::Trajectory odom_at_keyframes;
    const geometry::Trajectory odom = ToTrajectory(t.odom);
    std::size_t j = 0;
    for (const auto& e : t.est) {
      while (j < odom.size() && odom[j].t < e.t - 0.005) ++j;
      if (j < odom.size() && std::abs(odom[j].t - e.t) <= 0.005) odom_at_keyframes.push_back(odom[j]);
    }
    if (auto ate = geometry::AbsoluteTrajectoryError(reference, odom_at_keyframes, 0.01); ate) row["ate_odom_m"] = ate->rmse;
    per_robot[robot] = row;
  }
  const evaluation::Overlap overlap = evaluation::OverlapDistance(gts);
  if (!gts.empty()) {
    // Where the team drove twice: overlapped metres per 2 m cell over the ground-truth tracks.
    constexpr double kCell = 2.0;
    std::map<std::pair<long, long>, double> grid;
    for (const auto& w : overlap.where) grid[{std::lround(std::floor(w.p.x() / kCell)), std::lround(std::floor(w.p.y() / kCell))}] += w.t;
    std::vector<report::Cell> cells;
    for (const auto& [key, metres] : grid) cells.push_back({key.first * kCell, key.second * kCell, metres});
    std::vector<report::Series> paths;
    std::size_t k = 0;
    for (const auto& [robot, t] : tracks_) {
      report::Series s{robot, {}};
      for (const auto& p : gts[k].size() > 2000 ? evaluation::Resample(gts[k], 0.5) : gts[k]) s.points.push_back({p.p.x(), p.p.y()});
      paths.push_back(std::move(s));
      ++k;
    }
    const std::string svg = options_.out_dir + "/overlap.svg";
    std::ofstream(svg) << report::HeatMap(cells, kCell, paths, {"Path overlap: metres driven again per 2 m cell (ground truth)", "", ""}, "max [m]");
    files.push_back(svg);
  }
  std::size_t k = 0;
  for (auto& [robot, row] : per_robot.items()) row["overlap_m"] = overlap.per_robot_m[k++];
  double total = 0;
  for (double l : lengths) total += l;
  const auto exploration_s = evaluation::ExplorationTime(coverage_, options_.coverage_goal);
  json exploration = {{"coverage_goal", options_.coverage_goal},
                      {"exploration_time_s", exploration_s ? json(*exploration_s) : json(nullptr)},
                      {"total_distance_m", total},
                      {"overlap_m", overlap.total_m},
                      {"path_balance", evaluation::PathBalance(lengths)},
                      {"robots", per_robot}};
  const json services = ServiceMetrics();
  double loops_inter = 0, loops_intra = 0, planning_ms = 0, keyframe_ms = 0;
  int mappers = 0;
  for (const auto& [instance, v] : services.items()) {
    if (!v.contains("counters") || v.value("service", "") != "mapping") continue;
    const json& c = v["counters"];
    loops_inter += c.value("loops_inter_verified", 0.0);
    loops_intra += c.value("loops_intra", 0.0);
    planning_ms += c.value("planning_ms_total", 0.0);
    keyframe_ms += c.value("keyframe_ms_mean", 0.0);
    ++mappers;
  }
  exploration["loop_closures_inter"] = loops_inter;
  exploration["loop_closures_intra"] = loops_intra;
  exploration["loop_closures_announced"] = loops_.size();  // what the robots sent each other (marked on trajectories.png)
  exploration["compute"] = {{"keyframe_ms_mean", mappers ? keyframe_ms / mappers : 0.0}, {"planning_ms_total", planning_ms}};

  json metrics = {{"reason", std::string(wire::View(q.reason))},
                  {"coverage", coverage},
                  {"exploration", exploration},
                  {"sim_time_s", static_cast<double>(now_ns_) * 1e-9},
                  {"robots", options_.robots},
                  {"trajectory_samples", trajectories},
                  {"traffic", traffic},
                  {"services", services}};
  const std::string path = options_.out_dir + "/metrics.json";
  std::ofstream(path) << metrics.dump(2) << "\n";
  files.push_back(path);

  auto out_files = wire::Resize(r.files, static_cast<std::uint32_t>(files.size()));
  for (std::size_t i = 0; i < files.size(); ++i) wire::SetString(out_files[i], files[i]);
  wire::SetString(r.metrics_json, metrics.dump());
  spdlog::info("results written to {}", options_.out_dir);
  return mesh::Status::Ok();
}

}  // namespace cairn::recorder
