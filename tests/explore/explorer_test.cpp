#include "cairn/explore/explorer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "cairn/explore/absence.hpp"
#include "cairn/geometry/se3.hpp"
#include "team_run.hpp"

namespace cairn::explore {
namespace {

using evaluation::HeadingDriftRobot;
using evaluation::RingWorld;
using evaluation::TeamRun;

// One robot on the ring road's southern straight, stopped, with two tasks ahead on the road: the
// goal 4 m on and the next 11 m on.
struct OnTheStraight {
  TeamRun team{RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 1)}, [] {
                 mapper::MapperConfig c;
                 c.subgraph.horizon_m = 30;
                 return c;
               }()};
  TickInput input;
  Eigen::Vector3d goal, next;

  OnTheStraight() {
    team.legs[0] = {{{-15, -15}, {-9, -15}}};
    EXPECT_TRUE(team.Run(12).ok());
    const mapper::Mapper& m = team.mapper(0);
    const Eigen::Vector3d here = m.CurrentPose().translation();
    goal = TaskAt(m, here + Eigen::Vector3d(4, 0, 0));
    next = TaskAt(m, here + Eigen::Vector3d(11, 0, 0));
    input.now_s = team.sim().time_s();
    for (const Eigen::Vector3d& p : {goal, next}) {
      frontier::Viewpoint v;
      v.position = p;
      v.gain_m3 = 50;
      v.node = m.graph().Nearest(p, 1.0);
      input.own_tasks.push_back(v);
    }
  }
  static Eigen::Vector3d TaskAt(const mapper::Mapper& m, const Eigen::Vector3d& p) {
    const int n = m.graph().NearestConnected(p, 1.0);
    EXPECT_GE(n, 0) << "no graph node near " << p.transpose();
    return n >= 0 ? m.graph().Position(n) : p;
  }
  TickPlan Plan(double run_on_m, double small_task_gain_m3 = 0) {
    ExploreOptions o;
    o.loop_aware = false;
    o.run_on_m = run_on_m;
    o.small_task_gain_m3 = small_task_gain_m3;
    Explorer explorer(o);
    LocalPlanners planners;
    auto plan = explorer.Tick(team.mapper(0), input, planners);
    EXPECT_TRUE(plan.ok()) << plan.error();
    return plan.ok() ? *plan : TickPlan{};
  }
};

double Length(const std::vector<Eigen::Vector3d>& path) {
  double s = 0;
  for (std::size_t i = 1; i < path.size(); ++i) s += (path[i] - path[i - 1]).head<2>().norm();
  return s;
}

// A path that ends at the goal makes the vehicle brake to a stop there and wait for the next
// tick; the plan runs on along the graph toward the route's next task instead.
TEST(Explorer, ThePlanRunsOnPastTheGoalTowardTheNextTask) {
  OnTheStraight s;
  const TickPlan ends = s.Plan(0);
  ASSERT_EQ(ends.route.size(), 2u);
  EXPECT_LT((ends.route.front() - s.goal).norm(), 1e-9);
  ASSERT_GE(ends.path.size(), 2u);
  EXPECT_LT((ends.path.back() - s.goal).head<2>().norm(), 0.5) << "without run-on the path ends at the goal";
  EXPECT_EQ(ends.run_on_m, 0.0);

  const TickPlan runs = s.Plan(4.0);
  ASSERT_GE(runs.path.size(), 2u);
  EXPECT_GT(runs.run_on_m, 3.0);
  EXPECT_LT(runs.run_on_m, 4.0 + 1.5);
  // It passes the goal, and goes on toward the next task.
  double closest = 1e9;
  for (const auto& p : runs.path) closest = std::min(closest, (p - s.goal).head<2>().norm());
  EXPECT_LT(closest, 0.5);
  EXPECT_LT((runs.path.back() - s.next).head<2>().norm(), (s.goal - s.next).head<2>().norm() - 3.0);
  EXPECT_NEAR(Length(runs.path), Length(ends.path) + runs.run_on_m, 0.5);
}

// Small tasks wait while a larger one is there: the near task that sees little is left for the
// far one that sees much; with no large task reachable on the graph, the small ones come back.
TEST(Explorer, SmallTasksWaitWhileALargeOneIsReachable) {
  OnTheStraight s;
  s.input.own_tasks[0].gain_m3 = 10;  // the near one sees little
  const TickPlan all = s.Plan(0);
  ASSERT_EQ(all.route.size(), 2u);
  EXPECT_LT((all.route.front() - s.goal).norm(), 1e-9);
  EXPECT_EQ(all.small_tasks_waiting, 0u);

  const TickPlan large = s.Plan(0, 30);
  ASSERT_EQ(large.route.size(), 1u);
  EXPECT_LT((large.route.front() - s.next).norm(), 1e-9);
  EXPECT_EQ(large.small_tasks_waiting, 1u);
  EXPECT_EQ(large.tasks.size(), 1u);

  // The large task off the graph (no node within reach): the small one is the goal again.
  s.input.own_tasks[1].position += Eigen::Vector3d(0, 60, 0);
  s.input.own_tasks[1].node = -1;
  const TickPlan back = s.Plan(0, 30);
  ASSERT_FALSE(back.route.empty());
  EXPECT_LT((back.route.front() - s.goal).norm(), 1e-9);
  EXPECT_EQ(back.small_tasks_waiting, 0u);
}

// A 5 s progress monitor, goals given up banned for 20 s, backing out this far (0: none).
ExploreOptions Monitored(double backout_m) {
  ExploreOptions o;
  o.loop_aware = false;
  o.stuck_window_s = 5;
  o.blocked_ban_s = 20;
  o.backout_m = backout_m;
  return o;
}

// The robot's own progress monitor: a robot that sends a path at every tick and gets nowhere
// (here it never moves) gives its goal up after the window and takes the next task in the same
// tick; a banned goal's task stays in what it tells the team, and comes back to it when the ban
// ends. With every task banned it says so (not "no task left", which ends a mission).
TEST(Explorer, ARobotThatGetsNowhereGivesItsGoalUpForAWhileAndTakesTheNextTask) {
  OnTheStraight s;
  ExploreOptions o = Monitored(0);
  Explorer explorer(o);
  LocalPlanners planners;
  const double t0 = s.input.now_s;
  const auto tick = [&](double t) {
    s.input.now_s = t0 + t;
    auto plan = explorer.Tick(s.team.mapper(0), s.input, planners);
    EXPECT_TRUE(plan.ok()) << plan.error();
    return plan.ok() ? *plan : TickPlan{};
  };
  const auto at = [](const std::optional<Eigen::Vector3d>& g, const Eigen::Vector3d& p) { return g && (*g - p).norm() < 1e-9; };
  for (int t = 0; t < 5; ++t) {
    const TickPlan plan = tick(t);
    ASSERT_GE(plan.path.size(), 2u) << "t=" << t;
    EXPECT_TRUE(plan.goal_dropped.empty()) << "t=" << t << ": " << plan.goal_dropped;
    EXPECT_TRUE(at(explorer.goal(), s.goal)) << "t=" << t;
  }
  TickPlan plan = tick(5);  // 5 s of paths, no progress
  EXPECT_EQ(plan.goal_dropped, "no progress");
  ASSERT_GE(plan.path.size(), 2u) << "the next task in the same tick";
  EXPECT_TRUE(at(explorer.goal(), s.next));
  EXPECT_EQ(plan.banned_tasks, 1u);
  EXPECT_EQ(explorer.Unvisited(s.input.own_tasks).size(), 2u) << "a banned goal's task is still the team's";
  for (int t = 6; t < 10; ++t) EXPECT_GE(tick(t).path.size(), 2u) << "t=" << t;
  plan = tick(10);  // the next one 5 s without progress too
  EXPECT_EQ(plan.goal_dropped, "no progress");
  EXPECT_LT(plan.path.size(), 2u);
  EXPECT_EQ(plan.idle_reason, "every task left is blocked for now");
  EXPECT_FALSE(explorer.goal());
  plan = tick(25);  // the first ban has ended
  ASSERT_GE(plan.path.size(), 2u) << plan.idle_reason;
  EXPECT_TRUE(at(explorer.goal(), s.goal));
  EXPECT_EQ(plan.banned_tasks, 1u);

  // Without a ban a goal given up is visited for good, for the team too.
  o.blocked_ban_s = 0;
  Explorer once(o);
  s.input.now_s = t0;
  for (int t = 0; t <= 5; ++t) {
    s.input.now_s = t0 + t;
    ASSERT_TRUE(once.Tick(s.team.mapper(0), s.input, planners).ok());
  }
  EXPECT_TRUE(at(once.goal(), s.next));
  EXPECT_EQ(once.Unvisited(s.input.own_tasks).size(), 1u);
}

// With backing out, the robot that got nowhere drives back along its own track (it came from
// the west) instead of planning again from the same place; its goal is banned as before.
TEST(Explorer, ARobotThatGetsNowhereBacksOutAlongItsOwnTrack) {
  OnTheStraight s;
  Explorer explorer(Monitored(3));
  LocalPlanners planners;
  const double t0 = s.input.now_s;
  for (int t = 0; t < 5; ++t) {
    s.input.now_s = t0 + t;
    const auto plan = explorer.Tick(s.team.mapper(0), s.input, planners);
    ASSERT_TRUE(plan.ok()) << plan.error();
    EXPECT_FALSE(plan->backtrack) << "t=" << t;
  }
  s.input.now_s = t0 + 5;
  const auto plan = explorer.Tick(s.team.mapper(0), s.input, planners);
  ASSERT_TRUE(plan.ok()) << plan.error();
  EXPECT_EQ(plan->goal_dropped, "no progress");
  EXPECT_TRUE(plan->backtrack);
  EXPECT_TRUE(plan->backed_out);
  ASSERT_GE(plan->path.size(), 2u);
  const Eigen::Vector3d here = s.team.mapper(0).CurrentPose().translation();
  EXPECT_LT(plan->path.back().x(), here.x() - 2.5) << "back west, the way it came";
  EXPECT_FALSE(explorer.goal());
  // The next tick plans again, without the banned goal.
  s.input.now_s = t0 + 6;
  const auto next = explorer.Tick(s.team.mapper(0), s.input, planners);
  ASSERT_TRUE(next.ok()) << next.error();
  EXPECT_FALSE(next->backtrack);
  EXPECT_EQ(next->banned_tasks, 1u);
}

// The rest of a path from a place beside it: the place, then the vertices after the nearest
// point of the path; nothing from a place far off it.
TEST(RestOfPath, StartsHereAndGoesOnFromTheNearestSegment) {
  const std::vector<Eigen::Vector3d> path = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}};
  using V = std::vector<Eigen::Vector3d>;
  EXPECT_EQ(RestOfPath(path, {5, 0.5, 0}, 1.0), (V{{5, 0.5, 0}, {10, 0, 0}, {10, 10, 0}}));
  EXPECT_EQ(RestOfPath(path, {10.5, 5, 0}, 1.0), (V{{10.5, 5, 0}, {10, 10, 0}}));
  EXPECT_EQ(RestOfPath(path, {-0.5, 0, 0}, 1.0), (V{{-0.5, 0, 0}, {10, 0, 0}, {10, 10, 0}}));
  EXPECT_TRUE(RestOfPath(path, {5, 5, 0}, 1.0).empty());
  EXPECT_TRUE(RestOfPath({{0, 0, 0}}, {0, 0, 0}, 1.0).empty());
}

// While the goal stays and the robot gets on, the last tick's plan stays the plan (its rest
// from here, free in the map): a refiner that answers another way each tick would turn the
// vehicle back and forth. A robot that did not get on, or a new goal, takes a new plan; without
// the option every tick's plan is new.
TEST(Explorer, ThePlanToTheSameGoalIsKeptWhileItIsFree) {
  OnTheStraight s;
  ExploreOptions o;
  o.loop_aware = false;
  o.keep_plan_m = 2;
  Explorer explorer(o);
  LocalPlanners planners;
  const double t0 = s.input.now_s;
  auto first = explorer.Tick(s.team.mapper(0), s.input, planners);
  ASSERT_TRUE(first.ok()) << first.error();
  ASSERT_GE(first->path.size(), 2u);
  EXPECT_FALSE(first->kept);
  // The robot drives 1.5 m on toward the goal (east, in the world as in its map).
  const Eigen::Vector3d start = s.team.mapper(0).CurrentPose().translation();
  const sim::VehicleState& vehicle = s.team.sim().vehicle(0).state();
  s.team.legs[0] = {{{vehicle.x, vehicle.y}, {vehicle.x + 1.5, vehicle.y}}};
  ASSERT_TRUE(s.team.Run(4).ok());
  const Eigen::Vector3d here = s.team.mapper(0).CurrentPose().translation();
  ASSERT_GT((here - start).head<2>().norm(), 0.5);
  s.input.now_s = t0 + 4;
  auto second = explorer.Tick(s.team.mapper(0), s.input, planners);
  ASSERT_TRUE(second.ok()) << second.error();
  EXPECT_TRUE(second->kept);
  EXPECT_EQ(second->path, RestOfPath(first->path, here, 1.0));
  // Standing where it stood: a new plan.
  s.input.now_s = t0 + 5;
  auto standing = explorer.Tick(s.team.mapper(0), s.input, planners);
  ASSERT_TRUE(standing.ok()) << standing.error();
  EXPECT_FALSE(standing->kept);
  // The goal's task goes: the next goal, a new plan.
  s.input.own_tasks.erase(s.input.own_tasks.begin());
  s.input.now_s = t0 + 6;
  auto third = explorer.Tick(s.team.mapper(0), s.input, planners);
  ASSERT_TRUE(third.ok()) << third.error();
  ASSERT_TRUE(explorer.goal());
  EXPECT_LT((*explorer.goal() - s.next).norm(), 1e-9);
  EXPECT_FALSE(third->kept);
  // Off: never kept.
  o.keep_plan_m = 0;
  Explorer fresh(o);
  for (int t = 7; t < 9; ++t) {
    s.input.now_s = t0 + t;
    auto plan = fresh.Tick(s.team.mapper(0), s.input, planners);
    ASSERT_TRUE(plan.ok()) << plan.error();
    EXPECT_FALSE(plan->kept);
  }
}

// The refiner's answer as a robot within its radius of an obstacle gets it, made here: the
// explorer hands escape_m to the refiner, takes a way out that leads on (and says so), and one
// that leads nowhere (a path to the way out and no further) is no plan: the global path's segment
// goes instead, as when the refiner could not help (suburban-M 101: a 5 cm path sent every tick,
// the robot standing on it for 121 s).
class EscapingPlanners final : public Planners {
 public:
  bool leads_nowhere = false;  ///< the path ends at the way out
  double escape_m_seen = -1;
  Result<mdvrp::Solution> Allocate(const mdvrp::Problem& p, const mdvrp::Options& o, const std::vector<std::string>& robots) override {
    return local_.Allocate(p, o, robots);
  }
  Result<loop_selector::Selection> SelectLoops(const LoopQuery& q) override { return local_.SelectLoops(q); }
  Result<refiner::RefineResult> Refine(const refiner::RefineProblem& p, const refiner::RefineOptions& o) override {
    escape_m_seen = o.escape_m;
    auto r = local_.Refine(p, o);
    if (!r) return r;
    const Eigen::Vector3d out = p.start + Eigen::Vector3d(0.05, 0, 0);
    r->escaped_m = 0.05;
    if (leads_nowhere) {
      r->path = {p.start, out};
    } else {
      r->path.insert(r->path.begin() + 1, out);
    }
    return r;
  }

 private:
  LocalPlanners local_;
};

TEST(Explorer, AWayOutThatLeadsNowhereIsNoPlan) {
  OnTheStraight s;
  ExploreOptions o;
  o.loop_aware = false;
  o.escape_m = 0.8;
  EscapingPlanners planners;
  Explorer on(o);
  auto plan = on.Tick(s.team.mapper(0), s.input, planners);
  ASSERT_TRUE(plan.ok()) << plan.error();
  EXPECT_DOUBLE_EQ(planners.escape_m_seen, 0.8);
  EXPECT_TRUE(plan->refined);
  EXPECT_DOUBLE_EQ(plan->escaped_m, 0.05);
  ASSERT_GE(plan->path.size(), 3u);
  planners.leads_nowhere = true;
  Explorer nowhere(o);
  auto fallback = nowhere.Tick(s.team.mapper(0), s.input, planners);
  ASSERT_TRUE(fallback.ok()) << fallback.error();
  EXPECT_FALSE(fallback->refined);
  EXPECT_EQ(fallback->escaped_m, 0.0);
  ASSERT_GE(fallback->path.size(), 2u);
  EXPECT_GT(Length(fallback->path), 1.0) << "the global path's segment toward the goal, not the 5 cm to the way out";
}

// A peer that stopped answering is no depot: at the next tick the task it last told the team,
// which went to it while it was there (it stood nearer), is on our route, and the watch records
// the tick that shared it out; heard again, the spell ends.
TEST(Explorer, AnAbsentPeersTasksGoToTheRestAtTheNextTick) {
  mapper::MapperConfig config;
  config.subgraph.horizon_m = 30;
  config.loop_closure = false;
  config.starts = {{"a", geometry::PlanarPose(-15, -15, 0)}, {"b", geometry::PlanarPose(-11, -15, 0)}};
  TeamRun team(RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 1), HeadingDriftRobot("b", {-11, -15, 0}, 1)}, config);
  team.legs[0] = {{{-8, -15}}};
  team.legs[1] = {{{12, -15}}};
  ASSERT_TRUE(team.Run(14).ok());
  const mapper::Mapper& a = team.mapper(0);
  ASSERT_TRUE(a.Tied("b"));
  const auto node_near = [&](const Eigen::Vector3d& p) {
    const int n = a.graph().NearestConnected(p, 1.5);
    EXPECT_GE(n, 0) << "no graph node near " << p.transpose();
    return n >= 0 ? a.graph().Position(n) : p;
  };
  // Our own task a few metres on; b's near where b stands, 20 m on (b's frame is its odometry's).
  const Eigen::Vector3d ours = node_near(a.CurrentPose().translation() + Eigen::Vector3d(3, 0, 0));
  const Eigen::Vector3d theirs = node_near(*a.LatestPose("b") * Eigen::Vector3d(-1, 0, 0));
  TickInput input;
  input.now_s = team.sim().time_s();
  frontier::Viewpoint v;
  v.position = ours;
  v.gain_m3 = 50;
  v.node = a.graph().Nearest(ours, 1.0);
  input.own_tasks.push_back(v);
  PeerReport report;
  report.tasks.push_back({a.FrameOf("b")->inverse() * theirs, 50.0, "b"});
  input.peers["b"] = report;
  ExploreOptions o;
  o.loop_aware = false;
  LocalPlanners planners;
  const auto on_route = [](const TickPlan& plan, const Eigen::Vector3d& p) {
    return std::any_of(plan.route.begin(), plan.route.end(), [&](const Eigen::Vector3d& q) { return (q - p).head<2>().norm() < 0.5; });
  };

  Explorer with_b(o);
  const auto present = with_b.Tick(a, input, planners);
  ASSERT_TRUE(present.ok()) << present.error();
  EXPECT_EQ(present->depots, (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(on_route(*present, ours));
  EXPECT_FALSE(on_route(*present, theirs)) << "b stands nearer its own task";

  AbsenceWatch watch;
  const double timeout_s = input.now_s - 0.4;
  watch.Tick(input.now_s - 1, {}, &*present);
  EXPECT_TRUE(watch.spells().empty());
  input.absent = {"b"};
  Explorer without_b(o);
  const auto absent = without_b.Tick(a, input, planners);
  ASSERT_TRUE(absent.ok()) << absent.error();
  EXPECT_EQ(absent->depots, (std::vector<std::string>{"a"}));
  EXPECT_TRUE(on_route(*absent, ours));
  EXPECT_TRUE(on_route(*absent, theirs)) << "b's task is ours now";
  watch.Tick(input.now_s, {{"b", AbsentPeer{timeout_s, std::vector<Eigen::Vector3d>{theirs}}}}, &*absent);
  ASSERT_EQ(watch.spells().at("b").size(), 1u);
  const Absence& spell = watch.spells().at("b")[0];
  EXPECT_DOUBLE_EQ(spell.timeout_s, timeout_s);
  EXPECT_DOUBLE_EQ(spell.detected_s, input.now_s);
  EXPECT_EQ(spell.tasks, 1u);
  ASSERT_TRUE(spell.shared_s.has_value());
  EXPECT_DOUBLE_EQ(*spell.shared_s, input.now_s);
  EXPECT_FALSE(spell.back_s.has_value());
  watch.Tick(input.now_s + 1, {}, &*present);
  ASSERT_TRUE(watch.spells().at("b")[0].back_s.has_value());
  EXPECT_DOUBLE_EQ(*watch.spells().at("b")[0].back_s, input.now_s + 1);
}

// The watch alone: a plan that still counts the peer as a depot, or that failed, or whose tasks
// lie elsewhere shares nothing; a second silence is a second spell.
TEST(AbsenceWatch, SharedOnlyWhenTheAllocationLeavesThePeerOutAndTakesItsTasks) {
  AbsenceWatch watch(2.0);
  TickPlan with_peer;
  with_peer.depots = {"a", "b"};
  with_peer.tasks = {{10, 0, 0}};
  TickPlan elsewhere;
  elsewhere.depots = {"a"};
  elsewhere.tasks = {{30, 0, 0}};
  TickPlan taken = elsewhere;
  taken.tasks.push_back({11.5, 0.5, 0});
  const std::map<std::string, AbsentPeer> silent = {{"b", AbsentPeer{19.5, std::vector<Eigen::Vector3d>{{10, 0, 0}}}}};
  watch.Tick(20, silent, &with_peer);
  watch.Tick(21, silent, nullptr);
  watch.Tick(22, silent, &elsewhere);
  ASSERT_EQ(watch.spells().at("b").size(), 1u);
  EXPECT_DOUBLE_EQ(watch.spells().at("b")[0].detected_s, 20);
  EXPECT_FALSE(watch.spells().at("b")[0].shared_s.has_value());
  watch.Tick(23, silent, &taken);
  EXPECT_DOUBLE_EQ(*watch.spells().at("b")[0].shared_s, 23);
  watch.Tick(24, silent, &taken);
  EXPECT_DOUBLE_EQ(*watch.spells().at("b")[0].shared_s, 23) << "the first tick that shared them";
  watch.Tick(25, {}, &taken);
  // Silent again, with nothing to share: left out is shared.
  watch.Tick(40, {{"b", AbsentPeer{39.2, std::vector<Eigen::Vector3d>{}}}}, &elsewhere);
  ASSERT_EQ(watch.spells().at("b").size(), 2u);
  EXPECT_DOUBLE_EQ(*watch.spells().at("b")[0].back_s, 25);
  EXPECT_DOUBLE_EQ(watch.spells().at("b")[1].timeout_s, 39.2);
  EXPECT_DOUBLE_EQ(*watch.spells().at("b")[1].shared_s, 40);
  // A peer not tied to our frame: its absence is counted, its tasks are never ours to share.
  watch.Tick(50, {{"c", AbsentPeer{49.0, std::nullopt}}}, &elsewhere);
  ASSERT_EQ(watch.spells().at("c").size(), 1u);
  EXPECT_FALSE(watch.spells().at("c")[0].shared_s.has_value());
}

}  // namespace
}  // namespace cairn::explore
