// cairn plan tsp: the planning cores on files (TSPLIB), without a mission.
#include <cstdio>
#include <iostream>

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

}  // namespace

void AddPlanCommands(CLI::App& app, Context&) {
  auto* plan = app.add_subcommand("plan", "the planning cores on files: tsp");
  plan->require_subcommand(1);
  AddTsp(*plan);
}

}  // namespace cairn::cli
