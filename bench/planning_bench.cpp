// cairn-bench-planning: the planning cores against published optima, each figure beside its goal.
//   tsp          TSPLIB eil51, berlin52, kroA100, ch150 at a 5 ms budget, ten seeds: gap to the optimum
//   mtsp         min-max mTSP mtsp51 / mtsp100 with 3, 5, 10 salesmen at 1 s: gap to LKH-3's best known
//   mdvrp        Cordeau p01-p05 (closed, capacitated, lambda 0) at 2 s: gap to BKS.json
//   exploration  6 robots, 200 viewpoints, open routes, lambda 1: 50 ms against 100x the budget
//   refine       the local path on a 40 m region: 1681-vertex graph, 39 waypoints, 30 obstacles
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <random>
#include <tuple>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cairn/mdvrp/cordeau.hpp"
#include "cairn/mdvrp/mdvrp.hpp"
#include "cairn/refiner/refiner.hpp"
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

void BenchMtsp(const std::string& data, nlohmann::json& out) {
  std::printf("mtsp: min-max, closed tours from node 1, exact Euclidean, 1 s, seeds 1..3; goal within 2%% of the best known in <= 1 s\n");
  std::printf("  instance   m   best known     mean max   worst gap\n");
  const std::vector<std::tuple<std::string, int, double>> cases = {{"mtsp51", 3, 159.573},   {"mtsp51", 5, 118.135},   {"mtsp51", 10, 112.072},
                                                                  {"mtsp100", 3, 8509.165}, {"mtsp100", 5, 6765.734}, {"mtsp100", 10, 6358.486}};
  for (const auto& [name, m, best] : cases) {
    auto t = tsp::ReadTsplib(data + "/planning/mtsp/" + name + ".tsp", true);
    if (!t) {
      std::printf("  %s: skipped (%s)\n", name.c_str(), t.error().c_str());
      continue;
    }
    const mdvrp::Problem p = mdvrp::MtspProblem(t->costs, m, true);
    double sum = 0, worst = 0;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      mdvrp::Options o;
      o.budget_ms = 1000;
      o.seed = seed;
      const auto s = mdvrp::Solve(p, o);
      sum += s->max;
      worst = std::max(worst, 100 * (s->max - best) / best);
    }
    std::printf("  %-8s %3d   %10.3f   %10.3f    %6.2f%%\n", name.c_str(), m, best, sum / 3, worst);
    out["mtsp"].push_back({{"instance", name}, {"m", m}, {"best_known", best}, {"mean_max", sum / 3}, {"worst_gap_percent", worst}});
  }
}

void BenchMdvrp(const std::string& data, nlohmann::json& out) {
  std::ifstream bks_file(data + "/planning/cordeau/BKS.json");
  if (!bks_file) {
    std::printf("mdvrp: skipped (no %s/planning/cordeau/BKS.json)\n", data.c_str());
    return;
  }
  const nlohmann::json bks = nlohmann::json::parse(bks_file);
  std::printf("mdvrp: Cordeau p01-p05, closed routes, capacity, lambda 0, 2 s; goal <= 3%% above BKS in <= 2 s\n");
  std::printf("  instance  customers  vehicles       BKS      ours     gap\n");
  for (const char* name : {"p01", "p02", "p03", "p04", "p05"}) {
    auto p = mdvrp::ReadCordeau(data + "/planning/cordeau/" + name + ".txt");
    if (!p) {
      std::printf("  %s: skipped (%s)\n", name, p.error().c_str());
      continue;
    }
    mdvrp::Options o;
    o.budget_ms = 2000;
    const auto s = mdvrp::Solve(*p, o);
    const double best = bks[name]["best_known_cost"].get<double>();
    std::printf("  %-8s %9zu %9zu  %8.2f  %8.2f  %5.2f%%%s\n", name, p->tasks.size(), p->vehicles.size(), best, s->sum, 100 * (s->sum - best) / best,
                s->unassigned.empty() ? "" : "  (tasks left unassigned)");
    out["mdvrp"].push_back({{"instance", name}, {"bks", best}, {"cost", s->sum}, {"gap_percent", 100 * (s->sum - best) / best}});
  }
}

void BenchExploration(nlohmann::json& out) {
  // Six robots near each other, 200 viewpoints over a 150 m site, open routes, lambda 1.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> site(0, 150), start(0, 10);
  std::vector<std::pair<double, double>> xy;
  for (int k = 0; k < 6; ++k) xy.emplace_back(start(rng), start(rng));
  for (int i = 0; i < 200; ++i) xy.emplace_back(site(rng), site(rng));
  mdvrp::Problem p;
  p.costs = tsp::CostMatrix::Euclidean(xy, false);
  for (int k = 0; k < 6; ++k) p.vehicles.push_back({k});
  for (int i = 0; i < 200; ++i) p.tasks.push_back(6 + i);
  p.max_weight = 1;
  // The 5 s solver is itself a random search: three seeds, and the gaps are to their mean.
  std::printf("exploration: 6 robots, 200 viewpoints, open routes, lambda 1; goal <= 50 ms and within 1%% of 100x the budget\n");
  double ref_mean = 0, ref_best = std::numeric_limits<double>::infinity();
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    mdvrp::Options reference;
    reference.budget_ms = 5000;
    reference.seed = seed;
    const auto ref = mdvrp::Solve(p, reference);
    std::printf("  5 s, seed %llu: objective %.1f (sum %.1f, L_max %.1f), %llu rounds\n", static_cast<unsigned long long>(seed), ref->objective,
                ref->sum, ref->max, static_cast<unsigned long long>(ref->iterations));
    ref_mean += ref->objective / 3;
    ref_best = std::min(ref_best, ref->objective);
  }
  double mean = 0, worst = 0;
  constexpr int kRuns = 10;
  for (std::uint64_t seed = 1; seed <= kRuns; ++seed) {
    mdvrp::Options o;
    o.budget_ms = 50;
    o.seed = seed;
    const auto s = mdvrp::Solve(p, o);
    const double gap = 100 * (s->objective - ref_mean) / ref_mean;
    mean += gap / kRuns;
    worst = std::max(worst, gap);
    std::printf("  50 ms, seed %llu: objective %.1f (%+.2f%%), %.1f ms, %llu rounds\n", static_cast<unsigned long long>(seed), s->objective, gap,
                s->milliseconds, static_cast<unsigned long long>(s->iterations));
    out["exploration"]["runs"].push_back({{"seed", seed}, {"objective", s->objective}, {"gap_percent", gap}, {"ms", s->milliseconds}});
  }
  std::printf("  50 ms vs the 5 s mean %.1f (best %.1f): mean gap %+.2f%%, worst %+.2f%%\n", ref_mean, ref_best, mean, worst);
  out["exploration"]["reference_mean"] = ref_mean;
  out["exploration"]["reference_best"] = ref_best;
  out["exploration"]["mean_gap_percent"] = mean;
  out["exploration"]["worst_gap_percent"] = worst;
}

void BenchRefine(nlohmann::json& out) {
  // A 40 x 40 m local region: a 1 m lattice graph, 0.2 m voxels with the floor and 30 boxes
  // (graph vertices inside a box removed, as the mapping service would), waypoints spread over it.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(2, 38);
  refiner::RefineProblem p;
  p.occupancy = refiner::Occupancy::Empty({-1, -1, -0.2}, 0.2, 210, 210, 8);
  for (int y = 0; y < 210; ++y) {
    for (int x = 0; x < 210; ++x) p.occupancy.Set(x, y, 0);
  }
  std::vector<Eigen::Vector4d> boxes;  // x, y, half size x, half size y
  for (int b = 0; b < 30; ++b) boxes.emplace_back(u(rng), u(rng), 0.5 + 0.05 * (u(rng) - 2), 0.5 + 0.05 * (u(rng) - 2));
  auto inside = [&](double x, double y, double margin) {
    for (const auto& b : boxes) {
      if (std::abs(x - b[0]) < b[2] + margin && std::abs(y - b[1]) < b[3] + margin) return true;
    }
    return false;
  };
  for (int z = 1; z < 8; ++z) {
    for (int y = 0; y < 210; ++y) {
      for (int x = 0; x < 210; ++x) {
        if (inside(-1 + 0.2 * (x + 0.5), -1 + 0.2 * (y + 0.5), 0)) p.occupancy.Set(x, y, z);
      }
    }
  }
  std::vector<int> id(41 * 41, -1);
  for (int y = 0; y <= 40; ++y) {
    for (int x = 0; x <= 40; ++x) {
      if (inside(x, y, 0.4)) continue;
      id[static_cast<std::size_t>(y * 41 + x)] = static_cast<int>(p.graph.vertices.size());
      p.graph.vertices.emplace_back(x, y, 0);
    }
  }
  for (int y = 0; y <= 40; ++y) {
    for (int x = 0; x <= 40; ++x) {
      const int a = id[static_cast<std::size_t>(y * 41 + x)];
      if (a < 0) continue;
      if (x < 40 && id[static_cast<std::size_t>(y * 41 + x + 1)] >= 0) p.graph.edges.push_back({a, id[static_cast<std::size_t>(y * 41 + x + 1)], 1.0});
      if (y < 40 && id[static_cast<std::size_t>(y * 41 + x + 41)] >= 0) p.graph.edges.push_back({a, id[static_cast<std::size_t>(y * 41 + x + 41)], 1.0});
    }
  }
  p.start = {1, 1, 0};
  p.intersections = {{39, 20, 0}, {20, 39, 0}, {39, 39, 0}, {1, 39, 0}};
  p.exit = 0;
  auto free_point = [&] {
    while (true) {
      const double x = u(rng), y = u(rng);
      if (!inside(x, y, 0.6)) return Eigen::Vector3d(x, y, 0);
    }
  };
  for (int i = 0; i < 30; ++i) p.frontiers.push_back(free_point());
  for (int i = 0; i < 4; ++i) p.loops.push_back(free_point());
  std::printf("refine: 40 m region, %zu vertices, %zu edges, %zu waypoints, 30 boxes (0.2 m voxels), TSP 10 ms\n", p.graph.vertices.size(),
              p.graph.edges.size(), 1 + p.intersections.size() + p.frontiers.size() + p.loops.size());
  for (const bool smooth : {false, true, false, true}) {
    refiner::RefineOptions o;
    o.tsp.budget_ms = 10;
    o.smooth = smooth;
    const auto r = refiner::Refine(p, o);
    std::printf("  %-20s %7.1f ms   tour %.1f m   path %.1f m   %zu blocked\n", smooth ? "with OMPL smoothing" : "graph paths only", r->milliseconds,
                r->tour_cost, r->path_length_m, r->blocked.size());
    out["refine"].push_back({{"smooth", smooth}, {"ms", r->milliseconds}, {"tour_cost", r->tour_cost}, {"path_length_m", r->path_length_m}});
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cairn-bench-planning: TSP, mTSP and MDVRP against published optima"};
  std::vector<std::string> sections = {"tsp", "mtsp", "mdvrp", "exploration", "refine"};
  std::string data = "data", json_path;
  double budget_ms = 5;
  int seeds = 10;
  app.add_option("sections", sections, "tsp, mtsp, mdvrp, exploration, refine (default all)")
      ->check(CLI::IsMember({"tsp", "mtsp", "mdvrp", "exploration", "refine"}));
  app.add_option("--data", data, "the benchmark data folder")->capture_default_str();
  app.add_option("--budget-ms", budget_ms, "solver budget per run [ms]")->capture_default_str()->check(CLI::Range(0.1, 1e5));
  app.add_option("--seeds", seeds, "runs per instance")->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--json", json_path, "also write the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  if (!std::filesystem::exists(data)) std::printf("note: %s not found; the sections that need it are skipped\n", data.c_str());
  nlohmann::json out;
  for (const auto& s : sections) {
    if (s == "tsp") BenchTsp(data, budget_ms, seeds, out);
    if (s == "mtsp") BenchMtsp(data, out);
    if (s == "mdvrp") BenchMdvrp(data, out);
    if (s == "exploration") BenchExploration(out);
    if (s == "refine") BenchRefine(out);
  }
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  return 0;
}
