#include "paper.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "exploration_trial.hpp"
#include "table.hpp"
#include "report/svg_plot.hpp"

namespace cairn::evaluation {
namespace {

namespace fs = std::filesystem;

double MeanAte(const TrialResult& r) { return Mean(r.ate_m); }
double MeanOdomAte(const TrialResult& r) { return Mean(r.ate_odom_m); }

Result<std::vector<TrialResult>> RunAll(const std::vector<TrialSpec>& specs, const PaperOptions& o) { return RunTrials(specs, o.jobs, o.progress); }

TrialSpec Base(const PaperOptions& o) {
  TrialSpec s;
  s.limit_s = o.quick ? 40 : 300;
  s.coverage_goal = o.quick ? 0.3 : 0.7;
  s.drift_scale = o.drift_scale;
  return s;
}

// A trial that drives to its time limit (no coverage goal): the same drive for every variant.
TrialSpec Drive(const PaperOptions& o, double quick_s, double full_s) {
  TrialSpec s = Base(o);
  s.coverage_goal = 1.0;
  s.limit_s = o.quick ? quick_s : full_s;
  return s;
}

struct Built {
  std::string title, notes;
  Table table;
  Table trials;  ///< one row per trial (tableN_trials.csv), where the table aggregates
  std::vector<std::string> categories;
  std::vector<report::BarSeries> bars;
  std::string y_label;
};

Result<Built> Table2(const PaperOptions& o) {
  Built b;
  b.title = "Table II: ATE [m] per localization variant across worlds (mean over robots; planner mdvrp+loop)";
  const std::vector<std::string> worlds = o.quick ? std::vector<std::string>{"urban", "open"} : std::vector<std::string>{"urban", "open", "industrial", "suburban"};
  const std::vector<std::string> locs = {"ours", "ours-scpp", "dense"};
  std::vector<TrialSpec> specs;
  for (const auto& w : worlds) {
    for (const auto& l : locs) {
      TrialSpec s = Drive(o, 40, 180);
      s.world = w;
      s.localization = l;
      specs.push_back(s);
    }
  }
  auto r = RunAll(specs, o);
  if (!r) return Error{r.error()};
  b.table.header = {"world", "odom", "ours (SGA)", "ours-scpp", "dense"};
  b.categories = worlds;
  b.bars = {{"odom", {}}, {"ours", {}}, {"ours-scpp", {}}, {"dense", {}}};
  for (std::size_t w = 0; w < worlds.size(); ++w) {
    std::vector<std::string> row = {worlds[w]};
    const auto& first = (*r)[w * locs.size()];
    row.push_back(F(MeanOdomAte(first), 3));
    b.bars[0].values.push_back(MeanOdomAte(first));
    for (std::size_t l = 0; l < locs.size(); ++l) {
      const double a = MeanAte((*r)[w * locs.size() + l]);
      row.push_back(F(a, 3));
      b.bars[l + 1].values.push_back(a);
    }
    b.table.rows.push_back(row);
  }
  b.y_label = "ATE [m]";
  b.notes = "odom: the raw odometry of the SGA runs (stands in for standalone Fast-LIO2). Paper (real data): ours 0.12-0.46 m, standalone LIO drifts metres.";
  return b;
}

Result<Built> Impairment(const PaperOptions& o, bool delay) {
  Built b;
  b.title = delay ? "Table III: ATE, loops and traffic under radio delay (one-way)" : "Table IV: ATE, loops and traffic under bandwidth caps (per link)";
  const std::vector<double> values = delay ? (o.quick ? std::vector<double>{0, 2} : std::vector<double>{0, 0.5, 1, 2, 5})
                                           : (o.quick ? std::vector<double>{0, 0.6} : std::vector<double>{0, 2.5, 1.2, 0.6, 0.2, 0.1});
  std::vector<TrialSpec> specs;
  for (double v : values) {
    TrialSpec s = Drive(o, 40, 180);
    s.radio = true;  // the ideal row too: every row delivers in the relay's order, only the impairment differs
    (delay ? s.delay_s : s.bandwidth_mbps) = v;
    specs.push_back(s);
  }
  auto r = RunAll(specs, o);
  if (!r) return Error{r.error()};
  b.table.header = {delay ? "delay [s]" : "bandwidth [Mbps]", "ATE mean [m]", "ATE max [m]", "inter-robot loops", "traffic [MB]", "message delay mean [s]",
                    "message delay max [s]", "coverage [%]"};
  b.bars = {{"ATE mean [m]", {}}};
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto& t = (*r)[i];
    double worst = 0;
    for (double a : t.ate_m) worst = std::max(worst, std::isfinite(a) ? a : 0.0);
    b.table.rows.push_back({values[i] == 0 ? (delay ? "0" : "unlimited") : F(values[i], 1), F(MeanAte(t), 3), F(worst, 3), std::to_string(t.loops_inter),
                            F(t.traffic_total_bytes / 1e6, 2), F(t.radio_delay_mean_s, 3), F(t.radio_delay_max_s, 3), F(100 * t.coverage, 1)});
    b.categories.push_back(values[i] == 0 ? (delay ? "0 s" : "unlimited") : F(values[i], 1));
    b.bars[0].values.push_back(MeanAte(t));
  }
  b.y_label = "ATE [m]";
  b.notes = delay ? "Paper: ATE stays within a few cm up to 5 s delay." : "Paper: 2.5 / 1.2 / 0.6 Mbps keep the ATE (the sparse messages fit). 0.2 and 0.1 Mbps lie below the paper's range: where the "
                           "caps begin to bind, the message delay (queueing for bandwidth included) says how much.";
  return b;
}

Result<Built> Table5(const PaperOptions& o) {
  Built b;
  b.title = "Table V: scaling with the team size (per robot means)";
  const std::vector<int> sizes = o.quick ? std::vector<int>{3, 6} : std::vector<int>{3, 4, 5, 6};
  std::vector<TrialSpec> specs;
  for (int n : sizes) {
    TrialSpec s = Drive(o, 30, 120);
    s.robots = n;
    specs.push_back(s);
  }
  auto r = RunAll(specs, o);
  if (!r) return Error{r.error()};
  b.table.header = {"robots", "odometry [KB]", "descriptors [KB]", "clouds [KB]", "topological map [KB]", "other [KB]", "total [MB]", "keyframe (descriptor, map) [ms]",
                    "last PGO [ms]", "allocate [ms]", "refine [ms]"};
  b.bars = {{"traffic per robot [MB]", {}}};
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    const auto& t = (*r)[i];
    const double per_robot = 1.0 / sizes[i];  // what one robot receives, on average
    auto kb = [&](const std::string& c) { return t.traffic_bytes.count(c) ? per_robot * t.traffic_bytes.at(c) / 1e3 : 0.0; };
    const double other = kb("loop_closure") + kb("cloud_request") + kb("subgraph_request") + kb("task_viewpoints");
    b.table.rows.push_back({std::to_string(sizes[i]), F(kb("keyframe_odom"), 0), F(kb("descriptor"), 0), F(kb("cloud_reply"), 0), F(kb("subgraph_delta"), 0), F(other, 0),
                            F(per_robot * t.traffic_total_bytes / 1e6, 2), F(t.keyframe_ms_mean, 1), F(t.solve_ms_last, 1), F(t.allocate_ms, 2), F(t.refine_ms, 2)});
    b.categories.push_back(std::to_string(sizes[i]) + " robots");
    b.bars[0].values.push_back(per_robot * t.traffic_total_bytes / 1e6);
  }
  b.y_label = "MB per robot";
  b.notes = "Traffic is delivered payload (a broadcast counts once per receiver) divided by the team size: what one robot receives. Times are wall time on this "
            "machine, one trial per core.";
  return b;
}

Result<Built> Table6(const PaperOptions& o) {
  Built b;
  b.title = "Table VI: planning ablation (mean +- std over seeds)";
  const int seeds = o.seeds > 0 ? o.seeds : (o.quick ? 2 : 10);
  const auto& planners = PlannerVariants();
  std::vector<TrialSpec> specs;
  for (const auto& p : planners) {
    for (int s = 1; s <= seeds; ++s) {
      TrialSpec t = Base(o);
      t.planner = p;
      t.seed = static_cast<std::uint64_t>(s);
      t.world_seed = static_cast<std::uint64_t>(s);
      specs.push_back(t);
    }
  }
  auto r = RunAll(specs, o);
  if (!r) return Error{r.error()};
  b.table.header = {"planner", "exploration time [s]", "reached", "coverage [%]", "distance [m]", "loop closures", "overlap [m]", "overlap share [%]", "path balance", "ATE [m]"};
  b.trials.header = {"planner", "seed", "finished", "sim time [s]", "exploration time [s]", "coverage [%]", "distance [m]", "loop closures", "overlap [m]", "path balance", "ATE [m]"};
  std::map<std::string, std::map<std::string, double>> means;
  b.bars = {{"exploration time [s]", {}}, {"distance [m]", {}}, {"overlap [m]", {}}};
  for (std::size_t p = 0; p < planners.size(); ++p) {
    std::vector<double> time, coverage, dist, loops, overlap, share, balance, ate;
    int reached = 0;
    for (int s = 0; s < seeds; ++s) {
      const auto& t = (*r)[p * static_cast<std::size_t>(seeds) + static_cast<std::size_t>(s)];
      reached += t.exploration_s ? 1 : 0;
      // Not reached: censored at the limit, also where the team ended earlier with nothing it could
      // reach (its sim time would count a failure as fast).
      time.push_back(t.exploration_s ? *t.exploration_s : t.spec.limit_s);
      b.trials.rows.push_back({planners[p], std::to_string(t.spec.seed), t.finished, F(t.sim_s, 1), t.exploration_s ? F(*t.exploration_s, 1) : "", F(100 * t.coverage, 1),
                               F(t.total_distance_m, 1), std::to_string(t.loops_inter), F(t.overlap_m, 1), F(t.balance, 3), F(MeanAte(t), 3)});
      coverage.push_back(100 * t.coverage);
      dist.push_back(t.total_distance_m);
      loops.push_back(static_cast<double>(t.loops_inter));
      overlap.push_back(t.overlap_m);
      share.push_back(t.total_distance_m > 0 ? 100 * t.overlap_m / t.total_distance_m : 0.0);
      balance.push_back(t.balance);
      ate.push_back(MeanAte(t));
    }
    auto pm = [&](const std::vector<double>& v, int d) { return F(Mean(v), d) + " +- " + F(Std(v), d); };
    b.table.rows.push_back({planners[p], pm(time, 1), std::to_string(reached) + "/" + std::to_string(seeds), pm(coverage, 1), pm(dist, 1), pm(loops, 1), pm(overlap, 1),
                            pm(share, 1), pm(balance, 3), pm(ate, 3)});
    means[planners[p]] = {{"time", Mean(time)}, {"coverage", Mean(coverage)}, {"distance", Mean(dist)}, {"overlap", Mean(overlap)}, {"share", Mean(share)}};
    b.categories.push_back(planners[p]);
    b.bars[0].values.push_back(Mean(time));
    b.bars[1].values.push_back(Mean(dist));
    b.bars[2].values.push_back(Mean(overlap));
  }
  auto gain = [&](const char* k) { return 100.0 * (means["mdvrp+loop"][k] - means["mtsp"][k]) / means["mtsp"][k]; };
  b.notes = "Coverage goal " + F(100 * Base(o).coverage_goal, 0) + " % of the explorable area, limit " + F(Base(o).limit_s, 0) +
            " s (a run that does not reach it counts the limit). mdvrp+loop vs mtsp: time " + F(gain("time"), 1) + " %, distance " + F(gain("distance"), 1) +
            " %, overlap " + F(gain("overlap"), 1) + " %, overlap share " + F(gain("share"), 1) + " %, coverage " + F(gain("coverage"), 1) +
            " %. Paper: -15.4 % time, -14.3 % distance, over 50 % less overlap. Overlap share: overlap per metre driven.";
  b.y_label = "s / m";
  return b;
}

Result<Built> Table7(const PaperOptions& o) {
  Built b;
  b.title = "Tables VII-VIII: exploration x localization (exploration time [s] / ATE [m])";
  const std::vector<std::string> planners = o.quick ? std::vector<std::string>{"mtsp", "mdvrp+loop"} : PlannerVariants();
  const std::vector<std::string> locs = o.quick ? std::vector<std::string>{"ours", "ours-scpp"} : std::vector<std::string>{"odom", "ours-scpp", "ours"};
  std::vector<TrialSpec> specs;
  for (const auto& p : planners) {
    for (const auto& l : locs) {
      TrialSpec t = Base(o);
      t.planner = p;
      t.localization = l;
      specs.push_back(t);
    }
  }
  auto r = RunAll(specs, o);
  if (!r) return Error{r.error()};
  b.table.header = {"planner"};
  for (const auto& l : locs) b.table.header.push_back(l + " time / ATE");
  b.categories = planners;
  for (const auto& l : locs) b.bars.push_back({l, {}});
  for (std::size_t p = 0; p < planners.size(); ++p) {
    std::vector<std::string> row = {planners[p]};
    for (std::size_t l = 0; l < locs.size(); ++l) {
      const auto& t = (*r)[p * locs.size() + l];
      const double time = t.exploration_s ? *t.exploration_s : t.sim_s;
      row.push_back(F(time, 0) + (t.exploration_s ? "" : "*") + " / " + F(MeanAte(t), 3));
      b.bars[l].values.push_back(time);
    }
    b.table.rows.push_back(row);
  }
  b.notes = "* the coverage goal was not reached within the limit.";
  b.y_label = "exploration time [s]";
  return b;
}

Result<Built> Table9(const PaperOptions& o) {
  Built b;
  b.title = "Table IX: inter-robot traffic by type, ours against dense sharing (DCL-SLAM style)";
  std::vector<TrialSpec> specs;
  for (const char* l : {"ours", "dense"}) {
    TrialSpec t = Drive(o, 30, 180);
    t.localization = l;
    specs.push_back(t);
  }
  auto r = RunAll(specs, o);
  if (!r) return Error{r.error()};
  std::map<std::string, std::pair<double, double>> by;
  for (const auto& [c, v] : (*r)[0].traffic_bytes) by[c].first = v;
  for (const auto& [c, v] : (*r)[1].traffic_bytes) by[c].second = v;
  b.table.header = {"message type", "ours [MB]", "dense [MB]"};
  b.bars = {{"ours", {}}, {"dense", {}}};
  for (const auto& [c, v] : by) {
    b.table.rows.push_back({c, F(v.first / 1e6, 3), F(v.second / 1e6, 3)});
    b.categories.push_back(c);
    b.bars[0].values.push_back(v.first / 1e6);
    b.bars[1].values.push_back(v.second / 1e6);
  }
  const double ours = (*r)[0].traffic_total_bytes, dense = (*r)[1].traffic_total_bytes;
  b.table.rows.push_back({"total", F(ours / 1e6, 2), F(dense / 1e6, 2)});
  b.notes = "Same mission (" + F((*r)[0].sim_s, 0) + " s, 3 robots): dense sends " + F(dense / std::max(1.0, ours), 1) +
            "x the bytes. Paper: 51.98 MB against 249.95 MB (4.8x).";
  b.y_label = "MB";
  return b;
}

}  // namespace

const std::vector<int>& PaperTableNumbers() {
  static const std::vector<int> n = {2, 3, 4, 5, 6, 7, 9};
  return n;
}

Result<PaperTable> RunPaperTable(int number, const PaperOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  Result<Built> b = Error{"table " + std::to_string(number) + ": no such table (have 2, 3, 4, 5, 6, 7, 9; table 1 is `cairn bench recall`)"};
  switch (number) {
    case 2: b = Table2(o); break;
    case 3: b = Impairment(o, true); break;
    case 4: b = Impairment(o, false); break;
    case 5: b = Table5(o); break;
    case 6: b = Table6(o); break;
    case 7:
    case 8: b = Table7(o); break;
    case 9: b = Table9(o); break;
    default: break;
  }
  if (!b) return Error{b.error()};
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) return Error{"cannot create " + o.out_dir + ": " + ec.message()};
  PaperTable t;
  t.number = number;
  t.title = b->title;
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.markdown = "### " + b->title + "\n\n" + b->table.Markdown() + "\n" + b->notes + "\n\n_Produced in " + F(t.seconds, 0) + " s" + (o.quick ? " (quick)" : "") +
               (o.drift_scale != 1.0 ? ", odometry drift " + F(o.drift_scale, 1) + "x the default" : "") + "._\n";
  const std::string stem = o.out_dir + "/table" + std::to_string(number);
  for (const auto& [path, text] : {std::pair{stem + ".md", t.markdown}, std::pair{stem + ".csv", b->table.Csv()},
                                   std::pair{stem + ".svg", report::BarChart(b->categories, b->bars, {b->title, "", b->y_label})}}) {
    if (auto ok = WriteText(path, text); !ok) return Error{ok.error()};
    t.files.push_back(path);
  }
  if (!b->trials.header.empty()) {
    const std::string path = stem + "_trials.csv";
    if (auto ok = WriteText(path, b->trials.Csv()); !ok) return Error{ok.error()};
    t.files.push_back(path);
  }
  return t;
}

}  // namespace cairn::evaluation
