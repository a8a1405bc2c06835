// cairn-bench-planning: the planning cores against published optima, each figure beside its goal.
//   tsp   TSPLIB eil51, berlin52, kroA100, ch150 at a 5 ms budget, ten seeds: gap to the optimum
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cairn/tsp/solver.hpp"
#include "cairn/tsp/tsplib.hpp"

namespace {

using namespace cairn;

void BenchTsp(const std::string& data, double budget_ms, int seeds, nlohmann::json& out) {
  std::printf("tsp: TSPLIB (EUC_2D), budget %.1f ms, seeds 1..%d; goal <= 0.5%% above the optimum in <= 5 ms for n <= 150\n", budget_ms, seeds);
  std::printf("  instance     n   optimum   mean gap   worst gap   mean ms   mean kicks\n");
  for (const char* name : {"eil51", "berlin52", "kroA100", "ch150"}) {
    const std::string base = data + "/planning/tsplib/" + name;
    auto p = tsp::ReadTsplib(base + ".tsp");
    auto t = tsp::ReadTour(base + ".opt.tour");
    if (!p || !t) {
      std::printf("  %s: skipped (%s)\n", name, (!p ? p.error() : t.error()).c_str());
      continue;
    }
    const double optimum = tsp::TourCost(p->costs, *t, true);
    double sum_gap = 0, worst = 0, sum_ms = 0, sum_kicks = 0;
    for (int s = 1; s <= seeds; ++s) {
      tsp::TspOptions o;
      o.budget_ms = budget_ms;
      o.seed = static_cast<std::uint64_t>(s);
      const auto r = tsp::SolveTsp(p->costs, {}, o);
      const double gap = 100 * (r->cost - optimum) / optimum;
      sum_gap += gap;
      worst = std::max(worst, gap);
      sum_ms += r->milliseconds;
      sum_kicks += static_cast<double>(r->kicks);
    }
    std::printf("  %-9s %4zu  %8.0f   %6.3f%%    %6.3f%%   %7.2f   %8.0f\n", name, p->costs.size(), optimum, sum_gap / seeds, worst,
                sum_ms / seeds, sum_kicks / seeds);
    out["tsp"].push_back({{"instance", name}, {"n", p->costs.size()}, {"optimum", optimum}, {"mean_gap_percent", sum_gap / seeds},
                          {"worst_gap_percent", worst}, {"mean_ms", sum_ms / seeds}});
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cairn-bench-planning: TSP (and later mTSP, MDVRP) against published optima"};
  std::vector<std::string> sections = {"tsp"};
  std::string data = "../shared/data", json_path;
  double budget_ms = 5;
  int seeds = 10;
  app.add_option("sections", sections, "tsp")->check(CLI::IsMember({"tsp"}));
  app.add_option("--data", data, "the benchmark data folder")->capture_default_str();
  app.add_option("--budget-ms", budget_ms, "solver budget per run [ms]")->capture_default_str()->check(CLI::Range(0.1, 1e5));
  app.add_option("--seeds", seeds, "runs per instance")->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--json", json_path, "also write the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  if (!std::filesystem::exists(data)) std::printf("note: %s not found; the sections that need it are skipped\n", data.c_str());
  nlohmann::json out;
  for (const auto& s : sections) {
    if (s == "tsp") BenchTsp(data, budget_ms, seeds, out);
  }
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  return 0;
}
