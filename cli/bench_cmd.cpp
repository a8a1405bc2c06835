// cairn bench recall | paper | explore | scale | ring-ground: the paper's evaluations and ours on the simulator.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "context.hpp"
#include "evaluation/recall.hpp"
#include "exploration_trial.hpp"
#include "paper.hpp"
#include "ring_ground.hpp"
#include "scale.hpp"

namespace cairn::cli {

void AddBenchCommands(CLI::App& app, Context& ctx) {
  auto* bench = app.add_subcommand("bench", "the paper's evaluations on the simulator");
  bench->require_subcommand(1);
  AddBenchFaults(*bench, ctx);

  static recall::RecallOptions o;
  static std::string json_path, svg_path;
  static bool quiet = false;
  auto* rc = bench->add_subcommand("recall", "AR@1 / AR@1% of SGA, Scan Context++ and LiDAR-Iris per scenario (Table I)");
  rc->add_option("--scenario", o.scenarios, "kitti00, kitti05, lateral, reverse, crossing, occlusion (repeatable; default all)")
      ->check(CLI::IsMember(recall::ScenarioNames()));
  rc->add_option("--method", o.methods, "sga, sc++, iris or an SGA variant: sga-range, sga-mixed, sga-single, sga-ringkey (repeatable)")
      ->capture_default_str()
      ->check(CLI::IsMember({"sga", "sc++", "iris", "sga-range", "sga-mixed", "sga-single", "sga-ringkey"}));
  rc->add_option("--lidar", o.lidars, "vlp16, hdl32, hdl64, os0-128, os1-64, os1-128 or rows:fov_up_deg:fov_down_deg[:cols] (repeatable)")->capture_default_str()->check(LidarCheck());
  rc->add_option("--kitti-dir", o.kitti_dir, "folder with the KITTI poses 00.txt, 00_times.txt, 05.txt")->capture_default_str();
  rc->add_option("--radius", o.revisit_radius_m, "revisit radius [m]")->capture_default_str()->check(CLI::Range(0.5, 100.0));
  rc->add_option("--spacing", o.keyframe_spacing_m, "keyframe spacing [m]")->capture_default_str()->check(CLI::Range(0.2, 50.0));
  rc->add_option("--segment", o.segment_m, "route length of the cross-robot scenarios [m]")->capture_default_str()->check(CLI::Range(50.0, 1e5));
  rc->add_option("--max-keyframes", o.max_keyframes, "cap per route, 0: none")->capture_default_str();
  rc->add_option("--seed", o.seed, "worlds and noise")->capture_default_str();
  rc->add_option("--json", json_path, "also write every row as JSON");
  rc->add_option("--svg", svg_path, "also write an AR@1 chart (SVG)");
  rc->add_flag("-q,--quiet", quiet, "no progress lines");
  rc->callback([] {
    if (!quiet) o.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    auto report = recall::RunRecall(o);
    if (!report) throw Failure(report.error(), 2);
    std::printf("%s", recall::FormatTable(*report).c_str());
    std::printf("\npaper (KITTI / MulRan, their data), mean AR@1 / AR@1%%: ours 89.9 / 95.5, OverlapTransformer 80.7 / 92.7, "
                "Iris 84.6 / 91.0, SC++ 72.4 / 82.4\n");
    const double sga = recall::MeanRecall(*report, "sga", true);
    double best_baseline = 0;
    for (const char* b : {"sc++", "iris"}) best_baseline = std::max(best_baseline, recall::MeanRecall(*report, b, true));
    if (sga > 0 && best_baseline > 0) {
      std::printf("goal (SGA ahead of both baselines by >= 5 points AR@1 on the mean): %+.1f points -> %s\n", 100 * (sga - best_baseline),
                  sga - best_baseline >= 0.05 ? "met" : "NOT met");
    }
    if (!json_path.empty()) {
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& r : report->rows) {
        rows.push_back({{"scenario", r.scenario}, {"lidar", r.lidar}, {"method", r.method}, {"database", r.database},
                        {"queries", r.queries}, {"ar1", r.ar1}, {"ar1pct", r.ar1pct}, {"describe_ms", r.describe_ms},
                        {"query_ms", r.query_ms}, {"wire_bytes", r.wire_bytes}, {"ambiguous", r.ambiguous}});
      }
      std::ofstream(json_path) << Dump({{"rows", rows}, {"revisit_radius_m", o.revisit_radius_m}}) << "\n";
    }
    if (!svg_path.empty()) std::ofstream(svg_path) << recall::RecallChart(*report);
  });

  static evaluation::PaperOptions po;
  static std::vector<int> tables;
  auto* pp = bench->add_subcommand("paper", "the paper's Sec. V tables on the simulator: markdown, CSV and SVG per table");
  pp->add_option("--table", tables, "2, 3, 4, 5, 6, 7, 9 (repeatable; default all; table 1 is `cairn bench recall`)")
      ->check(CLI::IsMember(evaluation::PaperTableNumbers()));
  pp->add_flag("--quick", po.quick, "short runs, fewer seeds (minutes instead of hours)");
  pp->add_option("--out", po.out_dir, "results directory")->capture_default_str();
  pp->add_option("--jobs", po.jobs, "trials at once")->capture_default_str()->check(CLI::Range(1, 64));
  pp->add_option("--seeds", po.seeds, "table 6's seeds (default 10, quick 2)")->check(CLI::Range(1, 100));
  pp->add_option("--drift-scale", po.drift_scale, "odometry drift of every trial relative to the default")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  pp->add_flag("-q,--quiet", quiet, "no progress lines");
  pp->callback([] {
    if (!quiet) po.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    const auto all = evaluation::PaperTableNumbers();
    const auto total0 = std::chrono::steady_clock::now();
    for (int n : tables.empty() ? all : tables) {
      if (!quiet) std::fprintf(stderr, "table %d ...\n", n);
      auto t = evaluation::RunPaperTable(n, po);
      if (!t) throw Failure(t.error(), 2);
      std::printf("%s\n", t->markdown.c_str());
      std::fflush(stdout);
    }
    std::printf("all in %.0f s; files in %s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - total0).count(), po.out_dir.c_str());
  });

  static evaluation::ScaleOptions so;
  static std::string scale_size = "M";
  auto* sc = bench->add_subcommand("scale", "every world type at one size over seeds, unknown starts: goal reached, time, overlap, ticks without progress");
  sc->add_option("--world", so.worlds, "urban, campus, industrial, suburban, open (repeatable; default all)")->check(CLI::IsMember(evaluation::ScaleWorlds()));
  sc->add_option("--size", scale_size, "S, M, L")->capture_default_str()->check(CLI::IsMember({"S", "M", "L"}));
  sc->add_option("--robots", so.robots, "team size")->capture_default_str()->check(CLI::Range(1, 16));
  sc->add_option("--planner", so.planners, "mtsp, mtsp+loop, mdvrp, mdvrp+loop (repeatable)")->capture_default_str()->check(CLI::IsMember(evaluation::PlannerVariants()));
  sc->add_option("--seeds", so.seeds, "seeds per world and planner")->capture_default_str()->check(CLI::Range(1, 1000));
  sc->add_option("--first-seed", so.first_seed, "the first seed (world and drift)")->capture_default_str();
  sc->add_option("--limit", so.limit_s, "sim time at most [s]")->capture_default_str()->check(CLI::Range(1.0, 86400.0));
  sc->add_option("--coverage-goal", so.coverage_goal, "explored share that ends a run")->capture_default_str()->check(CLI::Range(0.05, 1.0));
  sc->add_flag("--known-starts", so.known_starts, "the robots know their relative start poses");
  sc->add_option("--jobs", so.jobs, "trials at once")->capture_default_str()->check(CLI::Range(1, 64));
  sc->add_option("--out", so.out_dir, "results directory")->capture_default_str();
  sc->add_flag("-q,--quiet", quiet, "no progress lines");
  sc->callback([] {
    so.size = scale_size[0];
    if (!quiet) so.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    auto r = evaluation::RunScale(so);
    if (!r) throw Failure(r.error(), 2);
    std::printf("%s\nfiles in %s\n", r->markdown.c_str(), so.out_dir.c_str());
  });

  static evaluation::RingGroundOptions rg;
  static std::string rg_size = "M";
  auto* rgc = bench->add_subcommand("ring-ground", "how far the ground laid between a scan's rings lies from the world's ground, per world type");
  rgc->add_option("--world", rg.worlds, "urban, campus, industrial, suburban, open (repeatable; default all)")->check(CLI::IsMember(evaluation::ScaleWorlds()));
  rgc->add_option("--size", rg_size, "S, M, L")->capture_default_str()->check(CLI::IsMember({"S", "M", "L"}));
  rgc->add_option("--world-seed", rg.world_seed, "world generator seed")->capture_default_str();
  rgc->add_option("--scans", rg.scans, "places per world")->capture_default_str()->check(CLI::Range(1, 100000));
  rgc->add_option("--seed", rg.seed, "the places and the LiDAR noise")->capture_default_str();
  rgc->add_option("--ring-ground-gap", rg.config.max_gap_m, "the widest gap laid with ground [m]")->capture_default_str()->check(CLI::Range(0.1, 20.0));
  rgc->add_option("--max-dz", rg.config.max_dz_m, "a ground return lies this near the line of the ground before it [m]")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  rgc->add_option("--slope-change", rg.config.slope_change_deg, "... plus this change of slope over the gap [deg]")->capture_default_str()->check(CLI::Range(0.0, 30.0));
  rgc->add_option("--face-window", rg.config.face_window_m, "a far return with one 0.1 m higher within this beyond it is a face's foot (0: none) [m]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  rgc->callback([] {
    rg.size = rg_size[0];
    auto r = evaluation::RunRingGround(rg);
    if (!r) throw Failure(r.error(), 2);
    std::printf("%s", r->markdown.c_str());
  });

  static evaluation::TrialSpec t;
  static std::string size = "S";
  auto* ex = bench->add_subcommand("explore", "one closed-loop exploration trial in one process: the shared metrics");
  ex->add_option("--world", t.world, "urban, campus, industrial, suburban, open")->capture_default_str();
  ex->add_option("--size", size, "S, M, L")->capture_default_str()->check(CLI::IsMember({"S", "M", "L"}));
  ex->add_option("--world-seed", t.world_seed, "world generator seed")->capture_default_str();
  ex->add_option("--robots", t.robots, "team size")->capture_default_str()->check(CLI::Range(1, 16));
  ex->add_option("--planner", t.planner, "mtsp, mtsp+loop, mdvrp, mdvrp+loop")->capture_default_str()->check(CLI::IsMember(evaluation::PlannerVariants()));
  ex->add_option("--localization", t.localization, "ours, ours-scpp, dense, odom (no loop closure)")->capture_default_str()->check(CLI::IsMember(evaluation::LocalizationVariants()));
  ex->add_option("--seed", t.seed, "odometry drift and LiDAR noise")->capture_default_str();
  ex->add_option("--drift-scale", t.drift_scale, "odometry drift relative to the default")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  ex->add_option("--limit", t.limit_s, "sim time at most [s]")->capture_default_str()->check(CLI::Range(1.0, 86400.0));
  ex->add_option("--coverage-goal", t.coverage_goal, "stop at this explored share")->capture_default_str()->check(CLI::Range(0.05, 1.0));
  ex->add_option("--delay-s", t.delay_s, "radio one-way delay [s]")->capture_default_str()->check(CLI::Range(0.0, 60.0));
  ex->add_option("--bandwidth-mbps", t.bandwidth_mbps, "radio goodput cap per link [Mbit/s], 0: none")->capture_default_str()->check(CLI::Range(0.0, 1000.0));
  static bool unknown_starts = false;
  ex->add_option("--min-loop-utility", t.min_loop_utility, "information gain a loop waypoint must promise (0: Algorithm 2 as published)")->capture_default_str()->check(CLI::Range(0.0, 1000.0));
  ex->add_option("--max-loop-detour", t.max_loop_detour_m, "metres a loop waypoint may add to the drive over the graph (0: any)")->capture_default_str()->check(CLI::Range(0.0, 1000.0));
  ex->add_option("--run-on", t.run_on_m, "metres the local plan goes on past the goal toward the next task (0: it ends at the goal)")->capture_default_str()->check(CLI::Range(0.0, 50.0));
  ex->add_option("--cut-blocked", t.cut_blocked_edges, "a way the local plan finds blocked where the robot stands cuts the graph edges the map blocks on it, and the goal's task stays (0: the goal is given up as visited)")->capture_default_str();
  ex->add_option("--turn-cost", t.turn_cost_m_per_rad, "metres of driving a radian of turn toward a first task costs in the allocation (0: free)")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  ex->add_option("--max-replans", t.max_replans, "blocked goals re-allocated within a tick (0: none, the robot waits for the next tick)")->capture_default_str()->check(CLI::Range(0, 100));
  ex->add_option("--blocked-ban", t.blocked_ban_s, "seconds a goal whose way was blocked is banned for the robot, its task kept for the team (0: visited for good)")->capture_default_str()->check(CLI::Range(0.0, 86400.0));
  ex->add_option("--skip-behind", t.skip_behind_m, "the global path starts at its point nearest the robot among those of its first this many metres (0: at the graph node nearest the robot, which may lie behind it)")->capture_default_str()->check(CLI::Range(0.0, 20.0));
  ex->add_option("--escape", t.escape_m, "metres within which a robot standing within its radius of an obstacle its map shows looks for a place to plan from (0: the leg from where it stands is cut, the global path's segment goes unchecked)")->capture_default_str()->check(CLI::Range(0.0, 5.0));
  ex->add_option("--keep-plan", t.keep_plan_m, "the last tick's plan to the same goal stays while free unless a new one is this many metres shorter (0: every tick's plan replaces the last)")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  ex->add_option("--backout", t.backout_m, "metres a robot blocked where it stands (after its replans) or stuck backs out along its own track before it plans again (0: none)")->capture_default_str()->check(CLI::Range(0.0, 50.0));
  ex->add_option("--plan-margin", t.plan_margin_m, "metres added to the vehicle's radius in the robots' graph and plans (the simulated vehicle keeps a cell diagonal, 0.14 m, more than its radius clear)")->capture_default_str()->check(CLI::Range(0.0, 2.0));
  ex->add_option("--stuck-window", t.stuck_window_s, "seconds of paths sent without 0.5 m of progress after which the robot gives its goal up as blocked (0: no monitor)")->capture_default_str()->check(CLI::Range(0.0, 3600.0));
  ex->add_option("--plot", t.plot, "write the world with the robots' tracks to this PNG");
  ex->add_option("--trace", t.trace_dir, "write the run's trace here: ticks.jsonl, a picture every --trace-every ticks, states.svg, graph.svg");
  ex->add_option("--trace-every", t.trace_every, "ticks between the trace's pictures (0: none)")->capture_default_str()->check(CLI::Range(0, 100000));
  ex->add_flag("--unknown-starts", unknown_starts, "robots do not know their relative start poses: loop closures tie their frames");
  static bool no_ground_lock = false;
  ex->add_flag("--no-ground-lock", no_ground_lock, "keyframes keep their odometry's height (no laying of their ground on the map's)");
  ex->add_option("--max-reach", t.max_reach_m, "a frontier the graph ends short of is seen from the nearest graph node within this (0: it gives no task)")->capture_default_str()->check(CLI::Range(0.0, 50.0));
  ex->add_option("--shell-rings", t.shell_rings, "circles of viewpoint candidates around a frontier cluster, 2.5 m apart (1: one; more: the viewpoint may lie deeper in the ground beyond the frontier)")->capture_default_str()->check(CLI::Range(1, 8));
  ex->add_option("--small-task-gain", t.small_task_gain_m3, "tasks whose viewpoint sees less unknown than this wait while a larger one is there [m^3] (0: none waits)")->capture_default_str()->check(CLI::Range(0.0, 10000.0));
  ex->add_option("--min-task-gain", t.min_task_gain_m3, "unknown volume a frontier cluster's best viewpoint must see to give a task [m^3]")->capture_default_str()->check(CLI::Range(0.0, 10000.0));
  ex->add_option("--peer-unknown-open", t.peer_explored_unknown_open, "unknown in this robot's map that a peer saw from near faces a frontier (0: the peer's map speaks there)")->capture_default_str();
  ex->add_option("--removal-radius", t.removal_radius_m, "graph vertices and edges go only when seen blocked from at most this far (0: anywhere in the horizon)")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  ex->add_option("--reintegrate-max", t.reintegrate_max, "keyframes a correction moved re-placed in the map per call at most, those lying farthest off first, the rest later (0: all at once)")->capture_default_str()->check(CLI::Range(0, 100000));
  ex->add_option("--gravity", t.gravity_sigma_rad, "each keyframe's tilt held to its odometry's (level) at this in the pose graph [rad] (0: no gravity edges, a loop's tilt spreads along the chains)")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  ex->add_option("--reintegrate-m", t.reintegrate_m, "a keyframe a correction moved this far is re-placed in the map [m]")->capture_default_str()->check(CLI::Range(0.0, 10.0));
  ex->add_option("--reintegrate-deg", t.reintegrate_deg, "... or turned this much [deg]")->capture_default_str()->check(CLI::Range(0.0, 90.0));
  ex->add_option("--ring-ground-gap", t.ring_ground_gap_m, "the widest gap between a scan's rings on the ground laid with ground when nothing stood in it [m] (0: none)")->capture_default_str()->check(CLI::Range(0.0, 20.0));
  ex->add_option("--explored-radius", t.explored_radius_m, "ground counts as explored within this of a team keyframe, for the frontiers (0: any ground seen)")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  static bool no_share_spent = false;
  ex->add_flag("--no-share-spent", no_share_spent, "robots do not tell the team the places they found spent (reached goals, peers' tasks seen to the end)");
  ex->add_flag("-q,--quiet", quiet, "no progress lines");
  ex->callback([] {
    t.size = size[0];
    t.share_spent = !no_share_spent;
    t.known_starts = !unknown_starts;
    t.ground_lock = !no_ground_lock;
    auto progress = [](const std::string& line) { if (!quiet) std::fprintf(stderr, "%s\n", line.c_str()); };
    auto r = evaluation::RunTrial(t, progress);
    if (!r) throw Failure(r.error(), 2);
    std::printf("%s\n", Dump(evaluation::ToJson(*r)).c_str());
  });
}

}  // namespace cairn::cli
