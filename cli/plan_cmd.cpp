// cairn plan tsp | mtsp | mdvrp: the planning cores on files (TSPLIB, Cordeau), without a mission.
#include <cstdio>
#include <iostream>

#include "cairn/mdvrp/cordeau.hpp"
#include "cairn/mdvrp/mdvrp.hpp"
#include "cairn/tsp/solver.hpp"
#include "cairn/tsp/tsplib.hpp"
#include "context.hpp"

namespace cairn::cli {
namespace {

void AddTsp(CLI::App& plan) {
  static std::string file, optimal;
  static tsp::TspOptions o;
  static bool json = false, exact = false;
  static int start = 0, end = 0;
  auto* cmd = plan.add_subcommand("tsp", "a symmetric TSP: the shortest closed tour (or path from --start) through a TSPLIB file's nodes");
  cmd->add_option("FILE", file, "TSPLIB problem (EUC_2D, CEIL_2D, ATT or EXPLICIT)")->required();
  cmd->add_option("--budget-ms", o.budget_ms, "time for the iterated local search [ms], 0: no limit")->capture_default_str()->check(CLI::Range(0.0, 3.6e6));
  cmd->add_option("--kicks", o.max_kicks, "ILS kicks at most, 0: no limit (with --budget-ms 0: deterministic)")->capture_default_str();
  cmd->add_option("--seed", o.seed, "random seed of the kicks")->capture_default_str();
  cmd->add_option("--neighbours", o.neighbours, "candidate-list length")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->add_option("--start", start, "a path from this node id (as in the file) instead of a closed tour")->check(CLI::PositiveNumber);
  cmd->add_option("--end", end, "with --start: the path's last node id")->check(CLI::PositiveNumber);
  cmd->add_flag("--exact-euclidean", exact, "unrounded Euclidean distances instead of the file's integer rule");
  cmd->add_option("--optimal-tour", optimal, "a .tour file: also print the gap to its length");
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->callback([] {
    auto problem = tsp::ReadTsplib(file, exact);
    if (!problem) throw Failure(problem.error(), 2);
    const int n = static_cast<int>(problem->costs.size());
    tsp::TspProblem tp;
    if (start > 0) tp.start = start - 1;
    if (end > 0) {
      if (start <= 0) throw Failure("--end needs --start", 2);
      tp.end = end - 1;
    }
    if (tp.start >= n || tp.end >= n) throw Failure("--start/--end: the file has nodes 1.." + std::to_string(n), 2);
    auto r = tsp::SolveTsp(problem->costs, tp, o);
    if (!r) throw Failure(r.error(), 2);
    std::vector<int> ids;
    for (int v : r->order) ids.push_back(v + 1);
    nlohmann::json j = {{"name", problem->name}, {"nodes", n}, {"length", r->cost}, {"tour", ids}, {"closed", tp.start < 0},
                        {"exact", r->exact}, {"kicks", r->kicks}, {"milliseconds", r->milliseconds}};
    if (!optimal.empty()) {
      auto t = tsp::ReadTour(optimal);
      if (!t) throw Failure(t.error(), 2);
      if (static_cast<int>(t->size()) != n) throw Failure(optimal + ": the tour has " + std::to_string(t->size()) + " nodes, the problem " + std::to_string(n), 2);
      const double best = tsp::TourCost(problem->costs, *t, true);
      j["optimal_length"] = best;
      j["gap_percent"] = best > 0 ? 100 * (r->cost - best) / best : 0.0;
    }
    if (json) {
      std::cout << Dump(j) << "\n";
      return;
    }
    std::printf("%s: %d nodes, %s length %.6g (%s, %llu kicks, %.2f ms)\n", problem->name.c_str(), n, tp.start < 0 ? "tour" : "path", r->cost,
                r->exact ? "exact" : "local search", static_cast<unsigned long long>(r->kicks), r->milliseconds);
    if (j.contains("gap_percent")) std::printf("optimal %.6g, gap %.3f%%\n", j["optimal_length"].get<double>(), j["gap_percent"].get<double>());
    std::printf("tour:");
    for (int id : ids) std::printf(" %d", id);
    std::printf("\n");
  });
}

// Routes as the file's node ids (1-based), with their lengths.
nlohmann::json RoutesJson(const mdvrp::Problem& p, const mdvrp::Solution& s, int id_offset) {
  nlohmann::json routes = nlohmann::json::array();
  for (std::size_t k = 0; k < s.routes.size(); ++k) {
    std::vector<int> ids = {p.vehicles[k].depot + id_offset};
    for (int v : s.routes[k]) ids.push_back(v + id_offset);
    if (p.closed) ids.push_back(p.vehicles[k].depot + id_offset);
    routes.push_back({{"vehicle", k}, {"nodes", ids}, {"length", s.lengths[k]}});
  }
  std::vector<int> unassigned;
  for (int v : s.unassigned) unassigned.push_back(v + id_offset);
  return {{"routes", routes}, {"sum", s.sum}, {"max", s.max}, {"objective", s.objective}, {"exact", s.exact},
          {"iterations", s.iterations}, {"milliseconds", s.milliseconds}, {"unassigned", unassigned}};
}

void PrintRoutes(const nlohmann::json& j, bool all_routes) {
  std::printf("sum %.6g, max %.6g, objective %.6g (%s, %llu rounds, %.1f ms)\n", j["sum"].get<double>(), j["max"].get<double>(),
              j["objective"].get<double>(), j["exact"].get<bool>() ? "exact" : "local search",
              static_cast<unsigned long long>(j["iterations"].get<std::uint64_t>()), j["milliseconds"].get<double>());
  for (const auto& r : j["routes"]) {
    if (!all_routes && r["nodes"].size() <= 2) continue;
    std::printf("  vehicle %d: length %.6g:", r["vehicle"].get<int>(), r["length"].get<double>());
    for (const auto& id : r["nodes"]) std::printf(" %d", id.get<int>());
    std::printf("\n");
  }
  if (!j["unassigned"].empty()) std::printf("unassigned (no vehicle can take them): %s\n", j["unassigned"].dump().c_str());
}

void AddMtsp(CLI::App& plan) {
  static std::string file, objective = "minmax";
  static int robots = 3;
  static mdvrp::Options o;
  static bool json = false, rounded = false;
  auto* cmd = plan.add_subcommand("mtsp", "multiple closed tours from node 1 (the depot) covering a TSPLIB file's other nodes");
  cmd->add_option("FILE", file, "TSPLIB problem")->required();
  cmd->add_option("--robots", robots, "salesmen")->capture_default_str()->check(CLI::Range(1, 1000));
  cmd->add_option("--objective", objective, "minmax (the longest tour, then the sum) or minsum")->capture_default_str()->check(CLI::IsMember({"minmax", "minsum"}));
  cmd->add_option("--budget-ms", o.budget_ms, "time [ms], 0: no limit")->capture_default_str()->check(CLI::Range(0.0, 3.6e6));
  cmd->add_option("--iterations", o.max_iterations, "ruin-and-recreate rounds at most, 0: no limit (with --budget-ms 0: deterministic)")->capture_default_str();
  cmd->add_option("--seed", o.seed, "random seed")->capture_default_str();
  cmd->add_flag("--rounded", rounded, "the file's integer distances (the mTSP benchmark sets use exact Euclidean)");
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->callback([] {
    auto t = tsp::ReadTsplib(file, !rounded);
    if (!t) throw Failure(t.error(), 2);
    const mdvrp::Problem p = mdvrp::MtspProblem(t->costs, robots, objective == "minmax");
    auto s = mdvrp::Solve(p, o);
    if (!s) throw Failure(s.error(), 2);
    nlohmann::json j = RoutesJson(p, *s, 1);
    j["name"] = t->name;
    if (json) {
      std::cout << Dump(j) << "\n";
      return;
    }
    std::printf("%s: %d robots, %s\n", t->name.c_str(), robots, objective.c_str());
    PrintRoutes(j, true);
  });
}

void AddMdvrp(CLI::App& plan) {
  static std::string file, format = "cordeau";
  static mdvrp::Options o;
  static double lambda = 0;
  static bool json = false, open = false;
  auto* cmd = plan.add_subcommand("mdvrp", "multi-depot vehicle routing (the allocator's problem) on a benchmark file");
  cmd->add_option("FILE", file, "problem file")->required();
  cmd->add_option("--format", format, "file format")->capture_default_str()->check(CLI::IsMember({"cordeau"}));
  cmd->add_option("--lambda", lambda, "weight of the longest route (Eq. 8)")->capture_default_str()->check(CLI::Range(0.0, 1e6));
  cmd->add_flag("--open", open, "open routes (no return to the depot, Eq. 11) instead of the file's closed ones");
  cmd->add_option("--budget-ms", o.budget_ms, "time [ms], 0: no limit")->capture_default_str()->check(CLI::Range(0.0, 3.6e6));
  cmd->add_option("--iterations", o.max_iterations, "ruin-and-recreate rounds at most, 0: no limit")->capture_default_str();
  cmd->add_option("--seed", o.seed, "random seed")->capture_default_str();
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->callback([] {
    auto p = mdvrp::ReadCordeau(file);
    if (!p) throw Failure(p.error(), 2);
    p->max_weight = lambda;
    if (open) p->closed = false;
    auto s = mdvrp::Solve(*p, o);
    if (!s) throw Failure(s.error(), 2);
    const nlohmann::json j = RoutesJson(*p, *s, 1);
    if (json) {
      std::cout << Dump(j) << "\n";
      return;
    }
    std::printf("%s: %zu customers, %zu vehicles\n", file.c_str(), p->tasks.size(), p->vehicles.size());
    PrintRoutes(j, false);
  });
}

}  // namespace

void AddPlanCommands(CLI::App& app, Context&) {
  auto* plan = app.add_subcommand("plan", "the planning cores on files: tsp, mtsp, mdvrp");
  plan->require_subcommand(1);
  AddTsp(*plan);
  AddMtsp(*plan);
  AddMdvrp(*plan);
}

}  // namespace cairn::cli
