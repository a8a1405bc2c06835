#include "scale.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>

#include "cairn/sim/worldgen.hpp"
#include "exploration_trial.hpp"
#include "report/svg_plot.hpp"
#include "table.hpp"

namespace cairn::evaluation {
const std::vector<std::string>& ScaleWorlds() {
  static const std::vector<std::string> w = [] {
    std::vector<std::string> names;
    for (const auto& info : sim::WorldCatalog()) {
      if (info.generated) names.emplace_back(info.name);
    }
    return names;
  }();
  return w;
}

namespace {

std::string Validate(const ScaleOptions& o) {
  if (o.worlds.empty()) return "no world";
  for (const auto& w : o.worlds) {
    if (std::find(ScaleWorlds().begin(), ScaleWorlds().end(), w) == ScaleWorlds().end()) {
      std::string names;
      for (const auto& n : ScaleWorlds()) names += (names.empty() ? "" : ", ") + n;
      return "world '" + w + "' is not one of " + names;
    }
  }
  if (o.size != 'S' && o.size != 'M' && o.size != 'L') return std::string("size '") + o.size + "' is not S, M or L";
  if (o.planners.empty()) return "no planner";
  for (const auto& p : o.planners) {
    if (std::find(PlannerVariants().begin(), PlannerVariants().end(), p) == PlannerVariants().end()) return "planner '" + p + "' is not mtsp, mtsp+loop, mdvrp or mdvrp+loop";
  }
  if (o.seeds < 1) return "seeds must be at least 1";
  if (o.robots < 1 || o.robots > 16) return "robots must be 1 to 16";
  if (!(o.limit_s > 0)) return "the time limit must be positive";
  if (!(o.coverage_goal > 0 && o.coverage_goal <= 1)) return "the coverage goal must be in (0, 1]";
  return "";
}

double OverlapShare(const TrialResult& t) { return t.total_distance_m > 0 ? t.overlap_m / t.total_distance_m : 0.0; }

// The ticks by state of the robot with the largest share without progress (null: no robot).
const std::map<std::string, std::size_t>* WorstRobot(const TrialResult& t) {
  const std::map<std::string, std::size_t>* worst = nullptr;
  double share = -1;
  for (const auto& states : t.states) {
    if (const double s = UnproductiveShare(states); s > share) share = s, worst = &states;
  }
  return worst;
}

double WorstUnproductive(const TrialResult& t) {
  const auto* worst = WorstRobot(t);
  return worst ? UnproductiveShare(*worst) : 0.0;
}

// The state that cost the worst robot most ticks without progress ("" when it had none).
std::string WorstReason(const TrialResult& t) {
  const auto* worst = WorstRobot(t);
  if (!worst) return "";
  std::string reason;
  std::size_t most = 0;
  for (const auto& [state, n] : *worst) {
    if (!Productive(state) && n > most) {
      most = n;
      reason = state;
    }
  }
  return reason;
}

Result<void> Write(const std::string& path, const std::string& text, std::vector<std::string>& files) {
  if (auto ok = WriteText(path, text); !ok) return ok;
  files.push_back(path);
  return Ok();
}

}  // namespace

Result<ScaleReport> RunScale(const ScaleOptions& o) {
  if (const std::string bad = Validate(o); !bad.empty()) return Error{"scale: " + bad};
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<TrialSpec> specs;
  for (const auto& world : o.worlds) {
    for (const auto& planner : o.planners) {
      for (int k = 0; k < o.seeds; ++k) {
        TrialSpec t;
        t.world = world;
        t.size = o.size;
        t.robots = o.robots;
        t.planner = planner;
        t.seed = t.world_seed = o.first_seed + static_cast<std::uint64_t>(k);
        t.limit_s = o.limit_s;
        t.coverage_goal = o.coverage_goal;
        t.known_starts = o.known_starts;
        specs.push_back(t);
      }
    }
  }
  if (o.progress) o.progress(std::to_string(specs.size()) + " trials on " + std::to_string(o.jobs) + " threads");
  auto results = RunTrials(specs, o.jobs, o.progress);
  if (!results) return Error{"scale: " + results.error()};

  Table summary, trials;
  summary.header = {"world", "planner", "reached", "time to goal [s]", "coverage [%]", "min coverage [%]", "overlap share [%]", "max overlap share [%]",
                    "worst robot without progress [%]", "ended before the goal", "goals met"};
  trials.header = {"world", "planner", "seed", "finished", "sim time [s]", "time to goal [s]", "coverage [%]", "distance [m]", "overlap share [%]",
                   "worst robot without progress [%]", "its main reason", "ATE [m]"};
  ScaleReport report;
  report.goals_met = true;
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (ec) return Error{"scale: cannot create " + o.out_dir + ": " + ec.message()};
  std::size_t next = 0;
  for (const auto& world : o.worlds) {
    std::vector<report::Series> curves;
    for (const auto& planner : o.planners) {
      std::vector<double> time, coverage, overlap, unproductive;
      int reached = 0, gave_up = 0;
      bool every_run_ok = true;
      for (int k = 0; k < o.seeds; ++k, ++next) {
        const TrialResult& t = (*results)[next];
        reached += t.exploration_s ? 1 : 0;
        gave_up += !t.exploration_s && t.finished != "time limit" ? 1 : 0;
        time.push_back(t.exploration_s ? *t.exploration_s : o.limit_s);
        coverage.push_back(100 * t.coverage);
        overlap.push_back(100 * OverlapShare(t));
        unproductive.push_back(100 * WorstUnproductive(t));
        every_run_ok = every_run_ok && OverlapShare(t) <= o.max_overlap_share && WorstUnproductive(t) <= o.max_unproductive_share;
        trials.rows.push_back({world, planner, std::to_string(t.spec.seed), t.finished, F(t.sim_s, 1), t.exploration_s ? F(*t.exploration_s, 1) : "", F(100 * t.coverage, 1),
                               F(t.total_distance_m, 1), F(overlap.back(), 1), F(unproductive.back(), 1), WorstReason(t), F(Mean(t.ate_m), 3)});
        report::Series curve{planner + " seed " + std::to_string(t.spec.seed), {}};
        for (const auto& [s, c] : t.coverage_curve) curve.points.emplace_back(s, 100 * c);
        curves.push_back(std::move(curve));
      }
      const bool met = reached >= static_cast<int>(std::ceil(o.min_reached_share * o.seeds - 1e-9)) && every_run_ok;
      report.goals_met = report.goals_met && met;
      const auto pm = [](const std::vector<double>& v, int d) { return F(Mean(v), d) + " +- " + F(Std(v), d); };
      summary.rows.push_back({world, planner, std::to_string(reached) + "/" + std::to_string(o.seeds), pm(time, 0), pm(coverage, 1),
                              F(*std::min_element(coverage.begin(), coverage.end()), 1), pm(overlap, 1), F(*std::max_element(overlap.begin(), overlap.end()), 1),
                              F(*std::max_element(unproductive.begin(), unproductive.end()), 1), std::to_string(gave_up), met ? "yes" : "no"});
    }
    report::ChartOptions co;
    co.title = world + "-" + std::string(1, o.size) + ", " + std::to_string(o.robots) + " robots: coverage per run";
    co.x_label = "sim time [s]";
    co.y_label = "% of the explorable area";
    co.width = 900;
    co.height = 500;
    if (auto ok = Write(o.out_dir + "/coverage_" + world + ".svg", report::LineChart(curves, co), report.files); !ok) return Error{"scale: " + ok.error()};
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string starts = o.known_starts ? "known starts" : "unknown starts";
  report.markdown = "### Exploration at scale: size " + std::string(1, o.size) + ", " + std::to_string(o.robots) + " robots, " + starts + ", seeds " +
                    std::to_string(o.first_seed) + "-" + std::to_string(o.first_seed + static_cast<std::uint64_t>(o.seeds) - 1) + "\n\n" + summary.Markdown() +
                    "\nGoal: " + F(100 * o.coverage_goal, 0) + " % of the explorable area within " + F(o.limit_s, 0) + " s of sim time in at least " +
                    F(100 * o.min_reached_share, 0) + " % of the seeds; in every run an overlap share of at most " + F(100 * o.max_overlap_share, 0) +
                    " % and no robot without progress for more than " + F(100 * o.max_unproductive_share, 0) +
                    " % of its ticks. Time to goal: a run that did not reach it counts the limit. Overlap share: overlap distance per metre driven.\n\n_Produced in " +
                    F(report.seconds, 0) + " s._\n";
  for (const auto& [name, text] : {std::pair{std::string("/scale.md"), report.markdown}, std::pair{std::string("/scale.csv"), summary.Csv()},
                                   std::pair{std::string("/scale_trials.csv"), trials.Csv()}}) {
    if (auto ok = Write(o.out_dir + name, text, report.files); !ok) return Error{"scale: " + ok.error()};
  }
  return report;
}

}  // namespace cairn::evaluation
