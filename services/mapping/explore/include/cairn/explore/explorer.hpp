// One robot's exploration tick (paper Sec. IV, DESIGN.md step 7), over its Mapper:
//   1. V_task: its own tasks and those of the robots tied to its frame, merged; the tied robots
//      (less those that stopped answering) are the depots.
//   2. allocator: open-route MDVRP (sum + lambda L_max) on fused-graph shortest-path costs, or
//      the mTSP baseline (closed tours, min-sum).
//   3. the global path: the graph path along the robot's route; R_p is the square of
//      region_half_m around the robot. The local plan ends at the route's first task (the goal,
//      kept until reached while it stays on the route) when the path to it stays in R_p, else
//      where the path leaves R_p (I_p). A plan that ends at the goal may run on past it toward
//      the route's next task (run_on_m, off by default).
//   4. loop_selector (loop-aware variants): the open-loop uncertainty propagated along that
//      segment (Eq. 15-18) and the peer keyframes in R_p scored by Eq. 19-20, top K kept.
//   5. tsp_refiner: V_info = the local end + the loop waypoints (Eq. 21-22), ordered by the
//      local TSP on the fused graph inside R_p, FCL-checked and OMPL-smoothed against the voxel
//      map. The route's later tasks in R_p are not in V_info: the allocator has ordered them
//      over the whole team already, and a local TSP free to visit them first turns the robot
//      away from its goal at every tick (measured: 0.4 m/s instead of 1 m/s).
//
// The three planning steps go through `Planners`: the mapping service implements it with RPCs
// to the stateless services, the in-process evaluation with direct calls into the cores. The
// tick is deterministic for the same mapper state (iteration budgets, no clocks).
//
// Pose uncertainty without marginals: a keyframe's covariance is the odometry noise accumulated
// along its robot's keyframe chain from the nearest keyframe a loop closure anchors (for our
// own robot also keyframe 0, the frame's origin): the open-loop drift the pose graph would
// report between anchors, at the cost of one pass over the keyframes.
#pragma once

#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cairn/explore/allocation.hpp"
#include "cairn/frontier/frontier.hpp"
#include "cairn/loop_selector/selector.hpp"
#include "cairn/mapper/mapper.hpp"
#include "cairn/refiner/refiner.hpp"

namespace cairn::explore {

/// The loop selector's input as the service takes it (the segment as increments).
struct LoopQuery {
  std::string robot;
  loop_selector::PredictedPose start;
  std::vector<geometry::Vector6d> increments;
  std::vector<geometry::Matrix6d> noise;        ///< Q_n, one per increment
  std::vector<Eigen::Vector3d> global_path;     ///< P_g, to intersect with R_p
  loop_selector::Region region;
  std::vector<std::string> peer_robots;         ///< PeerKeyframe::robot and RecentLoop::robot index this
  std::vector<loop_selector::PeerKeyframe> peers;
  std::vector<loop_selector::RecentLoop> recent;
  double now_s = 0;
  loop_selector::SelectorOptions options;
};

/// The three stateless planning services as the tick calls them.
class Planners {
 public:
  virtual ~Planners() = default;
  /// Routes as task nodes (problem.tasks), per vehicle; `robots` names the vehicles.
  virtual Result<mdvrp::Solution> Allocate(const mdvrp::Problem& problem, const mdvrp::Options& options, const std::vector<std::string>& robots) = 0;
  virtual Result<loop_selector::Selection> SelectLoops(const LoopQuery& query) = 0;
  virtual Result<refiner::RefineResult> Refine(const refiner::RefineProblem& problem, const refiner::RefineOptions& options) = 0;
};

/// Direct calls into cairn_mdvrp, cairn_loop_selector and cairn_refiner.
class LocalPlanners final : public Planners {
 public:
  Result<mdvrp::Solution> Allocate(const mdvrp::Problem& problem, const mdvrp::Options& options, const std::vector<std::string>& robots) override;
  Result<loop_selector::Selection> SelectLoops(const LoopQuery& query) override;
  Result<refiner::RefineResult> Refine(const refiner::RefineProblem& problem, const refiner::RefineOptions& options) override;
};

/// The loop selector as exploration uses it: Algorithm 2 with a floor on the information gain
/// (about 0.2 m of drift on a candidate near the path), so that a well-localized robot does not
/// detour for every peer keyframe it passes.
inline loop_selector::SelectorOptions ExplorationSelector() {
  loop_selector::SelectorOptions o;
  o.min_utility = 3.0;
  return o;
}

struct ExploreOptions {
  bool mdvrp = true;                      ///< false: the mTSP baseline (closed tours, min-sum)
  bool loop_aware = true;                 ///< loop selection and loop waypoints (Sec. IV-B)
  bool refine = true;                     ///< the local TSP + FCL/OMPL path; false: the graph path
  double lambda = 1.0;                    ///< weight of L_max (Eq. 8)
  std::uint64_t allocator_iterations = 300;
  double merge_radius_m = 2.0;            ///< tasks this close are one place
  double region_half_m = 15.0;            ///< R_p: a square of twice this side around the robot [m]
  double step_m = 1.0;                    ///< predicted poses every this far along the segment [m]
  loop_selector::SelectorOptions selector = ExplorationSelector();
  /// A loop waypoint may lengthen the drive to the local end by at most this over the graph [m]
  /// (0: any, Algorithm 2's top K as they come).
  double max_loop_detour_m = 4.0;
  std::uint64_t tsp_kicks = 200;          ///< the local TSP's iteration budget (no clock)
  double repair_ms = 200;                 ///< the refiner's wall-time cap on a repair (its iterations decide)
  /// A robot standing within its radius of an obstacle its map shows plans from the nearest
  /// place within this where it can stand (refiner::RefineOptions::escape_m) [m]; 0: the leg
  /// from where it stands is cut, and the global path's segment is sent unchecked.
  double escape_m = 0;
  /// The global path's first leg starts at its point nearest the robot among those of its first
  /// this many metres (SkipBehind) [m]; 0: at the graph node nearest the robot.
  double skip_behind_m = 0;
  double commit_m = 1.5;                  ///< the goal is kept until the robot is this close [m] ...
  /// The local plan runs on past the goal this far along the graph toward the route's next task
  /// (inside R_p, free in the occupancy) [m]; 0: it ends at the goal (the default). A path that
  /// ends at the goal makes the vehicle brake to a stop there and wait for the next tick's plan.
  /// Off: at 4 m the speed over urban-M 101's first 60 s was the same (0.741 against 0.739 m/s;
  /// the standing came from turning after a goal changed), and in paired M runs at 200 s it
  /// moved single runs by up to 22 points either way, lower on average (docs/exploration.md).
  double run_on_m = 0;
  /// Turning toward a first task costs this many metres per radian in the allocation (the
  /// vehicle's top speed over its turn rate, 1.2 m/s / 1 rad/s): a third of the new goals on
  /// suburban-M 101 lay more than 90 degrees off the way the robot drove. 0: none. The mTSP
  /// baseline's closed tours take none (their depot edges are also the way back).
  double turn_cost_m_per_rad = 1.2;
  /// A way blocked where the robot stands: cut the graph edges on it that the map blocks
  /// (TickPlan::blocked_edges) and keep the goal's task, instead of giving the goal up as visited.
  /// Off: on urban-M (seeds 101-103, 200 s) it cost coverage on every seed against the same code
  /// without it, with more overlap (docs/exploration.md); why is not known yet.
  bool cut_blocked_edges = false;
  double visited_radius_m = 2.0;          ///< ... and then tasks this near it are done [m]
  double backtrack_m = 60;                ///< how far back along its own track a robot on a graph island goes [m]
  /// Blocked goals re-allocated within one tick, at most (0: the robot plans again next tick).
  /// Off: at 3 it helped on two small worlds and cost on both M worlds tried (docs/exploration.md),
  /// since each replan also marks one more goal visited for good.
  int max_replans = 0;
  /// A goal whose way was blocked is banned for this robot for this long [s] instead of visited
  /// for good: its task stays in what the robot tells the team (a peer may reach it another way)
  /// and comes back to this robot's allocation when the ban ends. 0: visited for good (and gone
  /// from what the robot tells the team). A goal inside an obstacle is visited for good either way.
  double blocked_ban_s = 0;
  /// The robot's own progress monitor: a robot that sent a path at every tick of the last
  /// stuck_window_s and stands less than stuck_min_m from where it stood at the window's start
  /// (its estimate) gives its goal up as blocked (banned as above, or visited for good) and plans
  /// again within the tick. 0: no monitor.
  double stuck_window_s = 0;
  double stuck_min_m = 0.5;
  /// Backing out: a robot whose way is blocked where it stands after its replans, or that the
  /// progress monitor finds stuck, drives back this far along its own track (which it drove, so
  /// the vehicle can) before it plans again [m]. 0: it plans again from where it stands.
  double backout_m = 0;
  /// Plans kept: while the goal stays and the robot got on at least keep_plan_progress_m since
  /// the last tick, the last tick's local plan (its rest from where the robot is) stays the plan
  /// as long as it is free in the map and the new plan is not keep_plan_m shorter [m]. The
  /// refiner's answer may flip between two ways round a corner as the robot moves (urban-M 104: a
  /// straight 2-point path and a 17-point one, tick after tick), and the vehicle turns back and
  /// forth between them. Without the progress condition a plan the vehicle cannot drive is kept
  /// for good (campus-M 104: a robot stood 104 s). 0: every tick's plan replaces the last.
  double keep_plan_m = 0;
  double keep_plan_progress_m = 0.3;
  /// Spent places shared: a robot tells the team the goals it reached and the peers' tasks it
  /// finds spent in its own horizon (the viewpoint on ground it has seen, at least sensor range
  /// inside its grid, and the unknown volume left in sight from there below spent_ratio of the
  /// task's gain), and drops the tasks near the places the others tell it. Without it a task a
  /// robot found stays in its list, and in the team's allocation, until that robot comes back,
  /// however much of it the others saw.
  bool share_spent = true;
  double spent_ratio = 0.3;
  /// Small tasks wait: while some task of the team sees at least this much unknown (its gain),
  /// the tasks that see less are not allocated (the goal the robot holds stays its goal); when
  /// none does, all are. A sparse LiDAR leaves small pockets of unknown everywhere it drove (between
  /// its rings, behind a hedge), and the allocation, by travel cost alone, sent the robots from one
  /// to the next 2-6 m away (suburban-M 101: a new goal every 3 s, 870 m driven for 18 % covered in
  /// 360 s). 0: every task is allocated as it comes (the paper's allocation).
  double small_task_gain_m3 = 0;
  double spent_memory_s = 10;             ///< a spent place is repeated at this many ticks (lost messages) [s]
};

struct TickInput {
  double now_s = 0;
  std::vector<frontier::Viewpoint> own_tasks;                  ///< Mapper::UpdateTasks
  std::map<std::string, PeerReport> peers;                     ///< each in its robot's own frame
  std::set<std::string> absent;                                ///< robots that stopped answering
};

struct TickPlan {
  std::vector<Eigen::Vector3d> path;      ///< this robot's world frame, from the robot; empty: nothing to do
  std::string idle_reason;                ///< why the path is empty
  std::vector<std::string> depots;        ///< the robots planned for
  std::size_t team_tasks = 0;             ///< after merging
  std::vector<Eigen::Vector3d> tasks;     ///< the tasks allocated (after merging, less the visited and the others' goals)
  std::vector<Eigen::Vector3d> spent_found;  ///< peers' tasks this tick found spent in our horizon
  std::size_t spent_heard = 0;            ///< new spent places the peers told
  std::vector<double> task_gains_m3;      ///< their gains, by the same index
  std::size_t unreachable_tasks = 0;      ///< of those, the ones no robot reaches on the graph
  std::size_t small_tasks_waiting = 0;    ///< tasks not allocated while larger ones are there (ExploreOptions::small_task_gain_m3)
  std::size_t banned_tasks = 0;           ///< tasks not allocated to this robot while their way is banned as blocked (ExploreOptions::blocked_ban_s)
  std::vector<Eigen::Vector3d> route;     ///< our route's tasks in order
  std::vector<Eigen::Vector3d> loop_waypoints;
  std::size_t loops_in_region = 0;        ///< peer keyframes the selector considered
  std::size_t refine_blocked = 0;
  /// The way to the goal blocked where the robot stands: the fused-graph edges on the blocked
  /// stretch that the map's occupancy blocks (node pairs, valid until the graph next changes).
  /// The caller cuts them (Mapper::CutEdges) before the next tick.
  std::vector<std::pair<int, int>> blocked_edges;
  std::string blocked_reason;  ///< the local plan's, when the way was blocked where the robot stands
  bool refined = false;                   ///< false: the graph path (the refiner failed)
  bool backtrack = false;                 ///< the path is the robot's own track back to where the graph leads on
  bool backed_out = false;                ///< ... or back out of a place where it was blocked or stuck (ExploreOptions::backout_m)
  bool kept = false;                      ///< the last tick's plan, its rest from here (ExploreOptions::keep_plan_m)
  double escaped_m = 0;                   ///< the robot stood within its radius of an obstacle: the plan's first leg, out of it (RefineResult::escaped_m)
  double run_on_m = 0;                    ///< how far the path goes on past the goal toward the next task [m]
  std::size_t replans = 0;                ///< goals given up as blocked and allocated again within this tick
  std::string goal_dropped;               ///< why the goal held at the tick's start went: "reached", "its task went", ...
  double allocate_ms = 0, select_ms = 0, refine_ms = 0;
};

class Explorer {
 public:
  explicit Explorer(ExploreOptions options = {}) : options_(std::move(options)) {}
  /// An error names a planner that failed; a tick with nothing to do returns an empty path.
  ///
  /// Coordination without a server: every robot solves the team's allocation itself, from what
  /// each peer last said. A goal a robot committed to is its own: the others plan that robot's
  /// route from its goal (its depot is the goal) and leave the goal's task to it, so two robots do
  /// not head for one place and routes do not flip while a robot drives.
  ///
  /// A goal whose way the local plan finds blocked where the robot stands is given up, and the
  /// team's tasks are allocated again: with cut_blocked_edges, where graph edges on the blocked
  /// stretch are what the map blocks, the plan names them (blocked_edges) for the caller to cut,
  /// the goal's task stays, and the next tick allocates over the cut graph; else the goal is
  /// given up as visited and allocated again at once, up to max_replans times a tick.
  Result<TickPlan> Tick(const mapper::Mapper& mapper, const TickInput& input, Planners& planners);
  /// What this robot tells the team at a tick: its tasks less the goals it reached ...
  std::vector<frontier::Viewpoint> Unvisited(std::vector<frontier::Viewpoint> tasks) const;
  /// ... the goal it is committed to ...
  const std::optional<Eigen::Vector3d>& goal() const { return goal_; }
  /// ... and the places it found spent lately (reached goals, peers' tasks seen to the end).
  std::vector<Eigen::Vector3d> Spent() const;
  const ExploreOptions& options() const { return options_; }

 private:
  Result<TickPlan> TickOnce(const mapper::Mapper& mapper, const TickInput& input, Planners& planners);

  ExploreOptions options_;
  std::optional<Eigen::Vector3d> goal_;
  std::vector<Eigen::Vector3d> visited_;  ///< goals reached, given up, and places the team found spent
  std::vector<std::pair<double, Eigen::Vector3d>> spent_;  ///< (tick time, place) this robot found spent
  std::vector<std::pair<double, Eigen::Vector3d>> banned_;  ///< (until, place): goals given up as blocked, for a while
  std::deque<std::pair<double, Eigen::Vector3d>> moving_;   ///< (tick time, place) at the ticks that sent a path, the last stuck_window_s
  std::vector<Eigen::Vector3d> last_plan_;  ///< the last tick's refined plan (empty: none to keep) ...
  Eigen::Vector3d last_plan_goal_ = Eigen::Vector3d::Zero();  ///< ... and the goal it was for
  /// A goal given up as blocked: banned for a while (blocked_ban_s), else visited for good.
  void GiveUpBlocked(double now_s, const Eigen::Vector3d& goal);
  /// Whether the robot, at `here` now, sent a path at every tick since the window's start and
  /// stands less than stuck_min_m from where it stood there. The window is trimmed when a tick is
  /// added, so its start is the latest path tick at least stuck_window_s before the previous
  /// tick: stuck_window_s at the first firing, one tick more after that (6 s at 5 s and 1 s ticks).
  bool Stuck(double now_s, const Eigen::Vector3d& here) const;
  /// Records a place found spent here: visited for us and told to the team.
  void MarkSpent(double now_s, const Eigen::Vector3d& p);
};

/// A robot on a graph island (no task reachable from its node): the way back along its own
/// track (keyframe positions, oldest first), from the keyframe nearest `here` to the first one
/// within snap_m of a part of the graph that leads to a task, through keyframes at least 1 m
/// apart, at most about max_m long; a loop in the track (into a dead end and out again, back
/// within 1 m of where the path passed) is cut out. Empty when there is none.
std::vector<Eigen::Vector3d> BacktrackPath(const topo::FusedGraph& graph, const std::vector<Eigen::Vector3d>& track, const std::vector<TeamTask>& tasks,
                                           const Eigen::Vector3d& here, double snap_m, double max_m);

/// A way out of a tight place: back along the robot's own track (keyframe positions, oldest
/// first) from the keyframe nearest `here`, as BacktrackPath walks it, until the path is min_m
/// long. Empty when the track is shorter.
std::vector<Eigen::Vector3d> BackOutPath(const std::vector<Eigen::Vector3d>& track, const Eigen::Vector3d& here, double min_m);

/// The rest of `path` from `here`: `here`, then the path's vertices after the point of the path
/// nearest `here` (in x-y). Empty when the path is shorter than a segment or passes farther than
/// max_off_m from `here`.
std::vector<Eigen::Vector3d> RestOfPath(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& here, double max_off_m);

/// A graph path from the node nearest the robot, without the out-and-back at its start: where a
/// point of its first look_m (along the path) lies nearer `here` than the points before it, those
/// go (the nearest node lay behind the robot, and the path came back past it). The path itself
/// when it does not come back.
std::vector<Eigen::Vector3d> SkipBehind(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& here, double look_m);

/// The graph edges on a stretch the local plan found blocked: along the graph's shortest path
/// between the nodes nearest `from` and `to` (within snap_m), those `free` refuses (the straight
/// segment between their nodes is not collision-free). Empty when either end has no node, the
/// nodes are not connected, or every edge between is free.
std::vector<std::pair<int, int>> BlockedEdges(const topo::FusedGraph& graph, const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                              const std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>& free, double snap_m);

/// A path in the robot's world frame moved into its odometry frame, what the vehicle follows
/// (the first point: where the odometry says the robot is).
std::vector<Eigen::Vector3d> InOdometryFrame(const mapper::Mapper& mapper, const std::vector<Eigen::Vector3d>& path);

/// Cells the traversability layer refuses (steps, slopes, obstacles) set in `occupancy` one
/// voxel above the robot's ground clearance, where the FCL checks of the local plan see them.
void BurnRefusedCells(const topo::TraversabilityGrid& grid, const collision::RobotShape& robot, collision::Occupancy& occupancy);

/// Per keyframe of `keyframes` (in order), the odometry covariance accumulated from the nearest
/// anchored keyframe (`anchored[i]`) along the chain, either way; none anchored: from the first.
std::vector<geometry::Matrix6d> DriftCovariances(const mapper::Mapper& mapper, const std::vector<mapper::Mapper::KeyframePose>& keyframes,
                                                 const std::vector<bool>& anchored);

}  // namespace cairn::explore
