// cairn bench faults: a fixed schedule of faults, one per mission, on the same missions without
// them (paired by seed): per fault kind the missions completed, the detection and recovery times,
// what the team did not hold at the end (data_lost), and the coverage and ATE against the
// fault-free run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include <nlohmann/json.hpp>

#include "context.hpp"
#include "mission/mission.hpp"
#include "mission/runner.hpp"

namespace cairn::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct FaultCase {
  std::string name;
  std::string spec;  ///< with T for a third of the run and L for its length
};

// One fault of each kind, a third into the run (the whole run for loss and delay, as the issue's
// "30 % loss and 5 s delay").
const std::vector<FaultCase>& Schedule() {
  static const std::vector<FaultCase> cases = {
      {"kill mapping", "kill:r2/mapping@T"},      {"kill allocator", "kill:r1/allocator@T"},
      {"stop refiner", "stop:r3/tsp_refiner@T+5"}, {"cut radio", "cut:r2@T+15"},
      {"loss 30 %", "loss:0.3@0+L"},             {"delay 5 s", "delay:5@0+L"},
      {"corrupt 5 %", "corrupt:0.05@T+15"},
  };
  return cases;
}

std::string Resolve(std::string spec, double third_s, double length_s) {
  char t[32], l[32];
  std::snprintf(t, sizeof t, "%g", std::round(third_s));
  std::snprintf(l, sizeof l, "%g", length_s);
  if (auto at = spec.find("@T"); at != std::string::npos) spec.replace(at + 1, 1, t);
  if (auto pl = spec.find("+L"); pl != std::string::npos) spec.replace(pl + 1, 1, l);
  return spec;
}

struct Outcome {
  bool completed = false;
  double covered_m2 = 0, ate_m = 0;
  double detect_s = NAN, recover_s = NAN;  ///< after injection [s sim]
  /// data_lost's totals: keyframes and deltas not held by a peer, loops missing, keyframes a store lost.
  double lost_keyframes = 0, lost_deltas = 0, lost_loops = 0, lost_stored = 0;
  std::string error;
};

Outcome Measure(const orchestration::MissionResult& r) {
  Outcome o;
  o.completed = r.exit_code == 0;
  o.error = r.error;
  const json& m = r.summary.value("metrics", json::object());
  if (m.contains("coverage")) o.covered_m2 = m["coverage"].value("covered_m2", 0.0);
  int n = 0;
  if (m.contains("exploration") && m["exploration"].contains("robots")) {
    for (const auto& [id, robot] : m["exploration"]["robots"].items()) {
      if (robot.contains("ate_m")) o.ate_m += robot["ate_m"].get<double>(), ++n;
    }
  }
  if (n > 0) o.ate_m /= n;
  if (r.summary.contains("data_lost")) {
    const json& d = r.summary["data_lost"];
    o.lost_keyframes = d.value("keyframes_not_held", 0.0);
    o.lost_deltas = d.value("deltas_not_held", 0.0);
    o.lost_loops = d.value("loops_missing", 0.0);
    o.lost_stored = d.value("own_keyframes_lost", 0.0);
  }
  if (r.summary.contains("faults") && !r.summary["faults"].empty()) {
    const json& f = r.summary["faults"][0];
    if (f["injected_s"].is_number() && f["detected_s"].is_number()) o.detect_s = f["detected_s"].get<double>() - f["injected_s"].get<double>();
    if (f["injected_s"].is_number() && f["recovered_s"].is_number()) o.recover_s = f["recovered_s"].get<double>() - f["injected_s"].get<double>();
  }
  return o;
}

std::string Seconds(const std::vector<double>& v) {
  double sum = 0, most = 0;
  int n = 0;
  for (double x : v) {
    if (std::isnan(x)) continue;
    sum += x, most = std::max(most, x), ++n;
  }
  return n ? Fixed(sum / n, 1) + " / " + Fixed(most, 1) + " s" : std::string("-");
}

}  // namespace

void AddBenchFaults(CLI::App& bench, Context& ctx) {
  static int robots = 3, seeds = 2;
  static std::uint64_t first_seed = 1;
  static double duration = 60;
  static std::string world = "urban", size = "S", out;
  static std::vector<std::string> only;
  auto* cmd = bench.add_subcommand("faults", "a fixed schedule of faults, one per mission, against the same missions without them");
  cmd->add_option("--robots", robots, "team size")->capture_default_str()->check(CLI::Range(2, 16));
  cmd->add_option("--seeds", seeds, "missions per fault (seeds from --seed)")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->add_option("--seed", first_seed, "first seed")->capture_default_str();
  cmd->add_option("--duration", duration, "sim time per mission [s]")->capture_default_str()->check(CLI::Range(15.0, 3600.0));
  cmd->add_option("--world", world, "world")->capture_default_str();
  cmd->add_option("--size", size, "world size")->capture_default_str()->check(CLI::IsMember({"S", "M", "L"}));
  cmd->add_option("--out", out, "results folder (default results/bench-faults-<time>)");
  std::vector<std::string> names;
  for (const auto& c : Schedule()) names.push_back(c.name);
  cmd->add_option("--only", only, "run only these faults (by name, repeatable)")->check(CLI::IsMember(names));
  cmd->callback([&ctx] {
    if (out.empty()) {
      char stamp[32];
      const std::time_t now = std::time(nullptr);
      std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
      out = std::string("results/bench-faults-") + stamp;
    }
    fs::create_directories(out);
    orchestration::RunOptions options;
    options.bin_dir = BinDir();
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<FaultCase> schedule;
    for (const auto& c : Schedule()) {
      if (only.empty() || std::find(only.begin(), only.end(), c.name) != only.end()) schedule.push_back(c);
    }
    const int total = seeds * static_cast<int>(1 + schedule.size());
    int done = 0;
    auto run = [&](std::uint64_t seed, const std::string& name, const std::vector<std::string>& faults) {
      orchestration::MissionSpec m = orchestration::DefaultMission(robots);
      m.name = "faults";
      m.seed = m.world.seed = seed;
      m.world.name = world;
      m.world.size = size;
      m.time.limit_s = duration;
      m.time.coverage_goal = 0;  // every mission runs its whole length: the same span compared
      m.out_dir = (fs::path(out) / ("seed" + std::to_string(seed)) / name).string();
      std::string shown = name;
      for (char& c : m.out_dir) {
        if (c == ' ' || c == '%') c = '_';
      }
      for (const auto& spec : faults) {
        auto f = orchestration::ParseFault(spec);
        if (!f) throw Failure(f.error(), 2);
        m.faults.push_back(*f);
      }
      if (auto ok = orchestration::Validate(m); !ok) throw Failure("mission: " + ok.error(), 2);
      const auto r = orchestration::RunMission(m, ctx.domain(), options);
      ++done;
      std::fprintf(stderr, "[%d/%d] seed %llu %-15s %s  (%.0f s wall so far)\n", done, total, static_cast<unsigned long long>(seed),
                   shown.c_str(), r.exit_code == 0 ? "completed" : ("FAILED: " + r.error).c_str(),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      return Measure(r);
    };
    std::map<std::string, std::vector<std::pair<Outcome, Outcome>>> paired;  // kind -> (fault-free, with the fault)
    for (int k = 0; k < seeds; ++k) {
      const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(k);
      const Outcome clean = run(seed, "no fault", {});
      for (const auto& c : schedule) {
        paired[c.name].push_back({clean, run(seed, c.name, {Resolve(c.spec, duration / 3, duration)})});
      }
    }
    std::vector<std::vector<std::string>> rows = {{"FAULT", "SPEC", "COMPLETED", "DETECTED mean / max", "RECOVERED mean / max",
                                                   "NOT HELD AT THE END kf / deltas / loops (store)", "COVERAGE vs none (mean, min..max)", "ATE vs none (mean)"}};
    json out_json = json::array();
    for (const auto& c : schedule) {
      const auto& runs = paired[c.name];
      int completed = 0;
      std::vector<double> detect, recover, coverage;
      double ate_diff = 0, lo = 1e9, hi = -1e9;
      double lost_kf = 0, lost_deltas = 0, lost_loops = 0, lost_stored = 0;
      for (const auto& [clean, faulty] : runs) {
        completed += faulty.completed;
        lost_kf += faulty.lost_keyframes, lost_deltas += faulty.lost_deltas, lost_loops += faulty.lost_loops, lost_stored += faulty.lost_stored;
        detect.push_back(faulty.detect_s);
        recover.push_back(faulty.recover_s);
        const double d = clean.covered_m2 > 0 ? 100.0 * (faulty.covered_m2 - clean.covered_m2) / clean.covered_m2 : 0.0;
        coverage.push_back(d);
        lo = std::min(lo, d), hi = std::max(hi, d);
        ate_diff += faulty.ate_m - clean.ate_m;
      }
      double mean = 0;
      for (double d : coverage) mean += d;
      mean /= static_cast<double>(std::max<std::size_t>(1, coverage.size()));
      ate_diff /= static_cast<double>(std::max<std::size_t>(1, runs.size()));
      const std::string spec = Resolve(c.spec, duration / 3, duration);
      rows.push_back({c.name, spec, std::to_string(completed) + "/" + std::to_string(runs.size()), Seconds(detect), Seconds(recover),
                      Fixed(lost_kf, 0) + " / " + Fixed(lost_deltas, 0) + " / " + Fixed(lost_loops, 0) + " (" + Fixed(lost_stored, 0) + ")",
                      Fixed(mean, 1) + " % (" + Fixed(lo, 1) + ".." + Fixed(hi, 1) + ")", (ate_diff >= 0 ? "+" : "") + Fixed(ate_diff, 3) + " m"});
      out_json.push_back({{"fault", c.name}, {"spec", spec}, {"completed", completed}, {"missions", runs.size()},
                          {"coverage_diff_pct", coverage}, {"ate_diff_mean_m", ate_diff}, {"detect_s", detect}, {"recover_s", recover},
                          {"not_held", {{"keyframes", lost_kf}, {"deltas", lost_deltas}, {"loops", lost_loops}, {"store_keyframes", lost_stored}}}});
    }
    std::printf("cairn bench faults: %d robots, %s-%s, %g s per mission, seeds %llu..%llu (%.0f s wall)\n", robots, world.c_str(),
                size.c_str(), duration, static_cast<unsigned long long>(first_seed),
                static_cast<unsigned long long>(first_seed + static_cast<std::uint64_t>(seeds) - 1),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    PrintTable(rows);
    std::ofstream(fs::path(out) / "faults.json") << out_json.dump(2) << "\n";
    std::printf("results: %s (faults.json, one mission folder per seed and fault)\n", out.c_str());
  });
}

}  // namespace cairn::cli
