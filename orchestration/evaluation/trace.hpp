// Looking inside an exploration run: how much of the world a robot's topological graph covers
// against what the LiDARs saw, and a trace of every tick (`cairn bench explore --trace DIR`):
//   ticks.jsonl   one line per tick: per robot its state, pose (truth), goal, route, plan, tasks
//                 and graph size (its world frame moved into the truth frame by its current pose);
//                 the first robot's grid by band (free ground read blocked, ground height
//                 error) and its team's keyframe tilt
//   tick_NNNNN.png every N ticks: the world, the LiDAR-seen explorable ground tinted, the first
//                 robot's fused graph, every robot's tasks, goals, plans and tracks so far
//   grid_NNNNN.png the first robot's traversability grid then, its graph's nodes on it
//   states.svg    per robot, its ticks in each non-driving state over time (cumulative)
//   graph.svg     coverage, the first robot's graph coverage and its grid's reading of the flat
//                 ground 10-25 m away (GridAccuracy) over time
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <initializer_list>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/sim/simulator.hpp"
#include "cairn/topo/fused_graph.hpp"
#include "cairn/topo/traversability.hpp"
#include "team_run.hpp"

namespace cairn::evaluation {

struct GraphCoverage {
  double graph_share = 0;    ///< of the explorable area, the share within radius_m of a graph vertex
  double seen_share = 0;     ///< of the explorable area, the share some LiDAR has seen (the coverage)
  double graph_of_seen = 0;  ///< of the seen explorable area, the share within radius_m of a vertex
  std::size_t nodes = 0;     ///< alive nodes
  std::size_t components = 0;     ///< connected components with an edge
  double largest_share = 0;  ///< of the nodes with an edge, the share in the largest component
  /// Per robot whose vertex placed a node: its nodes, and those on ground the vehicle cannot be on
  /// (an obstacle, a step or a slope in the simulator's navigation grid): misplaced vertices.
  std::map<std::string, std::pair<std::size_t, std::size_t>> by_robot;
};

/// A graph in its robot's map frame, placed in the world by T_world_map, against the simulator's
/// explorable ground and what the robots saw of it.
GraphCoverage MeasureGraphCoverage(const sim::Simulator& sim, const topo::FusedGraph& graph, const Eigen::Isometry3d& T_world_map, double radius_m = 1.0);

/// A robot's traversability grid against the world: per band of horizontal distance from the
/// grid's centre (the robot at its last keyframe) and per truth, the cells of each label. Truth
/// is the simulator's navigation grid at the cell's centre: flat ground the vehicle may stand on
/// (`free`) or a cell it cannot (`blocked`: an obstacle, a step or a slope). Place it by the
/// robot's current pose (truth times estimate inverse), as its labels rest on that: a team frame's
/// alignment, a fit over every keyframe, can lie off near the robot (0.1-0.2 m in height on
/// suburban-M 101) and move the truth under the labels.
struct GridAccuracy {
  static constexpr std::array<double, 4> kBandsM{5, 10, 15, 25};  ///< upper ends of the bands [m]
  /// [band][free=0/blocked=1][label] cell counts; the last band takes what lies beyond.
  std::array<std::array<std::array<std::size_t, 5>, 2>, kBandsM.size() + 1> counts{};
  /// Of the seen (labelled) free cells, the share labelled traversable or unreachable (in one
  /// band, or in bands first..last).
  double FreeRead(std::size_t band) const { return FreeRead(band, band); }
  double FreeRead(std::size_t first, std::size_t last) const { return FreeShare(first, last, {topo::CellLabel::kTraversable, topo::CellLabel::kUnreachable}); }
  /// Of the seen free cells, the share labelled a step or slope (untraversable).
  double FreeAsStep(std::size_t band) const { return FreeShare(band, band, {topo::CellLabel::kUntraversable}); }
  /// Free cells some LiDAR saw (the coverage's), per band: all, and those the grid reads unknown.
  std::array<std::size_t, kBandsM.size() + 1> seen_free{}, seen_free_unknown{};
  /// Of the free cells some LiDAR saw, the share the grid reads unknown.
  double SeenFreeUnknown(std::size_t band) const {
    return seen_free[band] ? static_cast<double>(seen_free_unknown[band]) / static_cast<double>(seen_free[band]) : 0.0;
  }
  /// Of the seen free cells in bands first..last, the share with one of `labels`.
  double FreeShare(std::size_t first, std::size_t last, std::initializer_list<topo::CellLabel> labels) const;
  /// Ground height against the terrain's, on free cells with a ground height (observed or filled),
  /// per band: cells, sum of (grid - truth) and of its absolute value [m], and cells off by more
  /// than kGroundOffM (half the step the vehicle climbs: enough to read a step or an obstacle).
  struct GroundError {
    std::size_t cells = 0, off = 0;
    double sum_m = 0, sum_abs_m = 0;
    double mean_m() const { return cells ? sum_m / static_cast<double>(cells) : 0.0; }
    double mean_abs_m() const { return cells ? sum_abs_m / static_cast<double>(cells) : 0.0; }
    double off_share() const { return cells ? static_cast<double>(off) / static_cast<double>(cells) : 0.0; }
  };
  static constexpr double kGroundOffM = 0.11;
  std::array<GroundError, kBandsM.size() + 1> ground{};
};

GridAccuracy MeasureGrid(const sim::Simulator& sim, const topo::TraversabilityGrid& grid, const Eigen::Isometry3d& T_world_map);

/// Explorable area within radius_m of p, in line of sight over the navigation grid, that no LiDAR
/// has seen yet [m^2]: about what a viewpoint there can still add (the world's truth).
double UnseenArea(const sim::Simulator& sim, const Eigen::Vector2d& p, double radius_m);

/// A task is spent when less than this is left unseen within the coverage radius around it.
constexpr double kSpentRadiusM = 10.0, kSpentAreaM2 = 2.0;

/// The graph's edges as world-frame segments (for sim::RenderOptions::segments).
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> GraphSegments(const topo::FusedGraph& graph, const Eigen::Isometry3d& T_world_map);

/// Robot i's estimate of the team's trajectories (its own and every tied robot's keyframes) against
/// the truth under one rigid alignment: how well the frame its fused graph lives in holds together.
struct TeamFrameError {
  double rmse_m = std::nan("");              ///< NaN: fewer than three keyframes
  std::map<std::string, double> by_robot;    ///< RMSE of each robot's keyframes [m]
  /// Per robot, the RMS and the largest angle between its keyframes' up axis, aligned, and the
  /// truth's [deg]: a tilted keyframe lays its far ground high on one side, low on the other.
  std::map<std::string, std::pair<double, double>> tilt_deg;
  Eigen::Isometry3d T_world_map = Eigen::Isometry3d::Identity();  ///< the alignment: i's map frame in the world
};

TeamFrameError MeasureTeamFrame(TeamRun& run, std::size_t i);

/// Where robot i's map frame lies in the world by its pose now: its true pose times its estimate's
/// inverse (what its grid's labels rest on, MeasureGrid).
Eigen::Isometry3d WorldFromPose(TeamRun& run, std::size_t i);

/// Where robot i's map frame lies in the world: the team frame's alignment `frame`
/// (MeasureTeamFrame), before there are three keyframes WorldFromPose.
Eigen::Isometry3d WorldFromMap(TeamRun& run, std::size_t i, const TeamFrameError& frame);

class TraceWriter {
 public:
  /// Creates `dir` (an error names it when it cannot); a picture every `png_every` ticks (0: none).
  static Result<std::unique_ptr<TraceWriter>> Open(const std::string& dir, int png_every);
  ~TraceWriter();
  /// Records a tick (TeamRun::on_tick); an error names a file that could not be written.
  Result<void> Tick(TeamRun& run, const TickSnapshot& tick);
  /// Writes the charts.
  Result<void> Close(TeamRun& run);
  /// Of the tasks the robots allocated so far (summed over ticks), the share that was spent.
  double spent_task_share() const { return all_tasks_ ? static_cast<double>(spent_tasks_) / static_cast<double>(all_tasks_) : 0.0; }
  /// Of the peers' tasks the robots found spent (Explorer: share_spent), the share that was (less
  /// than kSpentAreaM2 unseen around it in truth), and the mean area left unseen there.
  double judged_spent_right() const { return judged_spent_ ? static_cast<double>(judged_spent_right_) / static_cast<double>(judged_spent_) : 0.0; }
  double judged_unseen_m2() const { return judged_spent_ ? judged_unseen_m2_ / static_cast<double>(judged_spent_) : 0.0; }

 private:
  TraceWriter(std::string dir, int png_every, std::FILE* lines) : dir_(std::move(dir)), png_every_(png_every), lines_(lines) {}
  std::string dir_;
  int png_every_ = 0;
  std::FILE* lines_ = nullptr;
  std::size_t ticks_ = 0;
  std::size_t spent_tasks_ = 0, all_tasks_ = 0;
  std::size_t judged_spent_ = 0, judged_spent_right_ = 0;
  double judged_unseen_m2_ = 0;
  std::vector<std::map<std::string, std::vector<std::pair<double, double>>>> states_;  ///< per robot, state -> (t, ticks so far)
  std::vector<std::pair<double, double>> coverage_, graph_share_, graph_of_seen_, grid_far_read_;
};

}  // namespace cairn::evaluation
