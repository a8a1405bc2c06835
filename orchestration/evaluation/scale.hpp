// Exploration at scale (cairn bench scale): every world type at one size over seeds, each seed a
// world of its own (world seed = seed) and its own drift, the team exploring from unknown starts
// until the coverage goal or the time limit. Per world and planner: how many seeds reached the
// goal, the time to it (a run that did not reach it counts the limit), the coverage at the end,
// the overlap share (overlap distance per metre driven), the largest share of ticks a robot spent
// without progress (idle, blocked or without a plan), and how many runs ended before the goal and
// the limit (the team believing there was nothing left, or stalled). Written as markdown, CSV, a
// CSV row per run, and per world an SVG of every run's coverage over time.
//
// The goals checked (issue 18, per world and planner): the coverage goal reached in at least
// min_reached_share of the seeds, and in every run an overlap share of at most max_overlap_share
// and no robot without progress for more than max_unproductive_share of its ticks.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::evaluation {

/// The generated world types the bench runs: urban, campus, industrial, suburban, open.
const std::vector<std::string>& ScaleWorlds();

struct ScaleOptions {
  std::vector<std::string> worlds = ScaleWorlds();
  char size = 'M';
  int robots = 3;
  std::vector<std::string> planners = {"mdvrp+loop"};
  int seeds = 10;
  std::uint64_t first_seed = 101;  ///< seeds first_seed .. first_seed + seeds - 1 (1-30 were used to tune on S)
  double limit_s = 900;
  double coverage_goal = 0.9;
  bool known_starts = false;
  double min_reached_share = 0.9;
  double max_overlap_share = 0.3;
  double max_unproductive_share = 0.05;
  int jobs = 2;
  std::string out_dir = "results/scale";
  std::function<void(const std::string&)> progress;
};

struct ScaleReport {
  std::string markdown;
  std::vector<std::string> files;
  bool goals_met = false;  ///< every world and planner met every goal
  double seconds = 0;      ///< wall time
};

/// Errors name a bad option, a trial that failed or a file that could not be written.
Result<ScaleReport> RunScale(const ScaleOptions& options);

}  // namespace cairn::evaluation
