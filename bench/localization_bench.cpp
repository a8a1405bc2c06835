// cairn-bench-localization: the localization core's speed, each figure beside its anchor.
//   gicp  our GICP per pair at 0.25 and 0.5 m voxels, PCL's GICP on the same clouds beside it
//   pgo   a 3- and a 6-robot team graph (GNC on), and torus3D: ours vs the plain Ceres recipe
//   descriptor  SGA, SC++ and Iris describe time on simulated VLP-16 (16 x 1800) and HDL-64 scans
//   retrieval   SGA database of 1k and 10k keyframes: incremental add, KD-tree query + re-rank,
//               with the full descriptor and with the ring key as the KD-tree's key
#include <CLI/CLI.hpp>
#include <sstream>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>

#include <tbb/parallel_for.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cairn/cloud_io/cloud_io.hpp"
#include "cairn/geometry/se3.hpp"
#include "cairn/geometry/trajectory.hpp"
#include "cairn/pose_graph/g2o.hpp"
#include "cairn/pose_graph/optimizer.hpp"
#include "cairn/pose_graph/synthetic.hpp"
#include "cairn/place_recognition/database.hpp"
#include "cairn/place_recognition/scan.hpp"
#include "cairn/place_recognition/sga.hpp"
#include "cairn/registration/gicp.hpp"
#include "cairn/sim/lidar.hpp"
#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/rng.hpp"
#include "cairn/mapper/loop_check.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/worldgen.hpp"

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


void BenchGicp(const std::string& data, int repeats, nlohmann::json& out) {
  const std::string dir = data + "/scan_pairs/";
  auto src_file = cloud_io::ReadCloud(dir + "source.ply");
  auto tgt_file = cloud_io::ReadCloud(dir + "target.ply");
  auto truth_file = geometry::ReadTransform(dir + "T_target_source.txt");
  if (!src_file || !tgt_file || !truth_file) {
    std::printf("gicp: skipped (%s)\n", (!src_file ? src_file.error() : !tgt_file ? tgt_file.error() : truth_file.error()).c_str());
    return;
  }
  const registration::Points src = registration::Sanitize(src_file->points).points;
  const registration::Points tgt = registration::Sanitize(tgt_file->points).points;
  const Eigen::Isometry3d truth = *truth_file;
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
    for (int threads : {1, 2}) {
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
      const std::string name = threads == 1 ? "cairn GICP, 1 thread" : "cairn GICP, 2 threads";
      std::printf("  %-6.2f %-22s %9.1f %9.1f %9.1f %8.2f %8.3f\n", voxel, name.c_str(), prep, align, total, 100 * e.translation,
                  e.rotation * 180 / M_PI);
      out["gicp"].push_back({{"voxel", voxel}, {"method", name}, {"prep_ms", prep}, {"align_ms", align}, {"total_ms", total},
                             {"error_m", e.translation}, {"error_deg", e.rotation * 180 / M_PI}, {"iterations", r.iterations}, {"threads", threads}});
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
                           {"error_m", e.translation}, {"error_deg", e.rotation * 180 / M_PI}, {"threads", 1}});
  }
  std::printf("  anchor: small_gicp reports 2.4x faster than PCL; goal here: >= 2x faster at equal accuracy\n");
  std::printf("  small_gicp itself, side by side in one run: scripts/bench-small-gicp SMALL_GICP_SOURCE (goal <= 1.1x its time)\n\n");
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

  // What a mapper does at every loop: its warm team graph (each keyframe held level by a gravity
  // edge, as the mappers hold theirs) solved again after one more loop.
  std::printf("pgo: a warm team graph and one new loop (3 robots x 800 keyframes, gravity edges), per Levenberg-Marquardt first radius\n");
  std::printf("  %-22s %7s %7s %9s %10s\n", "first radius", "nodes", "edges", "time ms", "iterations");
  pose_graph::SyntheticOptions so;
  so.keyframes = 800;
  so.grid_blocks = 6;
  so.loops = 150;
  const auto g = pose_graph::MakeSyntheticGraph(so);
  std::vector<pose_graph::Edge> edges = g.graph.edges;
  for (const auto& [id, T] : g.graph.nodes) {
    pose_graph::Edge gravity;
    gravity.from = gravity.to = id;
    gravity.kind = pose_graph::EdgeKind::kGravity;
    gravity.T_from_to.linear() = g.truth.at(id).linear();  // the true tilt (the synthetic streets are level)
    gravity.information(3, 3) = 1.0 / (0.002 * 0.002);
    edges.push_back(gravity);
  }
  std::size_t last_loop = 0;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (edges[i].kind == pose_graph::EdgeKind::kLoop) last_loop = i;
  }
  for (double radius : {pose_graph::OptimizeOptions{}.initial_trust_region_radius, 1e4}) {
    pose_graph::OptimizeOptions o;
    o.initial_trust_region_radius = radius;
    pose_graph::IncrementalOptimizer inc(o);
    for (const auto& [id, T] : g.graph.nodes) (void)inc.AddNode(id, T);
    for (std::size_t i = 0; i < edges.size(); ++i) {
      if (i != last_loop) (void)inc.AddEdge(edges[i]);
    }
    inc.Optimize();
    (void)inc.AddEdge(edges[last_loop]);
    const pose_graph::OptimizeResult r = inc.Optimize();
    char name[64];
    std::snprintf(name, sizeof name, "%g%s", radius, radius == 1e4 ? " (Ceres' default)" : "");
    std::printf("  %-22s %7zu %7zu %9.1f %10d\n", name, g.graph.nodes.size(), edges.size(), 1000 * r.seconds, r.iterations);
    out["pgo_warm"].push_back({{"radius", radius}, {"nodes", g.graph.nodes.size()}, {"edges", edges.size()}, {"ms", 1000 * r.seconds},
                               {"iterations", r.iterations}});
  }
  std::printf("\n");

  const std::string torus = data + "/pose_graph_3d/torus3D.g2o";
  const auto file = pose_graph::ReadG2o(torus);
  if (!file) {
    std::printf("pgo torus3D: skipped (%s)\n", file.error().c_str());
    return;
  }
  const pose_graph::PoseGraph& graph = file->graph;
  std::printf("pgo: torus3D (%zu poses, %zu edges), SE-Sync optimum 2.423e4\n", graph.nodes.size(), graph.edges.size());
  std::printf("  %-40s %12s %9s %10s\n", "method", "SE-Sync f", "time s", "iterations");
  auto row = [&](const char* name, const pose_graph::OptimizeOptions& o) {
    const auto r = pose_graph::Optimize(graph, o);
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

// Scans at random drivable poses of a generated world (deterministic), one thread per scan.
std::vector<place_recognition::OrganizedScan> RandomScans(const std::string& world_name, char size, const std::string& lidar,
                                                          std::size_t n, std::uint64_t seed) {
  const sim::World world = *sim::MakeWorld({world_name, size, seed, ""});
  const sim::Scene scene(world);
  sim::NavParams np;
  np.cell_m = 0.5;
  const sim::NavGrid nav(world, scene, np);
  const sim::LidarModel model = *sim::LidarPreset(lidar);
  sim::Stream rng(seed, 77);
  std::vector<place_recognition::OrganizedScan> out;
  for (std::size_t attempt = 0; out.size() < n && attempt < 100 * n; ++attempt) {
    const double x = rng.Uniform(world.min.x(), world.max.x()), y = rng.Uniform(world.min.y(), world.max.y());
    if (!nav.Drivable(x, y) || nav.Clearance(x, y) < 1.0) continue;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(rng.Uniform(-M_PI, M_PI), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, world.terrain.Height(x, y) + 0.75);
    out.push_back(place_recognition::ToOrganizedScan(sim::CastScan(scene, model, T, -1, out.size() + 1)));
  }
  return out;
}

void BenchDescriptor(int repeats, nlohmann::json& out) {
  std::printf("describe time per scan, one core (urban-M, 40 scans, best of %d)\n", repeats);
  for (const std::string lidar : {"vlp16", "hdl64"}) {
    const auto scans = RandomScans("urban", 'M', lidar, 40, 1);
    if (scans.empty()) continue;
    for (const auto& name : place_recognition::DescriptorNames()) {
      const auto method = place_recognition::MakeDescriptor(name);
      const double ms = BestOf(repeats, [&] {
                          for (const auto& s : scans) (void)method->Describe(s);
                        }) /
                        static_cast<double>(scans.size());
      std::printf("  %-6s %2d x %4d  %-5s %7.2f ms  %6zu B on the wire%s\n", lidar.c_str(), scans[0].rows, scans[0].cols, name.c_str(), ms,
                  method->WireBytes(), name == "sga" && lidar == "vlp16" ? "   (goal <= 2 ms)" : "");
      out["descriptor"].push_back({{"lidar", lidar}, {"rows", scans[0].rows}, {"cols", scans[0].cols}, {"method", name},
                                   {"describe_ms", ms}, {"wire_bytes", method->WireBytes()}});
    }
  }
}

void BenchRetrieval(nlohmann::json& out) {
  // Real descriptors of 10k simulated places (urban-L, VLP-16), then databases of 1k and 10k,
  // indexed by the full 256-d descriptor (the default) and by the 32-d ring key.
  const std::size_t n_max = 10000, n_queries = 500;
  std::printf("retrieval: casting %zu scans of urban-L ...\n", n_max + n_queries);
  const auto t0 = Steady::now();
  const auto scans = RandomScans("urban", 'L', "vlp16", n_max + n_queries, 2);
  std::printf("  (%.1f s)\n", Ms(t0) / 1000);
  if (scans.size() < n_max + n_queries) {
    std::printf("retrieval: only %zu drivable places found; skipped\n", scans.size());
    return;
  }
  for (const char* variant : {"sga", "sga-ringkey"}) {
    const auto method = place_recognition::MakeDescriptor(variant);
    std::vector<place_recognition::Descriptor> all;
    all.reserve(scans.size());
    for (const auto& s : scans) all.push_back(method->Describe(s));
    for (const std::size_t n : {std::size_t{1000}, n_max}) {
      place_recognition::PlaceDatabase db(*method);
      auto t1 = Steady::now();
      for (std::size_t i = 0; i < n; ++i) (void)db.Add(all[i], {0, i, static_cast<double>(i)});
      const double add_us = Ms(t1) * 1000 / static_cast<double>(n);
      // Queries: the held-out places; each also brute-forced by the full distance, counting how
      // often retrieval returns its best entry.
      std::size_t agree = 0;
      double query_ms = 0;
      for (std::size_t q = 0; q < n_queries; ++q) {
        const auto& d = all[n_max + q];
        t1 = Steady::now();
        const auto m = db.Query(d, 1);
        query_ms += Ms(t1);
        double best = 1e300;
        for (std::size_t i = 0; i < n; ++i) best = std::min(best, method->Distance(d, db.descriptor(i)));
        agree += !m.empty() && m[0].distance <= best;
      }
      query_ms /= static_cast<double>(n_queries);
      std::printf("  %-11s %5zu keyframes (key %3zu-d): add %5.1f us, query %6.3f ms, top-1 = brute force in %5.1f%%\n", variant, n,
                  method->key_size(), add_us, query_ms, 100.0 * static_cast<double>(agree) / n_queries);
      out["retrieval"].push_back({{"method", variant}, {"keyframes", n}, {"key_dims", method->key_size()}, {"add_us", add_us},
                                  {"query_ms", query_ms}, {"brute_force_agreement", static_cast<double>(agree) / n_queries}});
    }
  }
}

// The loop pipeline on real sweeps (data/real_scans/kitti00: five HDL-64E sweeps of KITTI 00, 4.3 m
// apart, not de-skewed): each neighbouring pair through mapper::CheckLoop (the descriptors' yaw,
// GICP, every gate), against KITTI's ground truth, beside PCL's GICP on the same loop clouds from
// the same start in the same two passes (the coarse voxel and correspondence distance, then the
// fine), with the same k, iteration cap and 1e-4 stopping rule (PCL's transformation and rotation
// epsilons).
void BenchKitti(const std::string& data, nlohmann::json& out) {
  const std::string dir = data + "/real_scans/kitti00/";
  const auto poses = geometry::ReadKittiPoses(dir + "poses_velodyne.txt");
  const std::vector<Eigen::Isometry3d> truth = poses ? *poses : std::vector<Eigen::Isometry3d>{};
  const char* frames[] = {"000000", "000005", "000010", "000015", "000019"};
  const sim::LidarModel lidar = *sim::LidarPreset("hdl64");
  std::vector<place_recognition::OrganizedScan> scans;
  std::vector<registration::Points> clouds;
  mapper::MapperConfig config;
  config.flip_untied_yaw = true;  // as `cairn loop` runs it
  for (const char* f : frames) {
    auto file = cloud_io::ReadKittiBin(dir + "velodyne/" + f + ".bin");
    if (!file || truth.size() != 5) {
      std::printf("kitti: skipped (%s)\n", !file ? file.error().c_str() : "poses_velodyne.txt needs 5 poses");
      return;
    }
    scans.push_back(place_recognition::ProjectToBeams(file->points, lidar.rows(), lidar.columns, lidar.elevation_deg.front(), lidar.elevation_deg.back()));
    auto c = mapper::ScanLoopCloud(scans.back(), config);  // the very cloud CheckLoop registers
    clouds.push_back(c ? std::move(*c) : registration::Points{});
  }
  std::printf("kitti: real HDL-64E sweeps of KITTI 00, neighbouring pairs (4.3 m), loop clouds at %.1f m; error against the ground truth\n",
              config.cloud_voxel_m);
  std::printf("  %-15s %8s %8s %7s %9s %9s %8s %10s %10s %8s\n", "pair", "distance", "yaw deg", "loop", "err m", "err deg", "ms", "PCL err m",
              "PCL err deg", "PCL ms");
  for (int k = 0; k + 1 < 5; ++k) {
    const auto t0 = Steady::now();
    const auto check = mapper::CheckLoop(scans[static_cast<std::size_t>(k)], scans[static_cast<std::size_t>(k) + 1], config);
    const double ms = Ms(t0);
    if (!check) continue;
    const Eigen::Isometry3d T_truth = truth[static_cast<std::size_t>(k)].inverse() * truth[static_cast<std::size_t>(k) + 1];
    const auto e = geometry::Difference(T_truth, check->verdict.forward.T_target_source);
    auto to_pcl = [](const registration::Points& pts, double voxel) {
      pcl::PointCloud<pcl::PointXYZ>::Ptr raw(new pcl::PointCloud<pcl::PointXYZ>), c(new pcl::PointCloud<pcl::PointXYZ>);
      for (const auto& p : pts) raw->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
      pcl::VoxelGrid<pcl::PointXYZ> vg;
      vg.setLeafSize(static_cast<float>(voxel), static_cast<float>(voxel), static_cast<float>(voxel));
      vg.setInputCloud(raw);
      vg.filter(*c);
      return c;
    };
    // Our two passes (registration::Align): coarse voxel and correspondence distance first, then fine.
    const registration::GicpOptions& o = config.gicp;
    const auto t1 = Steady::now();
    Eigen::Matrix4f T = check->T_guess.matrix().cast<float>();
    for (const auto& [voxel, reach] : {std::pair{o.coarse_voxel_m, o.coarse_correspondence_m}, std::pair{o.voxel_m, o.max_correspondence_m}}) {
      if (voxel <= 0) continue;
      pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
      gicp.setInputSource(to_pcl(clouds[static_cast<std::size_t>(k) + 1], voxel));
      gicp.setInputTarget(to_pcl(clouds[static_cast<std::size_t>(k)], voxel));
      gicp.setCorrespondenceRandomness(o.covariance_neighbours);
      gicp.setMaxCorrespondenceDistance(reach);
      gicp.setMaximumIterations(o.max_iterations);
      gicp.setTransformationEpsilon(o.translation_epsilon_m);
      gicp.setRotationEpsilon(o.rotation_epsilon_rad);
      pcl::PointCloud<pcl::PointXYZ> aligned;
      gicp.align(aligned, T);
      T = gicp.getFinalTransformation();
    }
    const double pcl_ms = Ms(t1);
    Eigen::Isometry3d T_pcl;
    T_pcl.matrix() = T.cast<double>();
    const auto ep = geometry::Difference(T_truth, T_pcl);
    const std::string pair = std::string(frames[k]) + "-" + frames[k + 1];
    const double yaw_deg = check->yaw_rad ? *check->yaw_rad * 180 / M_PI : NAN;
    std::printf("  %-15s %8.3f %8.1f %7s %9.3f %9.3f %8.0f %10.3f %10.3f %8.0f\n", pair.c_str(), check->descriptor_distance, yaw_deg,
                check->verdict.accepted ? "closed" : registration::GateName(check->verdict.failed), e.translation, e.rotation * 180 / M_PI, ms,
                ep.translation, ep.rotation * 180 / M_PI, pcl_ms);
    out["kitti"].push_back({{"pair", pair},
                            {"descriptor_distance", check->descriptor_distance},
                            {"yaw_deg", yaw_deg},
                            {"accepted", check->verdict.accepted},
                            {"registrations", check->tries},
                            {"error_m", e.translation},
                            {"error_deg", e.rotation * 180 / M_PI},
                            {"ms", ms},
                            {"pcl_error_m", ep.translation},
                            {"pcl_error_deg", ep.rotation * 180 / M_PI},
                            {"pcl_ms", pcl_ms}});
  }
  std::printf("  the sweeps are not de-skewed: at about 8.6 m/s a 0.1 s sweep smears up to 0.9 m at its seam, so no scan-to-scan\n"
              "  registration reaches the ground truth exactly\n");

  // Where the real pairs' descriptor distances land against the simulator's: the kitti world
  // (roads along KITTI 00's first kilometre), HDL-64E scans 1.73 m up as on the car, pairs 4.3 m
  // apart along the route (positives, as the real neighbours) and pairs more than 50 m apart
  // (negatives).
  auto world = sim::MakeWorld({"kitti", 'S', 1, data + "/kitti_poses/00.txt"});
  if (!world || world->routes.empty()) {
    std::printf("  simulated distances: skipped (%s)\n\n", world ? "no route" : world.error().c_str());
    return;
  }
  const sim::Scene scene(*world);
  const sim::BeamTable beams = sim::MakeBeamTable(lidar);
  const auto& route = world->routes[0];
  std::vector<std::size_t> at;  // a route pose every 4.3 m, over the first 1000 m
  double since = 0, total = 0;
  for (std::size_t i = 1; i < route.size() && total < 1000; ++i) {
    const double d = std::hypot(route[i].x - route[i - 1].x, route[i].y - route[i - 1].y);
    since += d;
    total += d;
    if (since >= 4.3) {
      since = 0;
      at.push_back(i);
    }
  }
  std::vector<place_recognition::OrganizedScan> sim_scans(at.size());
  tbb::parallel_for(std::size_t{0}, at.size(), [&](std::size_t k) {
    const sim::Pose2& p = route[at[k]];
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(p.x, p.y, world->terrain.Height(p.x, p.y) + 1.73);
    sim_scans[k] = place_recognition::ToOrganizedScan(sim::CastScan(scene, lidar, beams, T, -1, 7000 + k));
  });
  const auto sga = place_recognition::MakeDescriptor("sga");
  std::vector<place_recognition::Descriptor> d(sim_scans.size());
  tbb::parallel_for(std::size_t{0}, sim_scans.size(), [&](std::size_t k) { d[k] = sga->Describe(sim_scans[k]); });
  std::vector<double> positive, negative;
  for (std::size_t k = 0; k + 1 < d.size(); ++k) positive.push_back(sga->Distance(d[k], d[k + 1]));
  for (std::size_t k = 0; k < d.size(); k += 3) {
    for (std::size_t j = k + 1; j < d.size(); j += 7) {
      const sim::Pose2 &a = route[at[k]], &b = route[at[j]];
      if (std::hypot(a.x - b.x, a.y - b.y) > 50) negative.push_back(sga->Distance(d[k], d[j]));
    }
  }
  auto quantiles = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    auto q = [&](double f) { return v.empty() ? NAN : v[static_cast<std::size_t>(f * static_cast<double>(v.size() - 1))]; };
    return std::array<double, 5>{q(0.05), q(0.25), q(0.5), q(0.75), q(0.95)};
  };
  const auto qp = quantiles(positive), qn = quantiles(negative);
  std::printf("  SGA distance, simulated kitti world (HDL-64E 1.73 m up), quantiles 5 / 25 / 50 / 75 / 95 %%:\n");
  std::printf("    4.3 m apart (%3zu pairs): %.3f / %.3f / %.3f / %.3f / %.3f\n", positive.size(), qp[0], qp[1], qp[2], qp[3], qp[4]);
  std::printf("    > 50 m apart (%3zu pairs): %.3f / %.3f / %.3f / %.3f / %.3f\n", negative.size(), qn[0], qn[1], qn[2], qn[3], qn[4]);
  std::printf("    the real neighbours above: the 'distance' column; the gate is %.2f\n\n", config.verify.max_descriptor_distance);
  out["kitti_sim_distances"] = {{"positive_quantiles", qp}, {"negative_quantiles", qn}, {"positives", positive.size()}, {"negatives", negative.size()}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cairn-bench-localization: descriptor, retrieval, GICP and pose-graph speed"};
  std::vector<std::string> sections = {"descriptor", "retrieval", "gicp", "kitti", "pgo"};
  std::string data = "data";
  std::string json_path;
  int repeats = 3;
  bool plain = true;
  app.add_option("sections", sections, "descriptor, retrieval, gicp, kitti, pgo (default all)")
      ->check(CLI::IsMember({"descriptor", "retrieval", "gicp", "kitti", "pgo"}));
  app.add_option("--data", data, "the benchmark data folder")->capture_default_str();
  app.add_option("--repeats", repeats, "best of this many runs")->capture_default_str()->check(CLI::Range(1, 100));
  app.add_flag("!--no-plain", plain, "skip the plain Ceres recipe on torus3D (about 40 s)");
  app.add_option("--json", json_path, "also write the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  if (!std::filesystem::exists(data)) std::printf("note: %s not found; the sections that need it are skipped\n", data.c_str());
  nlohmann::json out;
  for (const auto& s : sections) {
    if (s == "descriptor") BenchDescriptor(repeats, out);
    if (s == "retrieval") BenchRetrieval(out);
    if (s == "gicp") BenchGicp(data, repeats, out);
    if (s == "kitti") BenchKitti(data, out);
    if (s == "pgo") BenchPgo(data, plain, out);
  }
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  return 0;
}
