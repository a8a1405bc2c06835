#include "exploration_trial.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "cairn/geometry/se3.hpp"
#include "cairn/sim/render.hpp"
#include "cairn/sim/worldgen.hpp"
#include "table.hpp"
#include "team_run.hpp"

namespace cairn::evaluation {

const std::vector<std::string>& PlannerVariants() {
  static const std::vector<std::string> v = {"mtsp", "mtsp+loop", "mdvrp", "mdvrp+loop"};
  return v;
}

const std::vector<std::string>& LocalizationVariants() {
  // LiDAR-Iris is not a team.idl descriptor (its binary code is not sent between robots): it
  // takes part in Table I (recall) only.
  // odom: no loop closure, the raw odometry (stands in for standalone Fast-LIO2).
  static const std::vector<std::string> v = {"ours", "ours-scpp", "dense", "odom"};
  return v;
}

namespace {

// Loop edges some robot's pose graph keeps (not rejected by its last solve) whose relative pose
// is more than max_error_m off the ground truth between the two keyframes; each loop once.
std::size_t WrongLoops(TeamRun& run, double max_error_m) {
  // Ground truth per (robot, keyframe): the truth sample at the keyframe's stamp.
  std::map<pose_graph::NodeId, Eigen::Isometry3d> truth;
  for (std::size_t i = 0; i < run.size(); ++i) {
    for (const auto& kf : run.mapper(i).KeyframePoses(run.mapper(i).robot())) {
      if (const auto T = run.TruthAt(i, kf.stamp_s)) truth[(static_cast<pose_graph::NodeId>(i) << 32) | kf.keyframe] = *T;
    }
  }
  std::set<std::pair<pose_graph::NodeId, pose_graph::NodeId>> wrong;
  for (std::size_t i = 0; i < run.size(); ++i) {
    const auto& edges = run.mapper(i).pose_graph().edges;
    for (std::size_t e = 0; e < edges.size(); ++e) {
      if (edges[e].kind != pose_graph::EdgeKind::kLoop || run.mapper(i).LoopRejected(e)) continue;
      const auto a = truth.find(edges[e].from), b = truth.find(edges[e].to);
      if (a == truth.end() || b == truth.end()) continue;
      if (geometry::Difference(a->second.inverse() * b->second, edges[e].T_from_to).translation > max_error_m) wrong.insert({edges[e].from, edges[e].to});
    }
  }
  return wrong.size();
}

nlohmann::json GridJson(const GridAccuracy& g) {
  static const char* kLabels[] = {"unknown", "traversable", "obstacle", "untraversable", "unreachable"};
  nlohmann::json bands = nlohmann::json::array();
  for (std::size_t b = 0; b < g.counts.size(); ++b) {
    nlohmann::json band{{"to_m", b < GridAccuracy::kBandsM.size() ? nlohmann::json(GridAccuracy::kBandsM[b]) : nlohmann::json(nullptr)},
                        {"free_read", g.FreeRead(b)},
                        {"free_as_step", g.FreeAsStep(b)},
                        {"ground_error", {{"cells", g.ground[b].cells},
                                          {"mean_m", g.ground[b].mean_m()},
                                          {"mean_abs_m", g.ground[b].mean_abs_m()},
                                          {"off_share", g.ground[b].off_share()}}}};
    for (std::size_t t = 0; t < 2; ++t) {
      nlohmann::json counts;
      for (std::size_t l = 0; l < 5; ++l) counts[kLabels[l]] = g.counts[b][t][l];
      band[t == 0 ? "free" : "blocked"] = counts;
    }
    bands.push_back(band);
  }
  return bands;
}

}  // namespace

double UnproductiveShare(const std::map<std::string, std::size_t>& states) {
  std::size_t all = 0, lost = 0;
  for (const auto& [state, n] : states) {
    all += n;
    if (!Productive(state)) lost += n;
  }
  return all ? static_cast<double>(lost) / static_cast<double>(all) : 0.0;
}

nlohmann::json ToJson(const TrialResult& r) {
  nlohmann::json robots = nlohmann::json::object();
  double unproductive_max = 0;
  for (std::size_t i = 0; i < r.robots.size(); ++i) {
    robots[r.robots[i]] = {{"distance_m", r.distance_m[i]}, {"ate_m", r.ate_m[i]}, {"ate_odom_m", r.ate_odom_m[i]}};
    if (i < r.states.size()) {
      const double share = UnproductiveShare(r.states[i]);
      unproductive_max = std::max(unproductive_max, share);
      robots[r.robots[i]]["ticks"] = r.states[i];
      robots[r.robots[i]]["unproductive_share"] = share;
      nlohmann::json runs = nlohmann::json::array();
      for (const auto& s : r.stretches[i]) runs.push_back({s.from_s, s.to_s, s.state});
      robots[r.robots[i]]["unproductive_runs"] = runs;
    }
  }
  return {{"world", r.spec.world},
          {"size", std::string(1, r.spec.size)},
          {"robots", r.spec.robots},
          {"planner", r.spec.planner},
          {"localization", r.spec.localization},
          {"seed", r.spec.seed},
          {"delay_s", r.spec.delay_s},
          {"bandwidth_mbps", r.spec.bandwidth_mbps},
          {"radio", r.spec.UsesRadio()},
          {"known_starts", r.spec.known_starts},
          {"min_loop_utility", r.spec.min_loop_utility},
          {"max_loop_detour_m", r.spec.max_loop_detour_m},
          {"ground_lock", r.spec.ground_lock},
          {"explored_radius_m", r.spec.explored_radius_m},
          {"removal_radius_m", r.spec.removal_radius_m},
          {"ring_ground_gap_m", r.spec.ring_ground_gap_m},
          {"reintegrate_max", r.spec.reintegrate_max},
          {"reintegrate_m", r.spec.reintegrate_m},
          {"gravity_sigma_rad", r.spec.gravity_sigma_rad},
          {"reintegrate_deg", r.spec.reintegrate_deg},
          {"max_reach_m", r.spec.max_reach_m},
          {"shell_rings", r.spec.shell_rings},
          {"min_task_gain_m3", r.spec.min_task_gain_m3},
          {"small_task_gain_m3", r.spec.small_task_gain_m3},
          {"peer_explored_unknown_open", r.spec.peer_explored_unknown_open},
          {"max_replans", r.spec.max_replans},
          {"blocked_ban_s", r.spec.blocked_ban_s},
          {"stuck_window_s", r.spec.stuck_window_s},
          {"plan_margin_m", r.spec.plan_margin_m},
          {"backout_m", r.spec.backout_m},
          {"keep_plan_m", r.spec.keep_plan_m},
          {"escape_m", r.spec.escape_m},
          {"skip_behind_m", r.spec.skip_behind_m},
          {"plans_kept", r.plans_kept},
          {"plans_escaped", r.plans_escaped},
          {"replans", r.replans},
          {"share_spent", r.spec.share_spent},
          {"run_on_m", r.spec.run_on_m},
          {"turn_cost_m_per_rad", r.spec.turn_cost_m_per_rad},
          {"cut_blocked_edges", r.spec.cut_blocked_edges},
          {"spent_found", r.spent_found},
          {"spent_heard", r.spent_heard},
          {"goal_drops", r.goal_drops},
          {"blocked_by", r.blocked_by},
          {"spent_task_share", std::isnan(r.spent_task_share) ? nlohmann::json(nullptr) : nlohmann::json(r.spent_task_share)},
          {"judged_spent_right", std::isnan(r.judged_spent_right) ? nlohmann::json(nullptr) : nlohmann::json(r.judged_spent_right)},
          {"judged_unseen_m2", std::isnan(r.judged_unseen_m2) ? nlohmann::json(nullptr) : nlohmann::json(r.judged_unseen_m2)},
          {"shared_goals", r.shared_goals},
          {"finished", r.finished},
          {"sim_s", r.sim_s},
          {"exploration_s", r.exploration_s ? nlohmann::json(*r.exploration_s) : nlohmann::json(nullptr)},
          {"coverage", r.coverage},
          {"per_robot", robots},
          {"total_distance_m", r.total_distance_m},
          {"overlap_m", r.overlap_m},
          {"balance", r.balance},
          {"loops_inter", r.loops_inter},
          {"loops_intra", r.loops_intra},
          {"ground_locks", r.ground_locks},
          {"reintegrated", r.reintegrated},
          {"reintegrate_deferred", r.reintegrate_deferred},
          {"tasks_reached_back", r.tasks_reached_back},
          {"clusters_unplaced", r.clusters_unplaced},
          {"loops_wrong", r.loops_wrong},
          {"cloud_requests", r.cloud_requests},
          {"loops_refused", r.loops_refused},
          {"traffic_bytes", r.traffic_bytes},
          {"traffic_total_bytes", r.traffic_total_bytes},
          {"radio_delay_mean_s", r.radio_delay_mean_s},
          {"radio_delay_max_s", r.radio_delay_max_s},
          {"radio_dropped", r.radio_dropped},
          {"keyframe_ms_mean", r.keyframe_ms_mean},
          {"keyframe_ms_p50", r.keyframe_ms_p50},
          {"keyframe_ms_p99", r.keyframe_ms_p99},
          {"stage_ms", r.stage_ms},
          {"stage_max_ms", r.stage_max_ms},
          {"verified", r.verified},
          {"verify_ms", r.verify_ms},
          {"allocate_ms", r.allocate_ms},
          {"select_ms", r.select_ms},
          {"refine_ms", r.refine_ms},
          {"plans", r.plans},
          {"loop_waypoints", r.loop_waypoints},
          {"idle_ticks", r.idle},
          {"planning_errors", r.planning_errors},
          {"refusals", r.refusals},
          {"last_planning_error", r.last_planning_error},
          {"unproductive_share_max", unproductive_max},
          {"graph_coverage",
           {{"graph_share", r.graph.graph_share},
            {"seen_share", r.graph.seen_share},
            {"graph_of_seen", r.graph.graph_of_seen},
            {"nodes", r.graph.nodes},
            {"components", r.graph.components},
            {"largest_share", r.graph.largest_share},
            {"own_vertices", r.own_vertices},
            {"nodes_by_robot", r.graph.by_robot},
            {"vertices_added", r.fusion.vertices_added},
            {"vertices_merged", r.fusion.vertices_merged},
            {"vertices_removed", r.fusion.vertices_removed},
            {"edges_added", r.fusion.edges_added},
            {"edges_blocked", r.fusion.edges_blocked},
            {"edges_removed", r.fusion.edges_removed},
            {"edges_cut", r.fusion.edges_cut}}},
          {"grid_labels", GridJson(r.grid)},
          {"team_frame_rmse_m", std::isnan(r.team_frame.rmse_m) ? nlohmann::json(nullptr) : nlohmann::json(r.team_frame.rmse_m)},
          {"team_frame_by_robot", r.team_frame.by_robot},
          {"team_frame_tilt_deg", r.team_frame.tilt_deg},  // per robot: [RMS, max]
          {"wall_s", r.wall_s}};
}

Result<TrialResult> RunTrial(const TrialSpec& spec, const std::function<void(const std::string&)>& progress) {
  const auto& pv = PlannerVariants();
  const auto& lv = LocalizationVariants();
  if (std::find(pv.begin(), pv.end(), spec.planner) == pv.end()) return Error{"planner '" + spec.planner + "': expected mtsp, mtsp+loop, mdvrp or mdvrp+loop"};
  if (std::find(lv.begin(), lv.end(), spec.localization) == lv.end()) return Error{"localization '" + spec.localization + "': expected ours, ours-scpp, dense or odom"};
  if (spec.robots < 1 || spec.robots > 16) return Error{"robots: " + std::to_string(spec.robots) + " (1..16)"};
  if (!(spec.limit_s > 0)) return Error{"limit_s must be > 0"};
  const auto t0 = std::chrono::steady_clock::now();
  auto world = sim::MakeWorld({spec.world, spec.size, spec.world_seed, ""});
  if (!world) return Error{world.error()};
  if (world->spawns.size() < static_cast<std::size_t>(spec.robots)) {
    return Error{"world " + spec.world + " has " + std::to_string(world->spawns.size()) + " start poses for " + std::to_string(spec.robots) + " robots"};
  }
  sim::SimConfig sc;
  sc.seed = spec.seed;
  sc.coverage_every = 1;  // the in-process run casts a scan per keyframe only
  const sim::DriftParams drift = sim::DriftParams{}.Scaled(spec.drift_scale);
  std::vector<sim::SimRobotSpec> specs;
  for (int i = 0; i < spec.robots; ++i) {
    specs.push_back({"r" + std::to_string(i + 1), world->spawns[static_cast<std::size_t>(i)], *sim::LidarPreset("vlp16"), {}, drift});
  }
  mapper::MapperConfig mc;
  const sim::NavParams nav;
  mapper::SetVehicleLimits(mc, nav.max_step_m, nav.max_slope_deg, nav.radius_m + spec.plan_margin_m, nav.height_m);
  mc.descriptor = spec.localization == "ours-scpp" ? "sc++" : "sga";
  mc.dense_baseline = spec.localization == "dense";
  mc.loop_closure = spec.localization != "odom";
  mc.ground_lock.enabled = spec.ground_lock;
  mc.explored_radius_m = spec.explored_radius_m;
  mc.subgraph.removal_radius_m = spec.removal_radius_m;
  mc.ring_ground.max_gap_m = spec.ring_ground_gap_m;
  mc.reintegrate_max = spec.reintegrate_max;
  mc.reintegrate_m = spec.reintegrate_m;
  mc.gravity_sigma_rad = spec.gravity_sigma_rad;
  mc.reintegrate_deg = spec.reintegrate_deg;
  mc.frontier.max_reach_m = spec.max_reach_m;
  mc.frontier.shell_rings = spec.shell_rings;
  mc.frontier.min_gain_m3 = spec.min_task_gain_m3;
  mc.frontier.peer_explored_unknown_open = spec.peer_explored_unknown_open;
  if (spec.known_starts) {
    for (const auto& r : specs) mc.starts[r.id] = geometry::PlanarPose(r.start.x, r.start.y, r.start.yaw);
  }
  TeamRun run(std::move(*world), specs, mc, sc);
  explore::ExploreOptions eo;
  eo.mdvrp = spec.planner.rfind("mdvrp", 0) == 0;
  eo.loop_aware = spec.planner.find("+loop") != std::string::npos;
  eo.refine = spec.refine;
  eo.selector.min_utility = spec.min_loop_utility;
  eo.max_loop_detour_m = spec.max_loop_detour_m;
  eo.max_replans = spec.max_replans;
  eo.blocked_ban_s = spec.blocked_ban_s;
  eo.stuck_window_s = spec.stuck_window_s;
  eo.backout_m = spec.backout_m;
  eo.keep_plan_m = spec.keep_plan_m;
  eo.escape_m = spec.escape_m;
  eo.skip_behind_m = spec.skip_behind_m;
  eo.share_spent = spec.share_spent;
  eo.small_task_gain_m3 = spec.small_task_gain_m3;
  eo.run_on_m = spec.run_on_m;
  eo.turn_cost_m_per_rad = spec.turn_cost_m_per_rad;
  eo.cut_blocked_edges = spec.cut_blocked_edges;
  run.EnableExploration(eo);
  if (spec.UsesRadio()) {
    radio::LinkConfig link;
    link.delay_s = spec.delay_s;
    link.bandwidth_bps = spec.bandwidth_mbps * 1e6;
    if (const std::string bad = radio::Validate(link); !bad.empty()) return Error{"radio: " + bad};
    run.SetRadio(link, spec.seed);
  }
  run.coverage_goal = spec.coverage_goal;
  std::unique_ptr<TraceWriter> trace;
  Result<void> traced = Ok();
  if (!spec.trace_dir.empty()) {
    auto opened = TraceWriter::Open(spec.trace_dir, spec.trace_every);
    if (!opened) return Error{opened.error()};
    trace = std::move(*opened);
    run.on_tick = [&](const TickSnapshot& tick) {
      if (traced) traced = trace->Tick(run, tick);
    };
  }
  // In slices, for progress lines.
  while (run.finished().empty() && run.sim().time_s() < spec.limit_s - 0.05) {
    const double slice = std::min(30.0, spec.limit_s - run.sim().time_s());
    if (auto ok = run.Run(slice); !ok) return Error{ok.error()};
    const double t = run.sim().time_s();
    if (progress) {
      char line[160];
      std::snprintf(line, sizeof line, "  %s/%s %s x%d seed %llu: t=%.0f s coverage %.1f %%", spec.planner.c_str(), spec.localization.c_str(), spec.world.c_str(),
                    spec.robots, static_cast<unsigned long long>(spec.seed), t, 100 * run.sim().Coverage());
      progress(line);
    }
  }
  if (trace) {
    if (!traced) return Error{traced.error()};
    if (auto ok = trace->Close(run); !ok) return Error{ok.error()};
  }
  TrialResult r;
  r.spec = spec;
  r.finished = run.finished().empty() ? "time limit" : run.finished();
  r.sim_s = run.sim().time_s();
  r.exploration_s = ExplorationTime(run.coverage(), spec.coverage_goal);
  r.coverage = run.sim().Coverage();
  r.coverage_curve = run.coverage();
  std::vector<float> keyframe_ms;
  for (std::size_t i = 0; i < run.size(); ++i) {
    r.robots.push_back(run.mapper(i).robot());
    r.distance_m.push_back(PathLength(run.tracks()[i]));
    const auto est = run.mapper(i).Trajectory(run.mapper(i).robot());
    const auto ate = geometry::AbsoluteTrajectoryError(run.truth(i), est, 0.01);
    const auto ate_odom = geometry::AbsoluteTrajectoryError(run.truth(i), run.odometry(i), 0.01);
    r.ate_m.push_back(ate ? ate->rmse : std::nan(""));
    r.ate_odom_m.push_back(ate_odom ? ate_odom->rmse : std::nan(""));
    const auto& s = run.mapper(i).stats();
    r.loops_inter += s.loops_inter_verified;
    r.loops_intra += s.loops_intra;
    r.ground_locks += s.ground_locks;
    r.reintegrated += s.reintegrated;
    r.reintegrate_deferred += s.reintegrate_deferred;
    r.tasks_reached_back += s.tasks_reached_back;
    r.clusters_unplaced += s.clusters_unplaced;
    r.cloud_requests += s.requests_sent;
    for (const auto& [gate, n] : s.refused) r.loops_refused[gate] += n;
    r.keyframe_ms_mean += s.keyframes ? s.keyframe_ms_total / static_cast<double>(s.keyframes) / static_cast<double>(run.size()) : 0.0;
    r.solve_ms_last = std::max(r.solve_ms_last, s.last_solve_ms);
    keyframe_ms.insert(keyframe_ms.end(), s.keyframe_ms.begin(), s.keyframe_ms.end());
    for (const auto& [stage, ms] : s.stage_ms) r.stage_ms[stage] += ms;
    for (const auto& [stage, ms] : s.stage_max_ms) r.stage_max_ms[stage] = std::max(r.stage_max_ms[stage], ms);
    for (const auto& [outcome, n] : s.verified) r.verified[outcome] += n;
    for (const auto& [outcome, ms] : s.verify_ms) r.verify_ms[outcome] += ms;
  }
  r.keyframe_ms_p50 = mapper::Quantile(keyframe_ms, 0.5);
  r.keyframe_ms_p99 = mapper::Quantile(keyframe_ms, 0.99);
  r.loops_wrong = WrongLoops(run, 0.5);
  for (double d : r.distance_m) r.total_distance_m += d;
  r.overlap_m = OverlapDistance(run.tracks()).total_m;
  r.balance = PathBalance(r.distance_m);
  for (const auto& [channel, c] : run.traffic()) {
    r.traffic_bytes[channel] = static_cast<double>(c.delivered_bytes);
    r.traffic_total_bytes += static_cast<double>(c.delivered_bytes);
  }
  if (const radio::RadioModel* radio = run.radio()) {
    double sum_s = 0;
    std::uint64_t delivered = 0;
    for (const auto& [link, st] : radio->stats()) {
      sum_s += st.delay_sum_s;
      delivered += st.delivered_messages;
      r.radio_delay_max_s = std::max(r.radio_delay_max_s, st.max_delay_s);
      r.radio_dropped += st.lost + st.out_of_range + st.queue_dropped;
    }
    r.radio_delay_mean_s = delivered ? sum_s / static_cast<double>(delivered) : 0.0;
  }
  const auto& x = run.exploration();
  const double ticks = std::max<double>(1.0, static_cast<double>(x.plans + x.idle_ticks));
  r.allocate_ms = x.allocate_ms / ticks;
  r.select_ms = x.select_ms / ticks;
  r.refine_ms = x.refine_ms / ticks;
  r.plans = x.plans;
  r.loop_waypoints = x.loop_waypoints;
  r.idle = x.idle;
  r.planning_errors = x.errors;
  r.refusals = x.refusals;
  r.shared_goals = x.shared_goals;
  r.replans = x.replans;
  r.plans_kept = x.kept;
  r.plans_escaped = x.escaped;
  r.spent_found = x.spent_found;
  r.spent_heard = x.spent_heard;
  r.goal_drops = x.goal_drops;
  r.blocked_by = x.blocked_by;
  if (trace) {
    r.spent_task_share = trace->spent_task_share();
    r.judged_spent_right = trace->judged_spent_right();
    r.judged_unseen_m2 = trace->judged_unseen_m2();
  }
  r.last_planning_error = x.last_error;
  r.states = x.states;
  r.stretches = x.stretches;
  // The first robot's map in the world, by its team frame's alignment.
  Eigen::Isometry3d T_world_map = Eigen::Isometry3d::Identity();
  if (run.size() > 0) {
    r.team_frame = MeasureTeamFrame(run, 0);
    T_world_map = WorldFromMap(run, 0, r.team_frame);
    r.graph = MeasureGraphCoverage(run.sim(), run.mapper(0).graph(), T_world_map);
    // The grid by the robot's current pose, what its labels rest on: the team frame's alignment
    // is a fit over every keyframe and can lie off here (MeasureGrid).
    if (const auto& grid = run.mapper(0).grid()) r.grid = MeasureGrid(run.sim(), *grid, WorldFromPose(run, 0));
    r.fusion = run.mapper(0).graph().stats();
    r.own_vertices = run.mapper(0).subgraph().vertex_count();
  }
  if (x.errors > 0 && progress) progress("  planning errors: " + std::to_string(x.errors) + " (last: " + x.last_error + ")");
  if (!spec.plot.empty()) {
    sim::RenderOptions ro;
    for (std::size_t i = 0; i < run.size(); ++i) {
      sim::Trajectory t{r.robots[i], {}};
      for (const TrackPoint& p : run.tracks()[i]) t.points.push_back(p.p.head<2>());
      ro.trajectories.push_back(std::move(t));
    }
    if (run.size() > 0) ro.segments = GraphSegments(run.mapper(0).graph(), T_world_map);
    if (auto ok = sim::WritePng(spec.plot, sim::RenderTopDown(run.sim().world(), run.sim().nav(), ro)); !ok) return Error{"plot: " + ok.error()};
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

Result<std::vector<TrialResult>> RunTrials(const std::vector<TrialSpec>& specs, int jobs, const std::function<void(const std::string&)>& progress) {
  std::vector<std::optional<Result<TrialResult>>> out(specs.size());
  std::atomic<std::size_t> next{0};
  std::mutex print;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < specs.size();) {
      auto r = RunTrial(specs[i]);
      if (progress) {
        const TrialSpec& s = specs[i];
        std::lock_guard<std::mutex> lock(print);
        char line[240];
        std::snprintf(line, sizeof line, "  [%zu/%zu] %s/%s %s-%c x%d seed %llu delay %.1f s bw %.1f Mbps: %s", i + 1, specs.size(), s.planner.c_str(), s.localization.c_str(),
                      s.world.c_str(), s.size, s.robots, static_cast<unsigned long long>(s.seed), s.delay_s, s.bandwidth_mbps,
                      r ? ("coverage " + F(100 * r->coverage, 1) + " % in " + F(r->sim_s, 0) + " s (" + r->finished + "), " + F(r->wall_s, 0) + " s wall").c_str()
                        : r.error().c_str());
        progress(line);
      }
      out[i] = std::move(r);
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < std::max(1, jobs); ++k) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  std::vector<TrialResult> results;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!*out[i]) return Error{"trial " + std::to_string(i + 1) + " (" + specs[i].planner + "/" + specs[i].localization + " " + specs[i].world + "): " + out[i]->error()};
    results.push_back(std::move(**out[i]));
  }
  return results;
}

}  // namespace cairn::evaluation
