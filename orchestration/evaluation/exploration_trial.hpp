// One closed-loop exploration trial in one process (TeamRun with exploration): a generated
// world, N robots from its deployment area, a planner variant and a localization variant; the
// shared metrics at the end. The paper bench (cairn bench paper) runs many of these.
//
// Planner variants (Sec. V-C): mtsp (closed tours, min-sum), mtsp+loop, mdvrp (open routes,
// sum + lambda L_max), mdvrp+loop (ours). Localization variants: ours (SGA), ours-scpp
// (Scan Context++), dense (every keyframe cloud broadcast, DCL-SLAM style, on top of ours).
// LiDAR-Iris is not sent between robots (team.idl has no binary descriptor): Table I only.
#pragma once

#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cairn/explore/explorer.hpp"
#include "cairn/result.hpp"
#include "trace.hpp"

namespace cairn::evaluation {

struct TrialSpec {
  std::string world = "urban";
  char size = 'S';
  std::uint64_t world_seed = 1;
  int robots = 3;
  std::string planner = "mdvrp+loop";
  std::string localization = "ours";
  std::uint64_t seed = 1;          ///< odometry drift and LiDAR noise
  double limit_s = 300;            ///< sim time at most [s]
  double coverage_goal = 0.9;
  double drift_scale = 1.0;
  bool refine = true;              ///< the local TSP refiner (false: the graph path)
  double delay_s = 0;              ///< radio one-way delay [s] (0 and no bandwidth cap: ideal radio)
  double bandwidth_mbps = 0;       ///< radio goodput cap per directed link [Mbit/s], 0: none
  bool radio = false;              ///< through the radio model even when ideal (set by a delay or a cap), so that an ideal row delivers in the relay's order
  bool known_starts = true;        ///< relative start poses known (false: frames tied by loop closures only)
  double min_loop_utility = explore::ExplorationSelector().min_utility;  ///< the loop selector's floor (0: Algorithm 2 as published)
  double max_loop_detour_m = explore::ExploreOptions().max_loop_detour_m;  ///< what a loop waypoint may add to the drive (0: any)
  bool ground_lock = true;         ///< new keyframes' ground laid on the map's (topo::GroundOffset)
  double explored_radius_m = mapper::MapperConfig().explored_radius_m;  ///< ground explored within this of a keyframe (0: any seen)
  double small_task_gain_m3 = explore::ExploreOptions().small_task_gain_m3;  ///< tasks seeing less wait while a larger one is there (0: none waits)
  double min_task_gain_m3 = frontier::FrontierConfig().min_gain_m3;     ///< a frontier cluster whose best viewpoint sees less unknown gives no task
  int shell_rings = frontier::FrontierConfig().shell_rings;            ///< circles of viewpoint candidates around a frontier cluster
  double max_reach_m = frontier::FrontierConfig().max_reach_m;         ///< a frontier beyond the graph's end seen from a node this far back (0: none)
  bool peer_explored_unknown_open = frontier::FrontierConfig().peer_explored_unknown_open;  ///< unknown a tied peer saw from near faces a frontier (FrontierConfig)
  double ring_ground_gap_m = mapper::MapperConfig().ring_ground.max_gap_m;  ///< the widest gap between a scan's rings laid with ground (0: none)
  int reintegrate_max = mapper::MapperConfig().reintegrate_max;  ///< keyframes re-placed per call at most, farthest off first (0: all)
  double reintegrate_m = mapper::MapperConfig().reintegrate_m;      ///< a corrected keyframe is re-placed once it moved this much [m] ...
  double gravity_sigma_rad = mapper::MapperConfig().gravity_sigma_rad;  ///< each keyframe's tilt held to its odometry's (0: no gravity edges)
  double reintegrate_deg = mapper::MapperConfig().reintegrate_deg;  ///< ... or turned this much [deg]
  double removal_radius_m = topo::SubgraphConfig().removal_radius_m;    ///< graph vertices and edges removed only when seen blocked from this near (0: anywhere)
  int max_replans = explore::ExploreOptions().max_replans;  ///< blocked goals re-allocated within a tick (0: none)
  double blocked_ban_s = explore::ExploreOptions().blocked_ban_s;    ///< a blocked goal banned for the robot this long (0: visited for good)
  double stuck_window_s = explore::ExploreOptions().stuck_window_s;  ///< the robot's progress monitor's window (0: none)
  double backout_m = explore::ExploreOptions().backout_m;  ///< a blocked or stuck robot backs out this far along its track (0: none)
  double escape_m = explore::ExploreOptions().escape_m;  ///< a robot within its radius of an obstacle plans from the nearest free place this near (0: not)
  double skip_behind_m = explore::ExploreOptions().skip_behind_m;  ///< the global path starts at its point nearest the robot within this of its start (0: at the nearest node)
  double keep_plan_m = explore::ExploreOptions().keep_plan_m;  ///< the last plan to the same goal stays unless a new one is this much shorter (0: never kept)
  double plan_margin_m = 0;        ///< added to the vehicle's radius in the robots' map, graph and plans [m]
  bool share_spent = explore::ExploreOptions().share_spent;  ///< spent places told to the team
  double run_on_m = explore::ExploreOptions().run_on_m;      ///< the local plan goes on past the goal this far (0: ends there)
  double turn_cost_m_per_rad = explore::ExploreOptions().turn_cost_m_per_rad;  ///< turning toward a first task, in metres per radian (0: free)
  bool cut_blocked_edges = explore::ExploreOptions().cut_blocked_edges;      ///< a blocked way cuts its edges, not its task (ExploreOptions)
  std::string plot;                ///< if set: a PNG of the world with the robots' ground-truth tracks
  std::string trace_dir;           ///< if set: the run's trace (TraceWriter) goes here ...
  int trace_every = 10;            ///< ... with a picture every this many ticks

  bool UsesRadio() const { return radio || delay_s > 0 || bandwidth_mbps > 0; }
};

struct TrialResult {
  TrialSpec spec;
  std::string finished;            ///< coverage goal, no task left, time limit
  double sim_s = 0;                ///< when it stopped
  std::optional<double> exploration_s;  ///< sim time to the coverage goal
  double coverage = 0;
  std::vector<std::pair<double, double>> coverage_curve;  ///< (sim time [s], coverage) every second
  std::vector<std::string> robots;
  std::vector<double> distance_m;  ///< ground-truth path length per robot
  double total_distance_m = 0;
  double overlap_m = 0;
  double balance = 0;
  std::vector<double> ate_m, ate_odom_m;  ///< per robot: estimate and raw odometry vs ground truth (keyframes)
  std::size_t loops_inter = 0, loops_intra = 0;  ///< verified by the robots (each counted once, by its verifier)
  std::size_t ground_locks = 0;                  ///< keyframes the robots moved onto their map's ground
  std::size_t reintegrated = 0;                  ///< keyframes re-placed in their map after a correction
  std::size_t reintegrate_deferred = 0;          ///< re-placements that left moved keyframes for later (reintegrate_max)
  std::size_t tasks_reached_back = 0;            ///< task computations that placed a viewpoint back from the graph's end (summed over robots)
  std::size_t clusters_unplaced = 0;             ///< frontier clusters no graph node saw (summed over robots and task computations)
  std::size_t loops_wrong = 0;                   ///< loops some robot's graph keeps that are over 0.5 m off the truth
  std::size_t cloud_requests = 0;                ///< keyframe clouds the robots asked for (loop candidates)
  std::map<std::string, std::size_t> loops_refused;  ///< candidates by the verification gate that refused them
  std::map<std::string, double> traffic_bytes;   ///< per team.idl channel, delivered payload
  double traffic_total_bytes = 0;
  double radio_delay_mean_s = 0, radio_delay_max_s = 0;  ///< sending to arrival, queueing for bandwidth included (0: ideal radio)
  std::size_t radio_dropped = 0;                         ///< copies lost, out of range or over a link's queue
  double keyframe_ms_mean = 0, solve_ms_last = 0;
  double keyframe_ms_p50 = 0, keyframe_ms_p99 = 0;  ///< over every robot's keyframes (wall time)
  std::map<std::string, double> stage_ms;            ///< the mappers' wall time by stage, summed over the robots (MapperStats::stage_ms)
  std::map<std::string, double> stage_max_ms;        ///< ... the longest single call of each, over the robots
  std::map<std::string, std::size_t> verified;       ///< loop verifications by outcome ("accepted" or the refusing gate), over the robots
  std::map<std::string, double> verify_ms;           ///< ... their wall time [ms]
  double allocate_ms = 0, select_ms = 0, refine_ms = 0;  ///< per planning tick, mean
  std::size_t plans = 0, loop_waypoints = 0;
  std::map<std::string, std::size_t> idle;  ///< robot ticks without a path, by reason
  std::size_t planning_errors = 0, refusals = 0;
  std::size_t shared_goals = 0;  ///< (tick, robot pair) heading for the same place
  std::size_t replans = 0;       ///< blocked goals re-allocated within their tick
  std::size_t plans_kept = 0;    ///< ticks whose plan was the last tick's, kept (keep_plan_m)
  std::size_t plans_escaped = 0; ///< plans that first left an obstacle's reach the robot stood in (RefineResult::escaped_m)
  std::size_t spent_found = 0, spent_heard = 0;  ///< spent places found and heard (summed over robots)
  std::map<std::string, std::size_t> goal_drops;  ///< goals given up, by why
  std::map<std::string, std::size_t> blocked_by;  ///< ways found blocked where the robot stood, by what the local plan says
  /// With a trace: of the tasks allocated over the run (per robot and tick), the share with less
  /// than kSpentAreaM2 of explorable ground left unseen within kSpentRadiusM (NaN: not traced).
  double spent_task_share = std::nan("");
  double judged_spent_right = std::nan(""), judged_unseen_m2 = std::nan("");  ///< --trace only: TraceWriter
  std::string last_planning_error;
  std::vector<std::map<std::string, std::size_t>> states;  ///< per robot, ticks by state (ExplorationStats::states)
  std::vector<std::vector<ExplorationStats::Stretch>> stretches;  ///< per robot, runs of ticks without progress
  GraphCoverage graph;             ///< the first robot's fused graph at the end ...
  GridAccuracy grid;               ///< ... its traversability grid against the world (placed by its current pose) ...
  topo::FusionStats fusion;        ///< ... what went into it ...
  std::size_t own_vertices = 0;    ///< ... and the vertices of its own subgraph
  TeamFrameError team_frame;       ///< the first robot's estimate of the team's keyframes
  double wall_s = 0;
};

/// Of a robot's ticks, the share in which it did not drive on a path (idle, blocked, an error).
double UnproductiveShare(const std::map<std::string, std::size_t>& states);

const std::vector<std::string>& PlannerVariants();
const std::vector<std::string>& LocalizationVariants();

nlohmann::json ToJson(const TrialResult& r);

/// Errors name a bad spec (unknown variant or world) or a robot whose mapper failed.
Result<TrialResult> RunTrial(const TrialSpec& spec, const std::function<void(const std::string&)>& progress = {});

/// Trials on `jobs` threads, results in input order; a progress line per finished trial. An
/// error names the first trial that failed.
Result<std::vector<TrialResult>> RunTrials(const std::vector<TrialSpec>& specs, int jobs, const std::function<void(const std::string&)>& progress = {});

}  // namespace cairn::evaluation
