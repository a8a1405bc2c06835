#include "cairn/explore/explorer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "cairn/geometry/se3.hpp"

namespace cairn::explore {
namespace {

using Steady = std::chrono::steady_clock;

// A path's length in x-y [m].
double PathLength(const std::vector<Eigen::Vector3d>& path) {
  double length = 0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) length += (path[i + 1] - path[i]).head<2>().norm();
  return length;
}

constexpr const char* kBlocked = "the way to the goal is blocked";

double Ms(Steady::time_point since) { return std::chrono::duration<double, std::milli>(Steady::now() - since).count(); }

// A planar pose at p facing `yaw` (the vehicle's attitude on flat ground is enough for the
// prediction: roll and pitch do not accumulate drift on an odometry that sees gravity).
Eigen::Isometry3d PoseAt(const Eigen::Vector3d& p, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = p;
  return T;
}

double Yaw(const Eigen::Isometry3d& T) { return std::atan2(T.linear()(1, 0), T.linear()(0, 0)); }

/// Whether `p` lies within `radius` of one of `places` in the x-y plane.
bool Near(const std::vector<Eigen::Vector3d>& places, const Eigen::Vector3d& p, double radius) {
  return std::any_of(places.begin(), places.end(), [&](const Eigen::Vector3d& v) { return (v - p).head<2>().norm() < radius; });
}

// The polyline from its start to its first crossing of the region's boundary going out (or its
// end), resampled every step_m.
std::vector<Eigen::Vector3d> InsideSegment(const std::vector<Eigen::Vector3d>& path, const loop_selector::Region& region, double step_m,
                                           std::optional<Eigen::Vector3d>& exit) {
  std::vector<Eigen::Vector3d> out;
  if (path.empty()) return out;
  out.push_back(path[0]);
  double carried = 0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector3d a = path[i], b = path[i + 1];
    const double len = (b - a).norm();
    if (len < 1e-9) continue;
    // Walk the segment in small steps; stop where it leaves the region.
    const int n = std::max(1, static_cast<int>(std::ceil(len / (0.25 * step_m))));
    for (int k = 1; k <= n; ++k) {
      const Eigen::Vector3d q = a + (b - a) * (static_cast<double>(k) / n);
      carried += len / n;
      if (!region.Contains(q)) {
        exit = out.back();
        const auto crossings = loop_selector::BoundaryIntersections({a, b}, region);
        if (!crossings.empty()) exit = crossings.front();
        out.push_back(*exit);
        return out;
      }
      if (carried >= step_m) {
        out.push_back(q);
        carried = 0;
      }
    }
  }
  if ((out.back() - path.back()).norm() > 1e-6) out.push_back(path.back());
  return out;
}

// The robot's own keyframe positions, oldest first.
std::vector<Eigen::Vector3d> OwnTrack(const mapper::Mapper& mapper) {
  std::vector<Eigen::Vector3d> track;
  for (const auto& k : mapper.KeyframePoses(mapper.robot())) track.push_back(k.T_world_base.translation());
  return track;
}

}  // namespace

namespace {

// The robot's own track walked back from the keyframe nearest `here`, through keyframes at least
// 1 m apart, its loops cut out, until `done(keyframe, length so far)` (then `reached`) or about
// max_m of path.
std::vector<Eigen::Vector3d> WalkBack(const std::vector<Eigen::Vector3d>& track, const Eigen::Vector3d& here, double max_m,
                                      const std::function<bool(const Eigen::Vector3d&, double)>& done, bool& reached) {
  reached = false;
  if (track.empty()) return {};
  std::size_t nearest = 0;
  for (std::size_t i = 1; i < track.size(); ++i) {
    if ((track[i] - here).squaredNorm() < (track[nearest] - here).squaredNorm()) nearest = i;
  }
  // Keyframes a metre apart at least: a robot that turned on the spot has a keyframe per 15
  // degrees there, and a path through all of them jitters in place (suburban-M 101: 100 s).
  constexpr double kSpacingM = 1.0;
  std::vector<Eigen::Vector3d> path = {here};
  double length = 0;  // of the path
  double walked = 0;  // along the track, its loops included
  for (std::size_t i = nearest + 1; i-- > 0 && length <= max_m && walked <= 4 * max_m;) {
    const Eigen::Vector3d& p = track[i];
    if ((p - path.back()).head<2>().norm() < kSpacingM) continue;
    walked += (p - path.back()).norm();
    // Where the track comes back to a place the path passed, the loop between is cut out: the
    // robot drove into a dead end and out again, and the way back need not (suburban-M 101: a
    // robot backing out of a yard drove to the yard's end first and stood 40 s turning there).
    const auto again = std::find_if(path.begin(), path.end() - 1, [&](const Eigen::Vector3d& q) { return (p - q).head<2>().norm() < kSpacingM; });
    if (again != path.end() - 1) {
      path.erase(again + 1, path.end());
      length = 0;
      for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
      continue;
    }
    length += (p - path.back()).norm();
    path.push_back(p);
    if (done(p, length)) {
      reached = true;
      return path;
    }
  }
  return path;
}

}  // namespace

std::vector<Eigen::Vector3d> BacktrackPath(const topo::FusedGraph& graph, const std::vector<Eigen::Vector3d>& track, const std::vector<TeamTask>& tasks,
                                           const Eigen::Vector3d& here, double snap_m, double max_m) {
  // Connected components of the graph; those a task snaps to.
  const std::vector<int> component = graph.Components();
  const int components = component.empty() ? 0 : *std::max_element(component.begin(), component.end()) + 1;
  std::vector<bool> with_task(static_cast<std::size_t>(components), false);
  for (const TeamTask& t : tasks) {
    if (const int n = graph.NearestConnected(t.position, snap_m); n >= 0) with_task[static_cast<std::size_t>(component[static_cast<std::size_t>(n)])] = true;
  }
  bool reached = false;
  auto path = WalkBack(
      track, here, max_m,
      [&](const Eigen::Vector3d& p, double length) {
        const int n = graph.NearestConnected(p, snap_m);
        return n >= 0 && with_task[static_cast<std::size_t>(component[static_cast<std::size_t>(n)])] && length > 1.0;
      },
      reached);
  return reached ? path : std::vector<Eigen::Vector3d>{};
}

std::vector<Eigen::Vector3d> BackOutPath(const std::vector<Eigen::Vector3d>& track, const Eigen::Vector3d& here, double min_m) {
  // Walked on past min_m, so that a dead end the robot drove into and out of within that stretch
  // is cut out (backing out into it leads nowhere), then cut at min_m.
  constexpr double kLookM = 10.0;
  bool reached = false;
  std::vector<Eigen::Vector3d> path = WalkBack(track, here, min_m + kLookM, [](const Eigen::Vector3d&, double) { return false; }, reached);
  double length = 0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    length += (path[i] - path[i - 1]).norm();
    if (length >= min_m) {
      path.resize(i + 1);
      return path;
    }
  }
  return {};
}

std::vector<Eigen::Vector3d> RestOfPath(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& here, double max_off_m) {
  if (path.size() < 2) return {};
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d a = path[i].head<2>(), ab = path[i + 1].head<2>() - a;
    const double t = ab.squaredNorm() > 1e-12 ? std::clamp((here.head<2>() - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    const double d = (a + t * ab - here.head<2>()).norm();
    if (d < best_d) best_d = d, best = i;
  }
  if (best_d > max_off_m) return {};
  std::vector<Eigen::Vector3d> rest = {here};
  rest.insert(rest.end(), path.begin() + static_cast<std::ptrdiff_t>(best + 1), path.end());
  return rest;
}

std::vector<Eigen::Vector3d> SkipBehind(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& here, double look_m) {
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity(), along = 0;
  for (std::size_t i = 0; i < path.size() && along <= look_m; ++i) {
    if (i > 0) along += (path[i] - path[i - 1]).norm();
    if (const double d = (path[i] - here).head<2>().norm(); d < best_d) best_d = d, best = i;
  }
  return {path.begin() + static_cast<std::ptrdiff_t>(best), path.end()};
}

std::vector<std::pair<int, int>> BlockedEdges(const topo::FusedGraph& graph, const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                              const std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>& free, double snap_m) {
  const int a = graph.NearestConnected(from, snap_m), b = graph.NearestConnected(to, snap_m);
  if (a < 0 || b < 0 || a == b) return {};
  const auto path = graph.ShortestPath(a, b);
  if (!path) return {};
  std::vector<std::pair<int, int>> out;
  for (std::size_t i = 0; i + 1 < path->nodes.size(); ++i) {
    const int u = path->nodes[i], v = path->nodes[i + 1];
    if (!free(graph.Position(u), graph.Position(v))) out.emplace_back(u, v);
  }
  return out;
}

std::vector<Eigen::Vector3d> InOdometryFrame(const mapper::Mapper& mapper, const std::vector<Eigen::Vector3d>& path) {
  const Eigen::Isometry3d T_odom_world = mapper.OdometryPose() * mapper.CurrentPose().inverse();
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < path.size(); ++i) out.push_back(i == 0 ? mapper.OdometryPose().translation() : Eigen::Vector3d(T_odom_world * path[i]));
  return out;
}

void BurnRefusedCells(const topo::TraversabilityGrid& grid, const collision::RobotShape& robot, collision::Occupancy& occupancy) {
  const double res = occupancy.resolution_m;
  for (int y = 0; y < grid.ny; ++y) {
    for (int x = 0; x < grid.nx; ++x) {
      const std::size_t i = grid.Index(x, y);
      const topo::CellLabel l = grid.labels[i];
      if ((l != topo::CellLabel::kUntraversable && l != topo::CellLabel::kObstacle) || std::isnan(grid.ground_z[i])) continue;
      const Eigen::Vector3d c(grid.origin.x() + (x + 0.5) * grid.resolution_m, grid.origin.y() + (y + 0.5) * grid.resolution_m,
                              grid.ground_z[i] + robot.ground_clearance_m + 0.5 * res);
      const Eigen::Vector3d v = (c - occupancy.origin) / res;
      const int vx = static_cast<int>(std::floor(v.x())), vy = static_cast<int>(std::floor(v.y())), vz = static_cast<int>(std::floor(v.z()));
      if (vx < 0 || vy < 0 || vz < 0 || vx >= occupancy.nx || vy >= occupancy.ny || vz >= occupancy.nz) continue;
      occupancy.Set(vx, vy, vz);
    }
  }
}

Result<mdvrp::Solution> LocalPlanners::Allocate(const mdvrp::Problem& problem, const mdvrp::Options& options, const std::vector<std::string>&) {
  return mdvrp::Solve(problem, options);
}

Result<loop_selector::Selection> LocalPlanners::SelectLoops(const LoopQuery& q) {
  if (q.noise.size() != q.increments.size()) return Error{"select loops: " + std::to_string(q.noise.size()) + " noise matrices for " + std::to_string(q.increments.size()) + " increments"};
  const auto predicted = loop_selector::Propagate(q.start, q.increments, q.noise);
  return loop_selector::SelectLoops(predicted, q.peers, q.region, q.recent, q.now_s, q.options);
}

Result<refiner::RefineResult> LocalPlanners::Refine(const refiner::RefineProblem& problem, const refiner::RefineOptions& options) {
  return refiner::Refine(problem, options);
}

std::vector<geometry::Matrix6d> DriftCovariances(const mapper::Mapper& mapper, const std::vector<mapper::Mapper::KeyframePose>& keyframes,
                                                 const std::vector<bool>& anchored) {
  const std::size_t n = keyframes.size();
  std::vector<geometry::Matrix6d> out(n, geometry::Matrix6d::Zero());
  if (n == 0) return out;
  const bool any = std::find(anchored.begin(), anchored.end(), true) != anchored.end();
  const auto step = [&](std::size_t a, std::size_t b) {
    return mapper.OdometryCovariance(keyframes[a].T_world_base.inverse() * keyframes[b].T_world_base);
  };
  // Forward from the last anchor, backward from the next one; the smaller wins.
  std::vector<std::optional<geometry::Matrix6d>> fwd(n), bwd(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (anchored[i] || (!any && i == 0)) fwd[i] = geometry::Matrix6d::Zero();
    else if (i > 0 && fwd[i - 1]) fwd[i] = *fwd[i - 1] + step(i - 1, i);
  }
  for (std::size_t i = n; i-- > 0;) {
    if (anchored[i]) bwd[i] = geometry::Matrix6d::Zero();
    else if (i + 1 < n && bwd[i + 1]) bwd[i] = *bwd[i + 1] + step(i + 1, i);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (fwd[i] && (!bwd[i] || fwd[i]->trace() <= bwd[i]->trace())) out[i] = *fwd[i];
    else if (bwd[i]) out[i] = *bwd[i];
  }
  return out;
}

void Explorer::MarkSpent(double now_s, const Eigen::Vector3d& p) {
  visited_.push_back(p);
  spent_.emplace_back(now_s, p);
}

std::vector<Eigen::Vector3d> Explorer::Spent() const {
  std::vector<Eigen::Vector3d> out;
  if (!options_.share_spent || spent_.empty()) return out;
  const double since = spent_.back().first - options_.spent_memory_s;
  for (auto it = spent_.rbegin(); it != spent_.rend() && it->first >= since; ++it) out.push_back(it->second);
  return out;
}

std::vector<frontier::Viewpoint> Explorer::Unvisited(std::vector<frontier::Viewpoint> tasks) const {
  std::erase_if(tasks, [&](const frontier::Viewpoint& v) { return Near(visited_, v.position, options_.visited_radius_m); });
  return tasks;
}

void Explorer::GiveUpBlocked(double now_s, const Eigen::Vector3d& goal) {
  if (options_.blocked_ban_s > 0) banned_.emplace_back(now_s + options_.blocked_ban_s, goal);
  else visited_.push_back(goal);
}

bool Explorer::Stuck(double now_s, const Eigen::Vector3d& here) const {
  if (options_.stuck_window_s <= 0 || moving_.empty()) return false;
  const auto& [since_s, at] = moving_.front();
  return since_s <= now_s - options_.stuck_window_s + 1e-6 && (here - at).head<2>().norm() < options_.stuck_min_m;
}

Result<TickPlan> Explorer::Tick(const mapper::Mapper& mapper, const TickInput& input, Planners& planners) {
  double allocate_ms = 0, select_ms = 0, refine_ms = 0;
  std::string dropped;  // the goal held at the tick's start: how it went (a replan starts without one)
  std::erase_if(banned_, [&](const auto& b) { return b.first <= input.now_s; });
  const Eigen::Vector3d here = mapper.keyframe_count() > 0 ? Eigen::Vector3d(mapper.CurrentPose().translation()) : Eigen::Vector3d::Zero();
  // Back along our own track, when asked for (the track is read only then).
  const auto back_out = [&](TickPlan& plan) {
    if (options_.backout_m <= 0) return false;
    auto path = BackOutPath(OwnTrack(mapper), here, options_.backout_m);
    if (path.size() < 2) return false;
    plan.path = std::move(path);
    plan.backtrack = true;
    plan.backed_out = true;
    plan.idle_reason.clear();
    return true;
  };
  // A robot that drove its paths for the window and did not get anywhere (turning on the spot,
  // nudging at an obstacle its map does not show as one) gives the goal up as blocked.
  if (goal_ && Stuck(input.now_s, here)) {
    GiveUpBlocked(input.now_s, *goal_);
    goal_.reset();
    moving_.clear();
    last_plan_.clear();
    TickPlan plan;
    plan.goal_dropped = "no progress";
    if (back_out(plan)) return plan;
    dropped = plan.goal_dropped;
  }
  for (int replans = 0;; ++replans) {
    auto plan = TickOnce(mapper, input, planners);
    if (!plan) return plan;
    allocate_ms += plan->allocate_ms;
    select_ms += plan->select_ms;
    refine_ms += plan->refine_ms;
    if (dropped.empty()) dropped = plan->goal_dropped;
    // Blocked edges are cut by the caller: a replan before that would meet them again.
    if (plan->idle_reason != kBlocked || !plan->blocked_edges.empty() || replans >= options_.max_replans) {
      if (plan->idle_reason == kBlocked && plan->blocked_edges.empty()) back_out(*plan);
      if (plan->path.size() >= 2 && !plan->backtrack && options_.stuck_window_s > 0) {
        moving_.emplace_back(input.now_s, here);
        while (moving_.size() > 1 && moving_[1].first <= input.now_s - options_.stuck_window_s + 1e-6) moving_.pop_front();
      } else {
        moving_.clear();
      }
      if (!plan->refined || plan->backtrack || plan->path.size() < 2) last_plan_.clear();  // nothing to keep
      plan->replans = static_cast<std::size_t>(replans);
      plan->goal_dropped = dropped;
      plan->allocate_ms = allocate_ms;
      plan->select_ms = select_ms;
      plan->refine_ms = refine_ms;
      return plan;
    }
  }
}

Result<TickPlan> Explorer::TickOnce(const mapper::Mapper& mapper, const TickInput& input, Planners& planners) {
  TickPlan plan;
  if (mapper.keyframe_count() == 0) {
    plan.idle_reason = "no keyframe yet";
    return plan;
  }
  const std::string& self = mapper.robot();
  // 1. Depots and tasks. A peer's committed goal is its own: its route starts there.
  const Eigen::Isometry3d T_now = mapper.CurrentPose();
  const Eigen::Vector3d here = T_now.translation();
  std::vector<Eigen::Vector3d> positions;
  struct Claim {
    Eigen::Vector3d goal, claimer_at;  // a peer's goal and where the peer is, our frame
    std::string claimer;
  };
  std::vector<Claim> claims;
  std::vector<std::optional<double>> headings;  // of the robots that set out from where they stand
  std::size_t me = 0;
  for (const std::string& r : mapper.config().team) {
    if (r != self && input.absent.count(r)) continue;
    const auto T = mapper.LatestPose(r);
    if (!T) continue;
    Eigen::Vector3d at = T->translation();
    // Every robot's heading at its latest keyframe, ours too: what the peers know of it, so that
    // each robot solves the team's allocation from the same costs (with our current heading the
    // robots' solutions differed, and two headed for one place on 3 ticks of urban-S's 60 s, not 1).
    std::optional<double> heading = Yaw(*T);
    if (r == self) {
      me = plan.depots.size();
    } else if (const auto peer = input.peers.find(r); peer != input.peers.end() && peer->second.goal) {
      if (const auto F = mapper.FrameOf(r)) {
        at = *F * *peer->second.goal;
        claims.push_back({at, T->translation(), r});
        heading.reset();
      }
    }
    plan.depots.push_back(r);
    positions.push_back(at);
    headings.push_back(heading);
  }
  std::vector<TeamTask> tasks;
  for (const auto& v : input.own_tasks) tasks.push_back({v.position, v.gain_m3, self});
  for (const auto& [peer, report] : input.peers) {
    const auto T = mapper.FrameOf(peer);
    if (!T || peer == self) continue;  // not tied: its frame means nothing here
    for (const auto& t : report.tasks) tasks.push_back({*T * t.position, t.gain_m3, peer});
    if (!options_.share_spent) continue;
    for (const Eigen::Vector3d& p : report.spent) {
      const Eigen::Vector3d q = *T * p;
      if (Near(visited_, q, 0.5)) continue;
      visited_.push_back(q);
      ++plan.spent_heard;
    }
  }
  // The peers' tasks in our horizon that our map shows seen to the end.
  if (options_.share_spent && mapper.grid()) {
    const topo::TraversabilityGrid& g = *mapper.grid();
    // Every unknown cell of our map counts here, also where only a peer has been: a peer's task is
    // spent only when our own map shows it seen.
    frontier::FrontierConfig fc = mapper.config().frontier;
    fc.peer_explored_unknown_open = true;
    const Eigen::Vector2d lo = g.origin + Eigen::Vector2d::Constant(fc.sensor_range_m),
                          hi = g.origin + Eigen::Vector2d(g.nx, g.ny) * g.resolution_m - Eigen::Vector2d::Constant(fc.sensor_range_m);
    std::vector<char> open;
    for (const TeamTask& t : tasks) {
      if (t.owner == self || Near(visited_, t.position, options_.visited_radius_m)) continue;
      const Eigen::Vector2d p = t.position.head<2>();
      if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any() || g.LabelAt(p) != topo::CellLabel::kTraversable) continue;
      if (open.empty()) open = frontier::OpenSpace(g, fc, mapper.explored().empty() ? nullptr : &mapper.explored());
      if (frontier::VisibleUnknownVolume(g, p, fc, &open) >= options_.spent_ratio * t.gain_m3) continue;
      MarkSpent(input.now_s, t.position);
      plan.spent_found.push_back(t.position);
    }
  }
  // A goal the robot stood on is done, whether or not its frontier went away (what is left
  // unknown there is out of the sensor's view from that viewpoint).
  // The goal's place on the graph counts too: a viewpoint off the connected graph is reached
  // through its nearest connected node, where the path to it ends.
  const auto reached = [&](const Eigen::Vector3d& goal) {
    if ((goal - here).head<2>().norm() <= options_.commit_m) return true;
    const int n = mapper.graph().NearestConnected(goal, AllocationOptions{}.snap_m);
    return n >= 0 && (mapper.graph().Position(n) - here).head<2>().norm() <= options_.commit_m;
  };
  const auto drop = [&](const char* why) {
    goal_.reset();
    plan.goal_dropped = why;
  };
  if (goal_ && reached(*goal_)) {
    MarkSpent(input.now_s, *goal_);
    drop("reached");
  }
  std::erase_if(tasks, [&](const TeamTask& t) { return Near(visited_, t.position, options_.visited_radius_m); });
  tasks = MergeTasks(std::move(tasks), options_.merge_radius_m);
  plan.team_tasks = tasks.size();
  // Goals this robot gave up as blocked lately are not its to allocate (the others still may).
  if (!banned_.empty()) {
    std::vector<Eigen::Vector3d> banned;
    for (const auto& b : banned_) banned.push_back(b.second);
    plan.banned_tasks = static_cast<std::size_t>(
        std::erase_if(tasks, [&](const TeamTask& t) { return Near(banned, t.position, options_.visited_radius_m); }));
  }
  // Our goal stays while a task is still there (a peer may have seen its frontier go); then it
  // is our depot, and its task is not allocated again.
  if (goal_ && !std::any_of(tasks.begin(), tasks.end(), [&](const TeamTask& t) { return (t.position - *goal_).head<2>().norm() < options_.merge_radius_m; })) {
    drop("its task went");
  }
  // ... and while the graph still leads there (a refusal or a correction may have cut the way).
  if (goal_ && !GraphPath(mapper.graph(), here, *goal_)) drop("no graph path to it");
  // Two robots that chose one place (each before it heard the other): the nearer keeps it
  // (equal: the first in the team list), as both decide alike.
  const auto& team = mapper.config().team;
  std::vector<Eigen::Vector3d> taken;
  for (const Claim& c : claims) {
    taken.push_back(c.goal);
    if (!goal_ || (c.goal - *goal_).head<2>().norm() >= options_.merge_radius_m) continue;
    const double ours = (*goal_ - here).head<2>().norm(), theirs = (*goal_ - c.claimer_at).head<2>().norm();
    const bool first = std::find(team.begin(), team.end(), self) < std::find(team.begin(), team.end(), c.claimer);
    if (theirs < ours || (theirs == ours && !first)) drop("a nearer robot chose it");
  }
  if (goal_) {
    positions[me] = *goal_;
    headings[me].reset();
    taken.push_back(*goal_);
  }
  std::erase_if(tasks, [&](const TeamTask& t) { return Near(taken, t.position, options_.merge_radius_m); });
  // Small tasks wait while a large one is there (ExploreOptions::small_task_gain_m3); they come
  // back below when no large one is reachable on the graph.
  std::vector<TeamTask> small;
  if (options_.small_task_gain_m3 > 0) {
    const auto large_end = std::stable_partition(tasks.begin(), tasks.end(), [&](const TeamTask& t) { return t.gain_m3 >= options_.small_task_gain_m3; });
    if (large_end != tasks.begin()) {
      small.assign(large_end, tasks.end());
      tasks.erase(large_end, tasks.end());
    }
  }
  const auto offer = [&plan](const std::vector<TeamTask>& list) {
    for (const TeamTask& t : list) {
      plan.tasks.push_back(t.position);
      plan.task_gains_m3.push_back(t.gain_m3);
    }
  };
  offer(tasks);
  if (tasks.empty() && !goal_) {
    plan.idle_reason = plan.team_tasks == 0                   ? "no task left"
                       : plan.banned_tasks == plan.team_tasks ? "every task left is blocked for now"
                                                              : "the others take every task";
    return plan;
  }
  // 2. Allocation (of what is not taken; our goal comes first).
  Steady::time_point t0;
  if (goal_) plan.route.push_back(*goal_);
  if (!tasks.empty()) {
    AllocationOptions ao;
    ao.lambda = options_.mdvrp ? options_.lambda : 0.0;
    ao.closed = !options_.mdvrp;
    ao.headings = headings;
    ao.turn_cost_m_per_rad = options_.turn_cost_m_per_rad;
    auto alloc = BuildAllocation(mapper.graph(), positions, tasks, ao);
    if (alloc && alloc->problem.tasks.empty() && !small.empty()) {
      offer(small);
      tasks.insert(tasks.end(), small.begin(), small.end());
      small.clear();
      alloc = BuildAllocation(mapper.graph(), positions, tasks, ao);
    }
    if (!alloc) return Error{alloc.error()};
    plan.small_tasks_waiting = small.size();
    plan.unreachable_tasks = alloc->unreachable.size();
    if (!alloc->problem.tasks.empty()) {
      mdvrp::Options mo;
      mo.budget_ms = 0;  // no clock: an iteration budget gives the same plan on any machine
      mo.max_iterations = options_.allocator_iterations;
      mo.seed = 1;
      t0 = Steady::now();
      auto solution = planners.Allocate(alloc->problem, mo, plan.depots);
      plan.allocate_ms = Ms(t0);
      if (!solution) return Error{"allocate: " + solution.error()};
      const auto R = static_cast<int>(plan.depots.size());
      if (me < solution->routes.size()) {
        for (int node : solution->routes[me]) {
          const int t = node - R;
          if (t < 0 || t >= static_cast<int>(alloc->task_index.size())) return Error{"allocate: task node " + std::to_string(node) + " out of range"};
          plan.route.push_back(tasks[alloc->task_index[static_cast<std::size_t>(t)]].position);
        }
      }
    } else if (!goal_) {
      plan.idle_reason = "no task reachable on the graph";  // by any robot: nothing to go back for
      return plan;
    }
  }
  const topo::FusedGraph& graph = mapper.graph();
  const double snap_m = AllocationOptions{}.snap_m;
  if (plan.route.empty()) {
    // The others' routes cover every task (or none is reachable from our depot in the problem):
    // a robot standing still explores nothing, so it takes the task nearest over the graph.
    if (const int from = graph.NearestConnected(here, snap_m); from >= 0) {
      const std::vector<double> d = graph.Distances(from);
      double best = std::numeric_limits<double>::infinity();
      // The small tasks that wait only when no large one is reachable.
      for (const std::vector<TeamTask>* list : {&tasks, &small}) {
        for (const TeamTask& t : *list) {
          const int n = graph.NearestConnected(t.position, snap_m);
          if (n >= 0 && d[static_cast<std::size_t>(n)] < best) {
            best = d[static_cast<std::size_t>(n)];
            plan.route.assign(1, t.position);
          }
        }
        if (!plan.route.empty()) break;
      }
    }
  }
  if (plan.route.empty() && !tasks.empty()) {
    // On an island of the graph (what the map shows now cut its edges, a robot passing by among
    // them): back along the robot's own track, which it drove, to where the graph leads to a task.
    if (auto back = BacktrackPath(graph, OwnTrack(mapper), tasks, here, snap_m, options_.backtrack_m); !back.empty()) {
      plan.path = std::move(back);
      plan.backtrack = true;
      return plan;
    }
  }
  if (plan.route.empty()) {
    plan.idle_reason = "no task reachable from here";
    return plan;
  }
  goal_ = plan.route.front();

  // 3. The global path along the route, until it has left R_p.
  loop_selector::Region region;
  region.centre = here.head<2>();
  region.half_size_m = options_.region_half_m;
  std::vector<Eigen::Vector3d> global = {here};
  std::size_t first_leg_end = 0;  // index in `global` where the leg to the goal ends
  bool left = false;
  for (const Eigen::Vector3d& task : plan.route) {
    auto leg = GraphPath(mapper.graph(), global.back(), task);
    if (!leg) return Error{"global path: " + leg.error()};
    // The node nearest the robot may lie behind it, on a path that comes back past it
    // (urban-M 101: a robot in a curb's corner sent out 1 m and back, the vehicle's pursuit
    // steering for the way back and into the curb, 200 s).
    if (global.size() == 1 && options_.skip_behind_m > 0) *leg = SkipBehind(*leg, here, options_.skip_behind_m);
    for (const auto& p : *leg) {
      left = left || !region.Contains(p);
      global.push_back(p);
    }
    if (first_leg_end == 0) first_leg_end = global.size() - 1;
    if (left) break;
  }
  // The local plan ends at the goal when it lies in R_p, else where the path leaves R_p (I_p).
  const bool goal_inside = region.Contains(plan.route.front()) && !std::any_of(global.begin(), global.begin() + static_cast<std::ptrdiff_t>(first_leg_end) + 1,
                                                                               [&](const Eigen::Vector3d& p) { return !region.Contains(p); });
  std::optional<Eigen::Vector3d> exit;
  const std::vector<Eigen::Vector3d> first_leg(global.begin(), global.begin() + static_cast<std::ptrdiff_t>(first_leg_end) + 1);
  const std::vector<Eigen::Vector3d> segment = InsideSegment(goal_inside ? first_leg : global, region, options_.step_m, exit);
  const Eigen::Vector3d local_end = goal_inside || !exit ? plan.route.front() : *exit;

  // 4. Loop selection along the segment.
  if (options_.loop_aware) {
    LoopQuery q;
    q.robot = self;
    q.global_path = global;
    q.region = region;
    q.now_s = input.now_s;
    q.options = options_.selector;
    std::map<std::pair<std::string, std::uint32_t>, bool> anchored_ends;
    for (const auto& [a, b] : mapper.LoopClosures()) anchored_ends[a] = anchored_ends[b] = true;
    // The robot's own drift since its last anchor: the start's covariance.
    const auto own = mapper.KeyframePoses(self);
    std::vector<bool> own_anchor(own.size());
    for (std::size_t i = 0; i < own.size(); ++i) own_anchor[i] = i == 0 || anchored_ends.count({self, own[i].keyframe});
    const auto own_cov = DriftCovariances(mapper, own, own_anchor);
    q.start.T_world_body = T_now;
    q.start.covariance = own_cov.empty() ? geometry::Matrix6d::Zero() : geometry::Matrix6d(own_cov.back() + mapper.OdometryCovariance(own.back().T_world_base.inverse() * T_now));
    double yaw = Yaw(T_now);
    Eigen::Isometry3d prev = PoseAt(segment.front(), yaw);
    for (std::size_t i = 1; i < segment.size(); ++i) {
      const Eigen::Vector3d d = segment[i] - segment[i - 1];
      if (d.head<2>().norm() > 1e-6) yaw = std::atan2(d.y(), d.x());
      const Eigen::Isometry3d next = PoseAt(segment[i], yaw);
      const Eigen::Isometry3d inc = prev.inverse() * next;
      q.increments.push_back(geometry::Log(inc));
      q.noise.push_back(mapper.OdometryCovariance(inc));
      prev = next;
    }
    // Peer keyframes in R_p with their drift, and the loops they closed lately (the cooldown gate).
    for (const std::string& peer : plan.depots) {
      if (peer == self) continue;
      const auto kfs = mapper.KeyframePoses(peer);
      std::vector<bool> anchored(kfs.size());
      for (std::size_t i = 0; i < kfs.size(); ++i) anchored[i] = anchored_ends.count({peer, kfs[i].keyframe}) > 0;
      const auto cov = DriftCovariances(mapper, kfs, anchored);
      const auto index = static_cast<std::uint32_t>(q.peer_robots.size());
      q.peer_robots.push_back(peer);
      for (std::size_t i = 0; i < kfs.size(); ++i) {
        if (anchored[i]) q.recent.push_back({index, kfs[i].keyframe, kfs[i].stamp_s, kfs[i].T_world_base.translation()});
        if (!region.Contains(kfs[i].T_world_base.translation())) continue;
        q.peers.push_back({index, kfs[i].keyframe, kfs[i].T_world_base, cov[i]});
      }
    }
    if (!q.peers.empty()) {
      const std::size_t keep = q.options.top_k;
      if (options_.max_loop_detour_m > 0) q.options.top_k = 4 * keep;  // room for the detour filter
      t0 = Steady::now();
      auto sel = planners.SelectLoops(q);
      plan.select_ms = Ms(t0);
      if (!sel) return Error{"select loops: " + sel.error()};
      plan.loops_in_region = sel->in_region;
      for (const auto& c : sel->selected) {
        const auto& m = std::find_if(q.peers.begin(), q.peers.end(), [&](const auto& p) { return p.robot == c.robot && p.keyframe == c.keyframe; });
        if (m != q.peers.end()) plan.loop_waypoints.push_back(m->T_world_body.translation());
      }
      if (options_.max_loop_detour_m > 0) {
        // Revisits on the way, not trips back: at the start all robots' keyframes lie together and
        // anchored, so the best candidates of a robot that has left pull it home (urban-S seed 2, 150 s:
        // 55 % coverage with the loop waypoints as they come, 72 % without them or with this cap).
        std::vector<Eigen::Vector3d> near;
        for (std::size_t i : OnTheWay(graph, here, local_end, plan.loop_waypoints, options_.max_loop_detour_m, keep, snap_m)) near.push_back(plan.loop_waypoints[i]);
        plan.loop_waypoints = std::move(near);
      }
    }
  }

  // 5. The local plan over V_info on the graph inside R_p.
  refiner::RefineProblem rp;
  rp.start = here;
  rp.intersections = {local_end};
  rp.exit = 0;
  rp.loops = plan.loop_waypoints;
  const topo::FusedGraph& g = mapper.graph();
  std::vector<int> local(static_cast<std::size_t>(g.node_capacity()), -1);
  double zlo = here.z(), zhi = here.z();
  for (int n = 0; n < g.node_capacity(); ++n) {
    if (!g.Alive(n) || !region.Contains(g.Position(n))) continue;
    local[static_cast<std::size_t>(n)] = static_cast<int>(rp.graph.vertices.size());
    rp.graph.vertices.push_back(g.Position(n));
    zlo = std::min(zlo, g.Position(n).z());
    zhi = std::max(zhi, g.Position(n).z());
  }
  for (int n = 0; n < g.node_capacity(); ++n) {
    const int a = local[static_cast<std::size_t>(n)];
    if (a < 0) continue;
    std::vector<std::pair<int, double>> adjacent(g.Adjacent(n).begin(), g.Adjacent(n).end());
    std::sort(adjacent.begin(), adjacent.end());  // the map's order is not the same on every machine
    for (const auto& [m, cost] : adjacent) {
      const int b = m >= 0 && m < g.node_capacity() ? local[static_cast<std::size_t>(m)] : -1;
      if (b > a) rp.graph.edges.push_back({a, b, cost});
    }
  }
  const collision::RobotShape& robot = mapper.config().subgraph.robot;
  const double margin = 1.0;
  rp.occupancy = mapper.map().Occupied(Eigen::Vector3d(region.centre.x() - region.half_size_m - margin, region.centre.y() - region.half_size_m - margin, zlo - 0.5),
                                       Eigen::Vector3d(region.centre.x() + region.half_size_m + margin, region.centre.y() + region.half_size_m + margin,
                                                       zhi + robot.height_m + 0.5));
  // Steps and slopes are below the body's clearance, so the FCL checks would let a shortcut
  // cross a curb the graph goes around: the traversability layer's refused cells go in as
  // obstacles one voxel above the clearance.
  if (mapper.grid()) BurnRefusedCells(*mapper.grid(), robot, rp.occupancy);
  rp.robot = robot;
  refiner::RefineOptions ro;
  ro.tsp.budget_ms = 0;
  ro.tsp.max_kicks = options_.tsp_kicks;
  ro.repair_ms = options_.repair_ms;
  ro.escape_m = options_.escape_m;
  t0 = Steady::now();
  auto refined = !options_.refine               ? Result<refiner::RefineResult>(Error{"no refiner"})
                 : rp.graph.vertices.empty()     ? Result<refiner::RefineResult>(Error{"no graph vertex in R_p"})
                                                 : planners.Refine(rp, ro);
  plan.refine_ms = Ms(t0);
  // Collision checks over R_p's occupancy, straight on its bits (collision::SegmentFree).
  const auto segment_free = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return collision::SegmentFree(rp.occupancy, robot, a, b);
  };
  // Past the goal (in R_p) the path runs on along the global path to the next task, as far as
  // run_on_m and the occupancy allow: the vehicle keeps its speed through the goal.
  std::vector<Eigen::Vector3d> run_on;
  if (goal_inside && options_.run_on_m > 0 && first_leg_end + 1 < global.size()) {
    Eigen::Vector3d last = plan.route.front();
    double length = 0;
    for (std::size_t i = first_leg_end + 1; i < global.size() && length < options_.run_on_m; ++i) {
      const Eigen::Vector3d& p = global[i];
      const double d = (p - last).head<2>().norm();
      if (d < 0.3) continue;
      if (!region.Contains(p) || !segment_free(last, p)) break;
      run_on.push_back(p);
      length += d;
      last = p;
    }
  }
  const auto with_run_on = [&](std::vector<Eigen::Vector3d> path) {
    if (run_on.empty() || path.empty() || (path.back() - plan.route.front()).head<2>().norm() > 0.5) return path;
    for (const auto& p : run_on) {
      plan.run_on_m += (p - path.back()).head<2>().norm();
      path.push_back(p);
    }
    return path;
  };
  // A way out of an obstacle's reach that leads nowhere on (every waypoint unreachable from
  // there, or the leg on cut where it starts) is no plan: as when the refiner could not help
  // (suburban-M 101: a 5 cm path to the way out sent every tick, the robot standing on it for 121 s).
  const bool escaped_nowhere = refined && refined->escaped_m > 0 &&
                               (refined->path.size() <= 2 || (!refined->blocked.empty() && (refined->path.back() - here).head<2>().norm() <= options_.commit_m));
  if (refined && refined->path.size() >= 2 && !escaped_nowhere) {
    plan.refined = true;
    plan.refine_blocked = refined->blocked.size();
    plan.escaped_m = refined->escaped_m;
    plan.path = with_run_on(refined->path);
    // Cut short by what the occupancy shows (the graph is older), where the robot already is: the
    // goal cannot be reached from here for now, and the next tick allocates without it (else the
    // robot would stand at the cut for good). With cut_blocked_edges the graph edges on the cut
    // that the occupancy blocks go and the task stays; else, or with none to cut, the goal is
    // given up as if visited.
    if (!refined->blocked.empty() && (refined->path.back() - here).head<2>().norm() <= options_.commit_m) {
      const refiner::BlockedSegment& cut = refined->blocked.front();
      plan.blocked_reason = cut.reason;
      if (options_.cut_blocked_edges) plan.blocked_edges = BlockedEdges(graph, cut.from, cut.to, segment_free, snap_m);
      if (plan.blocked_edges.empty()) {
        // A goal inside an obstacle stays one; a way blocked may open (or be another robot's).
        if (cut.reason == refiner::kWaypointInObstacle) visited_.push_back(*goal_);
        else GiveUpBlocked(input.now_s, *goal_);
      }
      drop("blocked");
      plan.path.clear();
      plan.idle_reason = kBlocked;
      return plan;
    }
    // The last tick's plan to this goal, while the robot gets on along it, it is free, and the new
    // one is not much shorter. A robot that did not get on since (a plan its vehicle cannot
    // drive, a corner it cannot turn) takes the new plan, whatever way it goes.
    if (options_.keep_plan_m > 0 && !last_plan_.empty() && goal_ && (last_plan_goal_ - *goal_).head<2>().norm() < 0.5 &&
        (here - last_plan_.front()).head<2>().norm() >= options_.keep_plan_progress_m) {
      std::vector<Eigen::Vector3d> rest = RestOfPath(last_plan_, here, 1.0);
      bool free = rest.size() >= 2 && PathLength(rest) < PathLength(plan.path) + options_.keep_plan_m;
      for (std::size_t i = 0; free && i + 1 < rest.size(); ++i) free = segment_free(rest[i], rest[i + 1]);
      if (free) {
        plan.path = std::move(rest);
        plan.kept = true;
      }
    }
    last_plan_ = plan.path;
    if (goal_) last_plan_goal_ = *goal_;
    return plan;
  }
  // The refiner could not help (no local vertex, a cut at the start): the global path's segment.
  plan.path = with_run_on(segment);
  if (plan.path.size() < 2) plan.idle_reason = refined ? "the local plan is empty" : "refine: " + refined.error();
  return plan;
}

}  // namespace cairn::explore
