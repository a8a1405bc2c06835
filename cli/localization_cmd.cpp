// cairn pgo | ate | register | describe: the localization core on files, without a mission.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "cairn/cloud_io/cloud_io.hpp"
#include "cairn/geometry/trajectory.hpp"
#include "cairn/mapper/loop_check.hpp"
#include "recall.hpp"
#include "cairn/place_recognition/database.hpp"
#include "cairn/place_recognition/sga.hpp"
#include "cairn/registration/gicp.hpp"
#include "cairn/registration/verify.hpp"
#include "cairn/sim/lidar.hpp"
#include "cairn/pose_graph/g2o.hpp"
#include "cairn/pose_graph/optimizer.hpp"
#include "context.hpp"

namespace cairn::cli {
namespace {

void AddPgo(CLI::App& app) {
  static std::string file, out;
  static bool json = false, no_init = false, strict = false;
  static std::string outliers = "none", repair = "cross";
  static int iterations = 100, threads = 1;
  static double trust_radius = pose_graph::OptimizeOptions{}.initial_trust_region_radius;
  static std::string objective = "information";
  auto* cmd = app.add_subcommand("pgo", "optimize a 3-D pose graph (g2o VERTEX_SE3:QUAT / EDGE_SE3:QUAT)");
  cmd->add_option("FILE", file, "g2o file")->required();
  cmd->add_option("-o,--out", out, "write the optimized graph here (g2o)");
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->add_flag("--no-init", no_init, "start from the file's poses instead of the chordal initialization");
  cmd->add_flag("--strict", strict,
                "refuse an information matrix that is not positive definite (by default it is replaced by the nearest positive-definite one, "
                "counted and warned about)");
  cmd->add_option("--repair", repair,
                  "how a matrix that is not positive definite is repaired: cross (its translation-rotation cross blocks dropped where "
                  "that suffices, else nearest) or nearest (the nearest positive-definite matrix, eigenvalues clamped)")
      ->capture_default_str()
      ->check(CLI::IsMember({"cross", "nearest"}));
  cmd->add_option("--outliers", outliers, "loop-closure outlier rejection: none, pcm (pairwise consistency), gnc (graduated non-convexity) or pcm+gnc")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "pcm", "gnc", "pcm+gnc"}));
  cmd->add_option("--objective", objective, "information (full 6x6, the default) or sesync (SE-Sync's chordal objective)")
      ->capture_default_str()
      ->check(CLI::IsMember({"information", "sesync"}));
  cmd->add_option("--iterations", iterations, "Levenberg-Marquardt iterations at most")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--threads", threads, "Ceres threads")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--trust-radius", trust_radius, "Levenberg-Marquardt's first trust-region radius (Ceres' own default: 1e4)")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1e16));
  cmd->callback([] {
    pose_graph::G2oOptions read;
    read.strict = strict;
    read.repair = repair == "nearest" ? pose_graph::G2oRepair::kNearest : pose_graph::G2oRepair::kCrossTerms;
    const auto loaded = pose_graph::ReadG2o(file, read);
    if (!loaded) throw Failure(loaded.error() + (strict ? " (--strict)" : ""), 2);
    const pose_graph::PoseGraph* graph = &loaded->graph;
    const pose_graph::G2oRepairs& repaired = loaded->repaired;
    if (repaired.information > 0) {
      std::fprintf(stderr,
                   "cairn: warning: %s: information matrices not positive definite: %d (the first at line %d); %d repaired by dropping their "
                   "translation-rotation cross blocks, %d replaced by the nearest positive-definite one (eigenvalues raised to %g of the "
                   "largest); largest change %.3g of a matrix's norm; --strict refuses the file\n",
                   file.c_str(), repaired.information, repaired.first_line, repaired.cross_terms,
                   repaired.information - repaired.cross_terms, read.floor_ratio, repaired.largest_change);
    }
    pose_graph::OptimizeOptions o;
    o.chordal_initialization = !no_init;
    o.max_iterations = iterations;
    o.threads = threads;
    o.initial_trust_region_radius = trust_radius;
    o.outliers = outliers == "pcm"   ? pose_graph::OutlierRejection::kPcm
                 : outliers == "gnc" ? pose_graph::OutlierRejection::kGnc
                 : outliers == "pcm+gnc" ? pose_graph::OutlierRejection::kPcmGnc
                                     : pose_graph::OutlierRejection::kNone;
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
                          {"repaired_information", repaired.information},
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
    if (repaired.information > 0) {
      std::printf("  repaired information  %d (first at line %d)\n", repaired.information, repaired.first_line);
    }
    if (outliers != "none") std::printf("  rejected loops        %zu (%s)\n", r.rejected.size(), outliers.c_str());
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

registration::Points LoadPoints(const std::string& path, const std::string& role) {
  auto file = cloud_io::ReadCloud(path);
  if (!file) throw Failure(role + ": " + file.error(), 2);
  registration::SanitizeResult clean = registration::Sanitize(file->points);
  if (clean.points.size() < 100) {
    throw Failure(role + " " + path + ": only " + std::to_string(clean.points.size()) + " finite points (" +
                      std::to_string(clean.non_finite) + " NaN/inf dropped)",
                  2);
  }
  // A cloud GICP cannot register is refused; a flat one is warned about (it pins only the motion
  // across its plane).
  const registration::Spread spread = registration::PrincipalSpread(clean.points);
  const registration::Shape shape = registration::ShapeOf(spread);
  char across[160];
  std::snprintf(across, sizeof across, " (principal spreads %.3g, %.3g, %.3g m; under %.2g m counts as flat)", spread.sigma(0),
                spread.sigma(1), spread.sigma(2), 0.01);
  if (shape == registration::Shape::kPoint || shape == registration::Shape::kLine) {
    throw Failure(role + " " + path + ": its " + std::to_string(clean.points.size()) + " points lie on " + registration::ShapeName(shape) +
                      across + ": GICP needs surfaces",
                  2);
  }
  if (shape == registration::Shape::kPlane) {
    std::fprintf(stderr,
                 "cairn: warning: %s %s: its points lie in a plane%s: a registration pins only the motion across it, not a slide or a "
                 "turn within it\n",
                 role.c_str(), path.c_str(), across);
  }
  return std::move(clean.points);
}

void AddRegister(CLI::App& app) {
  static std::string source, target, guess;
  static bool json = false, verify = false;
  static registration::GicpOptions o;
  static registration::VerificationOptions vo;
  auto* cmd = app.add_subcommand("register", "GICP: the transform T_target_source that maps SOURCE points into TARGET's frame");
  cmd->add_option("SOURCE", source, "point cloud (.pcd, .ply or KITTI .bin)")->required();
  cmd->add_option("TARGET", target, "point cloud (.pcd, .ply or KITTI .bin)")->required();
  cmd->add_option("--guess", guess, "initial T_target_source as x,y,z,roll,pitch,yaw [m, deg]");
  cmd->add_option("--voxel", o.voxel_m, "voxel size [m]")->capture_default_str()->check(CLI::Range(0.01, 10.0));
  cmd->add_option("--max-correspondence", o.max_correspondence_m, "correspondence distance [m]")->capture_default_str()->check(CLI::Range(0.01, 100.0));
  cmd->add_option("--coarse-voxel", o.coarse_voxel_m, "voxel of a first coarse pass [m], 0: none")->capture_default_str()->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--iterations", o.max_iterations, "iterations at most per pass")->capture_default_str()->check(CLI::Range(1, 1000));
  cmd->add_option("--threads", o.threads, "worker threads, 0: all cores")->capture_default_str()->check(CLI::Range(0, 256));
  cmd->add_flag("--verify", verify, "also run the loop-closure gates (inliers, fitness, bidirectional agreement)");
  cmd->add_option("--min-inlier-ratio", vo.min_inlier_ratio, "--verify: inlier ratio gate")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--max-fitness", vo.max_fitness_m2, "--verify: fitness gate [m^2]")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->callback([] {
    Eigen::Isometry3d T_guess = Eigen::Isometry3d::Identity();
    if (!guess.empty()) {
      std::vector<double> v;
      std::stringstream ss(guess);
      for (std::string tok; std::getline(ss, tok, ',');) {
        char* end = nullptr;
        v.push_back(std::strtod(tok.c_str(), &end));
        if (tok.empty() || *end != '\0' || !std::isfinite(v.back())) throw Failure("--guess '" + guess + "': '" + tok + "' is not a number", 2);
      }
      if (v.size() != 6) throw Failure("--guess '" + guess + "': expected x,y,z,roll,pitch,yaw", 2);
      const double d = M_PI / 180.0;
      T_guess.linear() = (Eigen::AngleAxisd(v[5] * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(v[4] * d, Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(v[3] * d, Eigen::Vector3d::UnitX()))
                             .toRotationMatrix();
      T_guess.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    const registration::Points src = LoadPoints(source, "SOURCE");
    const registration::Points tgt = LoadPoints(target, "TARGET");
    const auto t0 = std::chrono::steady_clock::now();
    registration::RegistrationResult r;
    std::optional<registration::LoopVerdict> verdict;
    if (verify) {
      const registration::PreparedScan t(tgt, o), s(src, o);
      registration::LoopCandidate c;  // no descriptor here: its gate passes at distance 0
      c.T_guess = T_guess;
      verdict = registration::VerifyLoop(t, s, c, o, vo);
      r = verdict->forward;
    } else {
      r = registration::Register(tgt, src, T_guess, o);
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const Eigen::Matrix4d M = r.T_target_source.matrix();
    if (json) {
      nlohmann::json rows = nlohmann::json::array();
      for (int i = 0; i < 4; ++i) rows.push_back({M(i, 0), M(i, 1), M(i, 2), M(i, 3)});
      nlohmann::json j = {{"T_target_source", rows}, {"converged", r.converged}, {"iterations", r.iterations},
                          {"fitness", r.fitness}, {"inliers", r.inliers}, {"inlier_ratio", r.inlier_ratio},
                          {"source_points", src.size()}, {"target_points", tgt.size()}, {"milliseconds", ms}};
      if (verdict) {
        j["verification"] = {{"accepted", verdict->accepted}, {"failed_gate", registration::GateName(verdict->failed)},
                             {"reason", verdict->reason}, {"disagreement_m", verdict->disagreement_m},
                             {"disagreement_deg", verdict->disagreement_deg}};
      }
      std::cout << Dump(j) << "\n";
      return;
    }
    std::printf("T_target_source =\n");
    for (int i = 0; i < 4; ++i) std::printf("  %12.8f %12.8f %12.8f %12.8f\n", M(i, 0), M(i, 1), M(i, 2), M(i, 3));
    std::printf("converged %s after %d iterations; fitness %.6f m^2; inliers %zu (%.1f%%); %.1f ms\n", r.converged ? "yes" : "NO",
                r.iterations, r.fitness, r.inliers, 100 * r.inlier_ratio, ms);
    if (verdict) {
      if (verdict->accepted) {
        std::printf("loop accepted: forward and backward agree within %.3f m, %.2f deg\n", verdict->disagreement_m, verdict->disagreement_deg);
      } else {
        std::printf("loop refused at the %s gate: %s\n", registration::GateName(verdict->failed), verdict->reason.c_str());
      }
    }
  });
}

// A scan file as an organized scan: organized PCDs as they are (rows x columns, NaN holes), a
// cloud with a ring field by its rings, anything else projected into the LiDAR model's range
// image by elevation.
place_recognition::OrganizedScan LoadScan(const std::string& path, const sim::LidarModel& lidar) {
  auto file = cloud_io::ReadCloud(path);
  if (!file) throw Failure(file.error(), 2);
  place_recognition::OrganizedScan s;
  if (file->height > 1 && static_cast<std::size_t>(file->width) * file->height == file->points.size()) {
    s.rows = file->height;
    s.cols = file->width;
    s.xyz = file->points;
    s.range.resize(s.xyz.size());
    for (std::size_t i = 0; i < s.xyz.size(); ++i) s.range[i] = s.xyz[i].allFinite() ? s.xyz[i].norm() : 0.0f;
  } else if (!file->ring.empty()) {
    auto by_ring = place_recognition::ProjectByRing(file->points, file->ring, lidar.rows(), lidar.columns);
    if (!by_ring) throw Failure(path + ": " + by_ring.error() + " (--lidar " + lidar.name + ")", 2);
    s = std::move(*by_ring);
  } else {
    s = place_recognition::ProjectToBeams(file->points, lidar.rows(), lidar.columns, lidar.elevation_deg.front(), lidar.elevation_deg.back());
  }
  if (auto ok = place_recognition::Validate(s); !ok) throw Failure(path + ": " + ok.error(), 2);
  return s;
}

void AddDescribe(CLI::App& app) {
  static std::string scan, other, method = "sga", lidar = "vlp16";
  static bool json = false;
  auto* cmd = app.add_subcommand("describe", "a scan's place descriptor (and its distance to a second scan's)");
  cmd->add_option("SCAN", scan, "organized PCD (cairn sim scan), or any cloud (.pcd, .ply, KITTI .bin) projected per --lidar")->required();
  cmd->add_option("OTHER", other, "a second scan: print the distance between the two");
  cmd->add_option("--method", method, "sga, sc++, iris or an SGA variant")
      ->capture_default_str()
      ->check(CLI::IsMember({"sga", "sc++", "iris", "sga-range", "sga-mixed", "sga-single", "sga-ringkey"}));
  cmd->add_option("--lidar", lidar, "range-image geometry for unorganized clouds: vlp16, hdl32, hdl64, os0-128, os1-64, os1-128, or rows:fov_up_deg:fov_down_deg[:cols]")
      ->capture_default_str()
      ->check(LidarCheck());
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->callback([] {
    const sim::LidarModel model = *sim::LidarPreset(lidar);  // checked by LidarCheck
    const auto m = place_recognition::MakeDescriptor(method);
    nlohmann::json j = {{"method", method}, {"wire_bytes", m->WireBytes()}};
    auto describe = [&](const std::string& path, const char* role) {
      const place_recognition::OrganizedScan s = LoadScan(path, model);
      const auto t0 = std::chrono::steady_clock::now();
      place_recognition::Descriptor d = m->Describe(s);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      nlohmann::json e = {{"file", path}, {"rows", s.rows}, {"cols", s.cols}, {"returns", s.returns()}, {"milliseconds", ms},
                          {"key", d.key}};
      if (method.rfind("sga", 0) == 0) {
        const auto& sga = static_cast<const place_recognition::SgaDescriptor&>(*m);
        const place_recognition::SaliencyResult sr = place_recognition::Saliency(s, sga.options());
        e["peak_column"] = sr.peak;
        e["second_peak_column"] = sr.second_peak;
        e["peak_ratio"] = sr.ratio;
        e["second_alignment"] = !d.alternate_data.empty();
      }
      j[role] = e;
      return d;
    };
    const place_recognition::Descriptor a = describe(scan, "scan");
    std::optional<double> distance;
    if (!other.empty()) distance = m->Distance(a, describe(other, "other"));
    if (distance) j["distance"] = *distance;
    if (json) {
      std::cout << Dump(j) << "\n";
      return;
    }
    for (const char* role : {"scan", "other"}) {
      if (!j.contains(role)) continue;
      const auto& e = j[role];
      std::printf("%s: %d x %d, %zu returns; %s in %.2f ms, %zu B on the wire\n", e["file"].get<std::string>().c_str(), e["rows"].get<int>(),
                  e["cols"].get<int>(), e["returns"].get<std::size_t>(), method.c_str(), e["milliseconds"].get<double>(), m->WireBytes());
      if (e.contains("peak_column")) {
        std::printf("  saliency peak at column %d; runner-up %d at %.2f of the peak -> %s\n", e["peak_column"].get<int>(),
                    e["second_peak_column"].get<int>(), e["peak_ratio"].get<double>(),
                    e["second_alignment"].get<bool>() ? "a second alignment is kept" : "one alignment");
      }
    }
    if (distance) std::printf("distance %.4f (0: identical)\n", *distance);
  });
}

// Each gate of registration::VerifyLoop in its order, with what it measured and its limit: passed
// before the gate that refused, that one failed, the rest not run.
nlohmann::json Gates(const mapper::LoopCheck& c, const registration::VerificationOptions& o) {
  using registration::Gate;
  const registration::LoopVerdict& v = c.verdict;
  const auto verdict = [&](Gate g) {
    if (v.accepted || (v.failed != Gate::kNone && static_cast<int>(g) < static_cast<int>(v.failed))) return "pass";
    return g == v.failed ? "fail" : "not run";
  };
  const bool registered = v.failed != Gate::kDescriptor && v.forward.iterations > 0;
  const auto both = [&](auto field) {
    nlohmann::json j = {{"forward", registered ? nlohmann::json(field(v.forward)) : nlohmann::json(nullptr)}};
    j["backward"] = v.backward ? nlohmann::json(field(*v.backward)) : nlohmann::json(nullptr);
    return j;
  };
  nlohmann::json gates = nlohmann::json::array();
  gates.push_back({{"gate", "descriptor"}, {"value", c.descriptor_distance}, {"limit", o.max_descriptor_distance}, {"verdict", verdict(Gate::kDescriptor)}});
  gates.push_back({{"gate", "converged"}, {"iterations", both([](const registration::RegistrationResult& r) { return r.iterations; })},
                   {"value", both([](const registration::RegistrationResult& r) { return r.converged; })}, {"verdict", verdict(Gate::kConverged)}});
  gates.push_back({{"gate", "inliers"}, {"value", both([](const registration::RegistrationResult& r) { return r.inlier_ratio; })},
                   {"limit", o.min_inlier_ratio}, {"verdict", verdict(Gate::kInliers)}});
  gates.push_back({{"gate", "fitness"}, {"value", both([](const registration::RegistrationResult& r) { return r.fitness; })},
                   {"limit", o.max_fitness_m2}, {"verdict", verdict(Gate::kFitness)}});
  const bool ran5 = v.backward && (v.accepted || v.failed == Gate::kBidirectional || v.failed == Gate::kOdometry);
  gates.push_back({{"gate", "bidirectional"},
                   {"value", ran5 ? nlohmann::json({{"m", v.disagreement_m}, {"deg", v.disagreement_deg}}) : nlohmann::json(nullptr)},
                   {"limit", {{"m", o.max_disagreement_m}, {"deg", o.max_disagreement_deg}}},
                   {"verdict", o.bidirectional ? verdict(Gate::kBidirectional) : "not run"}});
  gates.push_back({{"gate", "odometry"}, {"value", nullptr}, {"limit", o.max_odometry_chi2}, {"verdict", "not run"},
                   {"why", "no predicted relative pose: the two scans' frames are not tied"}});
  return gates;
}

void AddLoop(CLI::App& app) {
  static std::string query, candidate, method = "sga", lidar = "vlp16";
  static bool json = false, no_flip = false;
  auto* cmd = app.add_subcommand("loop", "the loop pipeline on two scans: descriptor distance and yaw, GICP from that yaw, every gate, the verdict");
  cmd->add_option("QUERY", query, "organized PCD (cairn sim scan), or any cloud (.pcd, .ply, KITTI .bin) projected per --lidar")->required();
  cmd->add_option("CANDIDATE", candidate, "the same kinds; the loop maps its points into QUERY's frame")->required();
  cmd->add_option("--method", method, "sga, sc++, iris or an SGA variant (the yaw comes from SGA's alignment; the others start GICP at no rotation)")
      ->capture_default_str()
      ->check(CLI::IsMember(place_recognition::DescriptorNames()));
  cmd->add_option("--lidar", lidar, "range-image geometry for unorganized clouds: vlp16, hdl32, hdl64, os0-128, os1-64, os1-128, or rows:fov_up_deg:fov_down_deg[:cols]")
      ->capture_default_str()
      ->check(LidarCheck());
  cmd->add_flag("--no-flip", no_flip, "register from the descriptors' yaw only, as the mapper does by default (else also from that yaw turned by 180 deg when the first is refused)");
  cmd->add_flag("--json", json, "one JSON object instead of text");
  cmd->callback([] {
    const sim::LidarModel model = *sim::LidarPreset(lidar);  // checked by LidarCheck
    const place_recognition::OrganizedScan q = LoadScan(query, model), c = LoadScan(candidate, model);
    mapper::MapperConfig config;
    config.descriptor = method;
    config.flip_untied_yaw = !no_flip;
    const auto t0 = std::chrono::steady_clock::now();
    const auto check = mapper::CheckLoop(q, c, config);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!check) throw Failure(check.error(), 2);
    const registration::LoopVerdict& v = check->verdict;
    const Eigen::Matrix4d M = v.forward.T_target_source.matrix();
    const double yaw_deg = check->yaw_rad ? *check->yaw_rad * 180 / M_PI : NAN;
    if (json) {
      nlohmann::json rows = nlohmann::json::array();
      for (int i = 0; i < 4; ++i) rows.push_back({M(i, 0), M(i, 1), M(i, 2), M(i, 3)});
      const nlohmann::json j = {{"accepted", v.accepted},
                                {"method", method},
                                {"T_query_candidate", rows},
                                {"descriptor_distance", check->descriptor_distance},
                                {"yaw_deg", check->yaw_rad ? nlohmann::json(yaw_deg) : nlohmann::json(nullptr)},
                                {"registrations", check->tries},
                                {"flipped", check->tries > 1},
                                {"gates", Gates(*check, config.verify)},
                                {"failed_gate", v.accepted ? nlohmann::json(nullptr) : nlohmann::json(registration::GateName(v.failed))},
                                {"reason", v.reason},
                                {"query", {{"file", query}, {"returns", q.returns()}, {"points", check->query_points}}},
                                {"candidate", {{"file", candidate}, {"returns", c.returns()}, {"points", check->candidate_points}}},
                                {"milliseconds", ms}};
      std::cout << Dump(j) << "\n";
      return;
    }
    std::printf("%s: %zu returns, %zu points to register\n", query.c_str(), q.returns(), check->query_points);
    std::printf("%s: %zu returns, %zu points to register\n", candidate.c_str(), c.returns(), check->candidate_points);
    std::printf("%s distance %.4f (gate %.2f)", method.c_str(), check->descriptor_distance, config.verify.max_descriptor_distance);
    if (check->yaw_rad) std::printf(", yaw from the alignment %.1f deg", yaw_deg);
    if (check->tries > 1) std::printf("; refused from it, registered again from it turned by 180 deg");
    std::printf("\n");
    if (v.failed != registration::Gate::kDescriptor) {
      std::printf("T_query_candidate =\n");
      for (int i = 0; i < 4; ++i) std::printf("  %12.8f %12.8f %12.8f %12.8f\n", M(i, 0), M(i, 1), M(i, 2), M(i, 3));
      std::printf("GICP %s after %d iterations; fitness %.4f m^2; inlier ratio %.2f\n", v.forward.converged ? "converged" : "did NOT converge",
                  v.forward.iterations, v.forward.fitness, v.forward.inlier_ratio);
    }
    if (v.accepted) {
      std::printf("loop accepted (forward and backward agree within %.3f m, %.2f deg); %.0f ms\n", v.disagreement_m, v.disagreement_deg, ms);
    } else {
      std::printf("loop refused at the %s gate: %s; %.0f ms\n", registration::GateName(v.failed), v.reason.c_str(), ms);
    }
  });
}

// The scans of a sequence folder (its velodyne/ subfolder where it has one, as KITTI's do): every
// .bin, .pcd and .ply file, in name order.
std::vector<std::string> SequenceScans(const std::string& dir) {
  namespace fs = std::filesystem;
  fs::path folder = dir;
  if (fs::is_directory(folder / "velodyne")) folder /= "velodyne";
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw Failure(dir + ": not a folder", 2);
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(folder)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".bin" || ext == ".pcd" || ext == ".ply")) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Failure(folder.string() + ": no scans (.bin, .pcd, .ply)", 2);
  return files;
}

void AddRecall(CLI::App& app) {
  static std::string dir, poses_path, times_path, lidar = "vlp16", svg;
  static std::vector<std::string> methods;
  static double radius = 10, exclusion = 30, rate_hz = 10;
  static bool json = false;
  auto* cmd = app.add_subcommand("recall", "AR@1 / AR@1% of the place descriptors on a folder of scans with KITTI-format poses (one session, KITTI style)");
  cmd->add_option("SEQUENCE_DIR", dir, "the scans (.bin, .pcd, .ply; in its velodyne/ subfolder if it has one), in name order")->required();
  cmd->add_option("--poses", poses_path, "KITTI poses, a 3x4 [R|t] per line, one per scan (default: SEQUENCE_DIR/poses.txt)");
  cmd->add_option("--times", times_path, "a time per scan [s], one per line (default: the scans --rate apart)");
  cmd->add_option("--rate", rate_hz, "scans per second when there is no --times file")->capture_default_str()->check(CLI::Range(0.01, 1000.0));
  cmd->add_option("--lidar", lidar, "range-image geometry for unorganized clouds: vlp16, hdl32, hdl64, os0-128, os1-64, os1-128, or rows:fov_up_deg:fov_down_deg[:cols]")
      ->capture_default_str()
      ->check(LidarCheck());
  cmd->add_option("--method", methods, "descriptors to run (repeatable; default: every one, the mapper's default among them)")
      ->check(CLI::IsMember(place_recognition::DescriptorNames()));
  cmd->add_option("--radius", radius, "a revisit lies within this of the query [m]")->capture_default_str()->check(CLI::Range(0.1, 1000.0));
  cmd->add_option("--exclusion", exclusion, "a revisit is at least this much older than the query [s]")->capture_default_str()->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--svg", svg, "also write an AR@1 chart (SVG)");
  cmd->add_flag("--json", json, R"(one JSON object: {"default", "queries", "methods": {NAME: {"ar1", "ar1_pct"}}})");
  cmd->callback([] {
    const sim::LidarModel model = *sim::LidarPreset(lidar);  // checked by LidarCheck
    const std::vector<std::string> files = SequenceScans(dir);
    const std::string poses_file = poses_path.empty() ? (std::filesystem::path(dir) / "poses.txt").string() : poses_path;
    const auto poses = geometry::ReadKittiPoses(poses_file);
    if (!poses) throw Failure("--poses: " + poses.error(), 2);
    if (poses->size() != files.size()) {
      throw Failure(poses_file + ": " + std::to_string(poses->size()) + " poses for " + std::to_string(files.size()) + " scans", 2);
    }
    std::vector<double> stamps;
    if (!times_path.empty()) {
      std::ifstream in(times_path);
      if (!in) throw Failure("--times " + times_path + ": cannot open", 2);
      for (std::string token; in >> token;) {
        char* end = nullptr;
        const double t = std::strtod(token.c_str(), &end);
        if (*end != '\0' || !std::isfinite(t)) throw Failure("--times " + times_path + ": '" + token + "' is not a time", 2);
        stamps.push_back(t);
      }
      if (stamps.size() != files.size()) {
        throw Failure("--times " + times_path + ": " + std::to_string(stamps.size()) + " times for " + std::to_string(files.size()) + " scans", 2);
      }
    } else {
      for (std::size_t i = 0; i < files.size(); ++i) stamps.push_back(static_cast<double>(i) / rate_hz);
    }
    std::vector<place_recognition::OrganizedScan> scans;
    std::vector<Eigen::Vector3d> positions;
    for (std::size_t i = 0; i < files.size(); ++i) {
      scans.push_back(LoadScan(files[i], model));
      positions.push_back((*poses)[i].translation());
      if (!json && (i + 1) % 100 == 0) std::fprintf(stderr, "recall: %zu of %zu scans read\n", i + 1, files.size());
    }
    recall::RecallOptions o;
    o.methods = methods.empty() ? place_recognition::DescriptorNames() : methods;
    o.revisit_radius_m = radius;
    o.exclusion_s = exclusion;
    const std::string fallback = mapper::MapperConfig{}.descriptor;
    const auto report = recall::RecallOnSequence(scans, positions, stamps, lidar, o);
    if (!report) throw Failure(report.error(), 2);
    if (!svg.empty()) std::ofstream(svg) << recall::RecallChart(*report);
    if (json) {
      nlohmann::json by = nlohmann::json::object();
      for (const auto& row : report->rows) by[row.method] = {{"ar1", row.ar1}, {"ar1_pct", row.ar1pct}};
      const std::size_t queries = report->rows.empty() ? 0 : report->rows.front().queries;
      std::cout << Dump({{"default", fallback}, {"queries", queries}, {"scans", scans.size()}, {"methods", by}}) << "\n";
      return;
    }
    std::printf("%zu scans, %zu queries with a revisit (within %.1f m, at least %.0f s older)\n", scans.size(),
                report->rows.empty() ? 0 : report->rows.front().queries, radius, exclusion);
    std::printf("%s", recall::FormatTable(*report).c_str());
    std::printf("(the mapper's descriptor: %s)\n", fallback.c_str());
  });
}

}  // namespace

void AddLocalizationCommands(CLI::App& app, Context&) {
  AddPgo(app);
  AddAte(app);
  AddRegister(app);
  AddDescribe(app);
  AddLoop(app);
  AddRecall(app);
}

}  // namespace cairn::cli
