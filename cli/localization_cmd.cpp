// cairn pgo | ate: the localization core on files, without a mission.
#include <cstdio>
#include <iostream>

#include "cairn/geometry/trajectory.hpp"
#include "cairn/pose_graph/g2o.hpp"
#include "cairn/pose_graph/optimizer.hpp"
#include "context.hpp"

namespace cairn::cli {
namespace {

void AddPgo(CLI::App& app) {
  static std::string file, out;
  static bool json = false, no_init = false, robust = false;
  static int iterations = 100, threads = 1;
  static std::string objective = "information";
  auto* cmd = app.add_subcommand("pgo", "optimize a 3-D pose graph (g2o VERTEX_SE3:QUAT / EDGE_SE3:QUAT)");
  cmd->add_option("FILE", file, "g2o file")->required();
  cmd->add_option("-o,--out", out, "write the optimized graph here (g2o)");
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->add_flag("--no-init", no_init, "start from the file's poses instead of the chordal initialization");
  cmd->add_flag("--reject-outliers", robust, "graduated non-convexity (TLS) on the non-odometry edges");
  cmd->add_option("--objective", objective, "information (full 6x6, the default) or sesync (SE-Sync's chordal objective)")
      ->capture_default_str()
      ->check(CLI::IsMember({"information", "sesync"}));
  cmd->add_option("--iterations", iterations, "Levenberg-Marquardt iterations at most")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--threads", threads, "Ceres threads")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->callback([] {
    auto graph = pose_graph::ReadG2o(file);
    if (!graph) throw Failure(graph.error(), 2);
    pose_graph::OptimizeOptions o;
    o.chordal_initialization = !no_init;
    o.max_iterations = iterations;
    o.threads = threads;
    o.reject_outliers = robust;
    o.objective = objective == "sesync" ? pose_graph::Objective::kSeSync : pose_graph::Objective::kInformation;
    const auto solved = pose_graph::Optimize(*graph, o);
    if (!solved) throw Failure(file + ": " + solved.error(), 2);
    const pose_graph::OptimizeResult& r = *solved;
    if (!out.empty()) {
      pose_graph::PoseGraph written = *graph;
      written.nodes = r.poses;
      if (auto w = pose_graph::WriteG2o(out, written); !w) throw Failure(w.error());
    }
    if (json) {
      nlohmann::json j = {{"file", file},
                          {"nodes", graph->nodes.size()},
                          {"edges", graph->edges.size()},
                          {"initial_cost", r.initial_cost},
                          {"final_cost", r.final_cost},
                          {"initial_sesync", r.initial_sesync},
                          {"final_sesync", r.final_sesync},
                          {"iterations", r.iterations},
                          {"converged", r.converged},
                          {"rejected", r.rejected.size()},
                          {"init_seconds", r.init_seconds},
                          {"seconds", r.seconds}};
      if (!out.empty()) j["out"] = out;
      std::cout << Dump(j) << "\n";
      return;
    }
    std::printf("%s: %zu poses, %zu edges\n", file.c_str(), graph->nodes.size(), graph->edges.size());
    std::printf("  cost (1/2 sum r'Wr)   %.6g -> %.6g\n", r.initial_cost, r.final_cost);
    std::printf("  SE-Sync objective     %.6g -> %.6g\n", r.initial_sesync, r.final_sesync);
    std::printf("  iterations            %d (%s)\n", r.iterations, r.converged ? "converged" : "not converged");
    if (robust) std::printf("  rejected edges        %zu\n", r.rejected.size());
    std::printf("  time                  %.3f s (initialization %.3f s)\n", r.seconds, r.init_seconds);
    if (!out.empty()) std::printf("  written               %s\n", out.c_str());
  });
}

void AddAte(CLI::App& app) {
  static std::string gt, est;
  static bool json = false, no_align = false;
  static double max_diff = 0.01;
  auto* cmd = app.add_subcommand("ate", "absolute trajectory error of EST against GT (like evo_ape tum GT EST --align)");
  cmd->add_option("GT", gt, "reference TUM file")->required();
  cmd->add_option("EST", est, "estimated TUM file")->required();
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->add_flag("--no-align", no_align, "compare without the SE(3) Umeyama alignment");
  cmd->add_option("--t-max-diff", max_diff, "largest timestamp difference of an associated pair [s]")->capture_default_str()->check(CLI::Range(0.0, 1e6));
  cmd->callback([] {
    auto ref = geometry::ReadTum(gt);
    if (!ref) throw Failure(ref.error(), 2);
    auto e = geometry::ReadTum(est);
    if (!e) throw Failure(e.error(), 2);
    auto r = geometry::AbsoluteTrajectoryError(*ref, *e, max_diff, !no_align);
    if (!r) throw Failure(r.error(), 2);
    if (json) {
      std::cout << Dump({{"rmse", r->rmse}, {"mean", r->mean}, {"median", r->median}, {"std", r->std}, {"min", r->min},
                         {"max", r->max}, {"sse", r->sse}, {"pairs", r->pairs}, {"aligned", !no_align}})
                << "\n";
      return;
    }
    std::printf("APE w.r.t. translation part (m)\n(%s, %zu pairs)\n\n", no_align ? "not aligned" : "with SE(3) Umeyama alignment",
                r->pairs);
    std::printf("       max\t%.6f\n      mean\t%.6f\n    median\t%.6f\n       min\t%.6f\n      rmse\t%.6f\n       sse\t%.6f\n       std\t%.6f\n",
                r->max, r->mean, r->median, r->min, r->rmse, r->sse, r->std);
  });
}

}  // namespace

void AddLocalizationCommands(CLI::App& app, Context&) {
  AddPgo(app);
  AddAte(app);
}

}  // namespace cairn::cli
