// cairn-bench-localization: the localization core's speed, each figure beside its anchor.
//   gicp  our GICP per pair at 0.25 and 0.5 m voxels, PCL's GICP on the same clouds beside it
//   pgo   a 3- and a 6-robot team graph (GNC on), and torus3D: ours vs the plain Ceres recipe
#include <CLI/CLI.hpp>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cairn/cloud_io/cloud_io.hpp"
#include "cairn/geometry/se3.hpp"
#include "cairn/pose_graph/g2o.hpp"
#include "cairn/pose_graph/optimizer.hpp"
#include "cairn/pose_graph/synthetic.hpp"
#include "cairn/registration/gicp.hpp"

namespace {

using Steady = std::chrono::steady_clock;
using namespace cairn;

double Ms(Steady::time_point t0) { return std::chrono::duration<double, std::milli>(Steady::now() - t0).count(); }

template <class F>
double BestOf(int repeats, F&& f) {
  double best = 1e300;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = Steady::now();
    f();
    best = std::min(best, Ms(t0));
  }
  return best;
}

Eigen::Isometry3d ReadMatrix(const std::string& path) {
  std::ifstream in(path);
  Eigen::Matrix4d M;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) in >> M(i, j);
  }
  Eigen::Isometry3d T;
  T.matrix() = M;
  return T;
}

void BenchGicp(const std::string& data, int repeats, nlohmann::json& out) {
  const std::string dir = data + "/scan_pairs/";
  auto src_file = cloud_io::ReadCloud(dir + "source.ply");
  auto tgt_file = cloud_io::ReadCloud(dir + "target.ply");
  if (!src_file || !tgt_file) {
    std::printf("gicp: skipped (%s)\n", (!src_file ? src_file.error() : tgt_file.error()).c_str());
    return;
  }
  const registration::Points src = registration::Sanitize(src_file->points).points;
  const registration::Points tgt = registration::Sanitize(tgt_file->points).points;
  const Eigen::Isometry3d truth = ReadMatrix(dir + "T_target_source.txt");
  auto to_pcl = [](const registration::Points& pts) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : pts) c->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
    return c;
  };
  const auto pcl_src_raw = to_pcl(src), pcl_tgt_raw = to_pcl(tgt);
  std::printf("gicp: real scan pair, %zu / %zu points, guess = identity (truth is 0.50 m, 0.71 deg away), best of %d\n", src.size(),
              tgt.size(), repeats);
  std::printf("  %-6s %-22s %9s %9s %9s %8s %8s\n", "voxel", "method", "prep ms", "align ms", "total ms", "err cm", "err deg");
  for (double voxel : {0.25, 0.5}) {
    registration::GicpOptions o;
    o.voxel_m = voxel;
    o.coarse_voxel_m = 0;  // one pass, like PCL's
    for (int threads : {1, 0}) {
      o.threads = threads;
      registration::RegistrationResult r;
      double prep = 0, align = 0;
      const double total = BestOf(repeats, [&] {
        const auto t0 = Steady::now();
        const registration::PreparedCloud t(tgt, voxel, o.covariance_neighbours, o.plane_epsilon, threads);
        const registration::PreparedCloud s(src, voxel, o.covariance_neighbours, o.plane_epsilon, threads);
        prep = Ms(t0);
        const auto t1 = Steady::now();
        r = registration::Align(t, s, Eigen::Isometry3d::Identity(), o);
        align = Ms(t1);
      });
      const auto e = geometry::Difference(r.T_target_source, truth);
      const std::string name = threads == 1 ? "cairn GICP, 1 thread" : "cairn GICP, all cores";
      std::printf("  %-6.2f %-22s %9.1f %9.1f %9.1f %8.2f %8.3f\n", voxel, name.c_str(), prep, align, total, 100 * e.translation,
                  e.rotation * 180 / M_PI);
      out["gicp"].push_back({{"voxel", voxel}, {"method", name}, {"prep_ms", prep}, {"align_ms", align}, {"total_ms", total},
                             {"error_m", e.translation}, {"error_deg", e.rotation * 180 / M_PI}, {"iterations", r.iterations}});
    }
    // PCL: its voxel grid and its GICP (k-NN covariances inside align), same k and distances.
    Eigen::Matrix4f T_pcl = Eigen::Matrix4f::Identity();
    double prep = 0, align = 0;
    const double total = BestOf(repeats, [&] {
      const auto t0 = Steady::now();
      pcl::PointCloud<pcl::PointXYZ>::Ptr s(new pcl::PointCloud<pcl::PointXYZ>), t(new pcl::PointCloud<pcl::PointXYZ>);
      pcl::VoxelGrid<pcl::PointXYZ> vg;
      vg.setLeafSize(static_cast<float>(voxel), static_cast<float>(voxel), static_cast<float>(voxel));
      vg.setInputCloud(pcl_src_raw);
      vg.filter(*s);
      vg.setInputCloud(pcl_tgt_raw);
      vg.filter(*t);
      prep = Ms(t0);
      const auto t1 = Steady::now();
      pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
      gicp.setInputSource(s);
      gicp.setInputTarget(t);
      gicp.setCorrespondenceRandomness(o.covariance_neighbours);
      gicp.setMaxCorrespondenceDistance(o.max_correspondence_m);
      gicp.setMaximumIterations(o.max_iterations);
      gicp.setTransformationEpsilon(1e-8);
      pcl::PointCloud<pcl::PointXYZ> aligned;
      gicp.align(aligned);
      T_pcl = gicp.getFinalTransformation();
      align = Ms(t1);
    });
    Eigen::Isometry3d T;
    T.matrix() = T_pcl.cast<double>();
    const auto e = geometry::Difference(T, truth);
    std::printf("  %-6.2f %-22s %9.1f %9.1f %9.1f %8.2f %8.3f\n", voxel, "PCL GICP (1 thread)", prep, align, total, 100 * e.translation,
                e.rotation * 180 / M_PI);
    out["gicp"].push_back({{"voxel", voxel}, {"method", "PCL GICP"}, {"prep_ms", prep}, {"align_ms", align}, {"total_ms", total},
                           {"error_m", e.translation}, {"error_deg", e.rotation * 180 / M_PI}});
  }
  std::printf("  anchor: small_gicp reports 2.4x faster than PCL; goal here: >= 2x faster at equal accuracy\n\n");
}

void BenchPgo(const std::string& data, bool plain, nlohmann::json& out) {
  std::printf("pgo: team graphs (synthetic Manhattan streets, 400 keyframes per robot, 25%% false loops, PCM on)\n");
  std::printf("  %-8s %7s %7s %9s %10s %8s\n", "robots", "nodes", "edges", "time ms", "iterations", "rejected");
  for (int robots : {3, 6}) {
    pose_graph::SyntheticOptions so;
    so.robots = robots;
    so.keyframes = 400;
    so.grid_blocks = 6;
    so.loops = 40 * robots;
    so.false_fraction = 0.25;
    const auto g = pose_graph::MakeSyntheticGraph(so);
    pose_graph::OptimizeOptions o;
    o.outliers = pose_graph::OutlierRejection::kPcm;
    const auto r = pose_graph::Optimize(g.graph, o);
    if (!r) continue;
    std::printf("  %-8d %7zu %7zu %9.1f %10d %8zu\n", robots, g.graph.nodes.size(), g.graph.edges.size(), 1000 * r->seconds, r->iterations,
                r->rejected.size());
    out["pgo_team"].push_back({{"robots", robots}, {"nodes", g.graph.nodes.size()}, {"edges", g.graph.edges.size()},
                               {"ms", 1000 * r->seconds}, {"iterations", r->iterations}, {"rejected", r->rejected.size()}});
  }
  std::printf("  anchor: the paper's global optimization 2.40 s (3 robots) and 4.12 s (6); goal <= 0.2 s\n\n");

  const std::string torus = data + "/pose_graph_3d/torus3D.g2o";
  auto graph = pose_graph::ReadG2o(torus);
  if (!graph) {
    std::printf("pgo torus3D: skipped (%s)\n", graph.error().c_str());
    return;
  }
  std::printf("pgo: torus3D (%zu poses, %zu edges), SE-Sync optimum 2.423e4\n", graph->nodes.size(), graph->edges.size());
  std::printf("  %-40s %12s %9s %10s\n", "method", "SE-Sync f", "time s", "iterations");
  auto row = [&](const char* name, const pose_graph::OptimizeOptions& o) {
    const auto r = pose_graph::Optimize(*graph, o);
    if (!r) return;
    std::printf("  %-40s %12.1f %9.2f %10d\n", name, r->final_sesync, r->seconds, r->iterations);
    out["pgo_torus"].push_back({{"method", name}, {"sesync", r->final_sesync}, {"seconds", r->seconds}, {"iterations", r->iterations}});
  };
  row("cairn (chordal init + Ceres LM)", {});
  if (plain) {
    pose_graph::OptimizeOptions p;
    p.chordal_initialization = false;
    p.max_iterations = 200;  // Ceres' pose_graph_3d example
    row("plain Ceres recipe (file's guess)", p);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cairn-bench-localization: descriptor, retrieval, GICP and pose-graph speed"};
  std::vector<std::string> sections = {"gicp", "pgo"};
  std::string data = "../shared/data";
  std::string json_path;
  int repeats = 3;
  bool plain = true;
  app.add_option("sections", sections, "gicp, pgo")->check(CLI::IsMember({"gicp", "pgo"}));
  app.add_option("--data", data, "the benchmark data folder")->capture_default_str();
  app.add_option("--repeats", repeats, "best of this many runs")->capture_default_str()->check(CLI::Range(1, 100));
  app.add_flag("!--no-plain", plain, "skip the plain Ceres recipe on torus3D (about 40 s)");
  app.add_option("--json", json_path, "also write the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  if (!std::filesystem::exists(data)) std::printf("note: %s not found; the sections that need it are skipped\n", data.c_str());
  nlohmann::json out;
  for (const auto& s : sections) {
    if (s == "gicp") BenchGicp(data, repeats, out);
    if (s == "pgo") BenchPgo(data, plain, out);
  }
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  return 0;
}
