// Closed-loop exploration in one process (TeamRun + Explorer over the cores): the team explores
// more than robots that stand still, the loop-aware variant plans loop waypoints and the plain
// one none, and the same spec gives the same run.
#include "exploration_trial.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace cairn::evaluation {
namespace {

TrialSpec Short(const std::string& planner, double seconds = 25) {
  TrialSpec s;
  s.planner = planner;
  s.limit_s = seconds;
  return s;
}

TEST(Exploration, TheTeamExploresAndTheSameSpecRepeats) {
  // Long enough for the loops of the start (all robots together) to leave the cooldown gate; the
  // selector as published (no floor on the gain, any detour), so that loop waypoints come in 60 s
  // (in 45 s none came once the frontiers counted ground seen only from afar as unexplored).
  TrialSpec spec = Short("mdvrp+loop", 60);
  spec.min_loop_utility = 0;
  spec.max_loop_detour_m = 0;
  TrialSpec traced = spec;  // the grid's reads over the run, tick by tick (no pictures)
  traced.trace_dir = ::testing::TempDir() + "/cairn_explores_trace";
  std::filesystem::remove_all(traced.trace_dir);
  traced.trace_every = 0;
  auto a = RunTrial(traced);
  ASSERT_TRUE(a.ok()) << a.error();
  auto b = RunTrial(spec);
  ASSERT_TRUE(b.ok()) << b.error();
  EXPECT_EQ(a->planning_errors, 0u) << a->last_planning_error;
  EXPECT_GT(a->plans, 30u);
  EXPECT_GT(a->loop_waypoints, 0u);
  // Standing still at the start, the three LiDARs see about 12 % of urban-S; driving, the team
  // covers more (and every robot drives).
  EXPECT_GT(a->coverage, 0.2);
  for (double d : a->distance_m) EXPECT_GT(d, 5.0);
  // Goal claims: robots seldom head for one place (this run: 4 robot-pair ticks of 180; 3 before
  // the refiner joined waypoints to the graph where an edge leads on, and before the allocation
  // counted the turn toward a first task 1 with the claims and 3 without: a bound on the seldom,
  // not a test of the claims).
  EXPECT_LE(a->shared_goals, 4u);
  // Every tick of every robot is accounted for: a path (driving, backing out, or its vehicle
  // blocked), an idle reason, or an error.
  ASSERT_EQ(a->states.size(), 3u);
  std::size_t ticks = 0, idle = 0;
  for (const auto& per_robot : a->states) {
    for (const auto& [state, n] : per_robot) ticks += n;
  }
  for (const auto& [reason, n] : a->idle) idle += n;
  EXPECT_EQ(ticks, a->plans + idle + a->planning_errors);
  // The graph covers most of what the LiDARs saw, and the seen share is the coverage.
  EXPECT_DOUBLE_EQ(a->graph.seen_share, a->coverage);
  EXPECT_GT(a->graph.graph_of_seen, 0.6);
  // The first robot's estimate of the team's keyframes holds together under one alignment
  // (every robot tied: known starts), and in that frame few graph nodes lie where no vehicle can
  // (51 of 999 in this run).
  EXPECT_LT(a->team_frame.rmse_m, 0.3);
  EXPECT_EQ(a->team_frame.by_robot.size(), 3u);
  std::size_t nodes = 0, misplaced = 0;
  for (const auto& [robot, counts] : a->graph.by_robot) {
    nodes += counts.first;
    misplaced += counts.second;
  }
  EXPECT_LT(static_cast<double>(misplaced), 0.08 * static_cast<double>(nodes)) << misplaced << " of " << nodes;
  // The first robot's traversability grid reads the flat ground it saw as ground, near and far
  // (this run: 90-97 % in the bands to 15 m at its end; urban-M reads only 61-72 % of it 10-25 m
  // away, see docs/exploration.md). From 15 m on the share read blocked swings from tick to tick
  // of one run: 15-25 m, 4-16 % over the last 20 ticks (the trace's grid0.free_blocked), and the
  // last tick's figure is whichever it fell on; beyond 25 m the box holds a few hundred cells seen
  // at a glance and it swings between 1 and 100 %: not a figure to hold a run to. So the run's
  // mean for 15-25 m (this run: 10.4 % with the ground laid between the rings, on by default since
  // 2026-12-22; 7.4 % without it: laid ground reads more far ground as a step, the price of the
  // coverage it gives; the bound was 10 % before).
  for (std::size_t band = 0; band < 3; ++band) EXPECT_GT(a->grid.FreeRead(band), 0.85) << "band " << band;
  {
    std::ifstream lines(traced.trace_dir + "/ticks.jsonl");
    double blocked = 0;
    std::size_t n = 0;
    for (std::string line; std::getline(lines, line);) {
      const auto j = nlohmann::json::parse(line);
      if (j.at("grid0").is_null() || j.at("grid0").at("free_blocked").at(3).is_null()) continue;
      blocked += j.at("grid0").at("free_blocked").at(3).get<double>();
      ++n;
    }
    ASSERT_GT(n, 40u);
    EXPECT_LT(blocked / static_cast<double>(n), 0.12) << "flat ground 15-25 m away read blocked, mean over " << n << " ticks";
  }
  // Robots tell the team the places they found spent, and hear each other's (this run: 58).
  EXPECT_GT(a->spent_heard, 0u);
  // Goals end, each with its reason, and some by being reached.
  std::size_t drops = 0;
  for (const auto& [why, n] : a->goal_drops) drops += n;
  EXPECT_GT(drops, 0u);
  EXPECT_GT(a->goal_drops["reached"], 0u);
  // Lockstep in one process: the same plans, the same paths.
  EXPECT_EQ(a->distance_m, b->distance_m);
  EXPECT_EQ(a->coverage, b->coverage);
  EXPECT_EQ(a->loop_waypoints, b->loop_waypoints);
}

TEST(Exploration, TheTraceWritesItsFilesAndCharts) {
  TrialSpec s = Short("mdvrp", 12);
  s.trace_dir = ::testing::TempDir() + "/cairn_trace_test";
  std::filesystem::remove_all(s.trace_dir);
  s.trace_every = 5;
  auto r = RunTrial(s);
  ASSERT_TRUE(r.ok()) << r.error();
  std::ifstream lines(s.trace_dir + "/ticks.jsonl");
  std::size_t n = 0, with_grid = 0;
  for (std::string line; std::getline(lines, line);) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j.at("robots").size(), 3u);
    // The first robot's grid per distance band, once it has one; its team's keyframe tilt.
    if (!j.at("grid0").is_null()) {
      ++with_grid;
      for (const char* key : {"free_blocked", "seen_unknown", "ground_mean_m", "ground_off"}) EXPECT_EQ(j.at("grid0").at(key).size(), GridAccuracy::kBandsM.size() + 1) << key;
    }
    EXPECT_TRUE(j.at("tilt0_deg").is_object());
    ++n;
  }
  EXPECT_GE(n, 10u);
  EXPECT_GE(with_grid, n - 2);
  EXPECT_TRUE(std::filesystem::exists(s.trace_dir + "/tick_00005.png"));
  EXPECT_TRUE(std::filesystem::exists(s.trace_dir + "/grid_00005.png"));
  EXPECT_TRUE(std::filesystem::exists(s.trace_dir + "/states.svg"));
  std::ifstream svg(s.trace_dir + "/graph.svg");
  const std::string chart((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
  EXPECT_NE(chart.find("grid: flat ground 10-25 m away read as ground"), std::string::npos);
  EXPECT_FALSE(std::isnan(r->spent_task_share));
}

TEST(Exploration, WithoutLoopSelectionNoLoopWaypoints) {
  auto r = RunTrial(Short("mdvrp"));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->loop_waypoints, 0u);
  EXPECT_GT(r->plans, 30u);
}

TEST(Exploration, TheRadiosDelayAndQueueingAreReported) {
  TrialSpec s = Short("mdvrp", 15);
  s.delay_s = 1.0;
  s.bandwidth_mbps = 0.05;  // 6.25 KB/s per link: the start's descriptors and clouds queue
  auto slow = RunTrial(s);
  ASSERT_TRUE(slow.ok()) << slow.error();
  EXPECT_GE(slow->radio_delay_mean_s, 1.0);
  EXPECT_GT(slow->radio_delay_max_s, 2.0) << "nothing waited a second for bandwidth";
  auto ideal = RunTrial(Short("mdvrp", 15));
  ASSERT_TRUE(ideal.ok()) << ideal.error();
  EXPECT_EQ(ideal->radio_delay_max_s, 0.0);
}

TEST(Exploration, ARobotOnAPathThatStandsFiveSecondsMakesNoProgress) {
  ProgressWindow w;
  // Turning on the spot toward a new goal (3 s) and driving off: progress.
  for (int t = 0; t <= 3; ++t) EXPECT_EQ(w.Judge(t, {0, 0}, "driving"), "driving") << t;
  for (int t = 4; t <= 8; ++t) EXPECT_EQ(w.Judge(t, {0.9 * (t - 3), 0}, "driving"), "driving") << t;
  // Dithering within 0.3 m of where it came at 8 s, on a path (backing out): from 13 s on, none.
  for (int t = 9; t <= 12; ++t) EXPECT_EQ(w.Judge(t, {4.5 + 0.3 * (t % 2), 0}, "backtracking"), "backtracking") << t;
  for (int t = 13; t <= 16; ++t) EXPECT_EQ(w.Judge(t, {4.5 + 0.3 * (t % 2), 0}, "backtracking"), "no progress (backtracking)") << t;
  // An idle tick is what it says, and the window starts again after it.
  EXPECT_EQ(w.Judge(17, {4.5, 0}, "no task left"), "no task left");
  for (int t = 18; t <= 22; ++t) EXPECT_EQ(w.Judge(t, {4.5, 0}, "driving"), "driving") << t;
  EXPECT_EQ(w.Judge(23, {4.5, 0}, "driving"), "no progress (driving)");
  EXPECT_FALSE(Productive("no progress (driving)"));
}

TEST(Exploration, BadSpecsAreRefusedByName) {
  TrialSpec s = Short("greedy");
  auto r = RunTrial(s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("planner 'greedy'"), std::string::npos) << r.error();
  s = Short("mtsp");
  s.localization = "gps";
  r = RunTrial(s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("localization 'gps'"), std::string::npos) << r.error();
  s = Short("mtsp");
  s.world = "moon";
  EXPECT_FALSE(RunTrial(s).ok());
}

}  // namespace
}  // namespace cairn::evaluation
