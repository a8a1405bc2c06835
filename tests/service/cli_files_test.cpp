// The `cairn` verbs that work on files (pgo, ate, register, describe, loop, recall): their output, and bad input as one-line errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cairn/cloud_io/cloud_io.hpp"
#include "cairn/geometry/trajectory.hpp"
#include "cairn/pose_graph/g2o.hpp"
#include "cairn/pose_graph/synthetic.hpp"
#include "support/process.hpp"

namespace cairn {
namespace {

using nlohmann::json;
using testing::BinaryPath;

// The timeout only guards against a hang: the quick paper bench takes ~35 s alone and twice that
// beside the rest of the suite on two cores, so the guard sits far above either.
testing::CommandResult Cairn(std::vector<std::string> args,
                             std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
  args.insert(args.begin(), BinaryPath("cairn"));
  return testing::RunCommand(std::move(args), timeout);
}

std::string Temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("cairn_clif_" + std::to_string(::getpid()) + "_" + name)).string();
}

void ExpectUsageError(const testing::CommandResult& r, const std::string& fragment) {
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_EQ(r.err.rfind("cairn: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
}

TEST(CliFiles, PgoOptimizesAndWritesTheGraph) {
  pose_graph::SyntheticOptions o;
  o.robots = 2;
  o.keyframes = 60;
  o.loops = 20;
  const auto s = pose_graph::MakeSyntheticGraph(o);
  const std::string in = Temp("in.g2o"), out = Temp("out.g2o");
  ASSERT_TRUE(pose_graph::WriteG2o(in, s.graph).ok());
  const auto r = Cairn({"pgo", in, "-o", out, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["nodes"], 120);
  EXPECT_LT(j["final_sesync"].get<double>(), 0.01 * j["initial_sesync"].get<double>());
  EXPECT_LT(j["final_cost"].get<double>(), j["initial_cost"].get<double>());
  EXPECT_TRUE(j["converged"].get<bool>());
  const auto written = pose_graph::ReadG2o(out);
  ASSERT_TRUE(written.ok()) << written.error();
  EXPECT_NEAR(pose_graph::SeSyncObjective(written->graph, written->graph.nodes), j["final_sesync"].get<double>(),
              1e-6 * j["final_sesync"].get<double>());
  const auto text = Cairn({"pgo", in});
  ASSERT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("SE-Sync objective"), std::string::npos);
  std::filesystem::remove(in);
  std::filesystem::remove(out);
}

// An information matrix that is not positive definite (z against roll): repaired with a warning
// naming the count and the line, counted in --json; --strict refuses the file at that line.
TEST(CliFiles, PgoRepairsAnIndefiniteInformationOrRefusesItWithStrict) {
  const std::string in = Temp("indefinite.g2o");
  {
    std::ofstream f(in);
    f << "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\nVERTEX_SE3:QUAT 2 2 0 0 0 0 0 1\n"
      << "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 100 0 0 0 0 0 100 0 0 0 0 10 50 0 0 10 0 0 10 0 10\n"
      << "EDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1 100 0 0 0 0 0 100 0 0 0 0 100 0 0 0 10 0 0 10 0 10\n";
  }
  const auto r = Cairn({"pgo", in, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["repaired_information"], 1);
  EXPECT_NE(r.err.find("information matrices not positive definite: 1 (the first at line 4)"), std::string::npos) << r.err;
  ExpectUsageError(Cairn({"pgo", in, "--strict"}), ":4: information matrix is not positive definite (smallest eigenvalue -40) (--strict)");
  std::filesystem::remove(in);
}

TEST(CliFiles, AtePrintsEvoStatistics) {
  geometry::Trajectory gt, est;
  for (int i = 0; i < 4; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(i, 0, 0);
    gt.push_back({10.0 + i, T});
    T.translation() += Eigen::Vector3d(0, i == 1 ? 3 : 0, i == 2 ? 4 : 0);
    est.push_back({10.0 + i, T});
  }
  const std::string a = Temp("gt.tum"), b = Temp("est.tum");
  ASSERT_TRUE(geometry::WriteTum(a, gt).ok());
  ASSERT_TRUE(geometry::WriteTum(b, est).ok());
  const auto r = Cairn({"ate", a, b, "--json", "--no-align"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["rmse"].get<double>(), 2.5, 1e-9);
  EXPECT_NEAR(j["median"].get<double>(), 1.5, 1e-9);
  EXPECT_EQ(j["pairs"], 4);
  const auto text = Cairn({"ate", a, a});
  ASSERT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("rmse\t0.000000"), std::string::npos) << text.out;
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// Two simulated scans 1.5 m and 3 degrees apart: register recovers the motion between them.
TEST(CliFiles, RegisterRecoversTheMotionBetweenTwoSimulatedScans) {
  const std::string a = Temp("a.pcd"), b = Temp("b.pcd");
  ASSERT_EQ(Cairn({"sim", "scan", "--world", "urban", "--seed", "3", "--pose", "2,0,0", "-o", a}).exit_code, 0);
  ASSERT_EQ(Cairn({"sim", "scan", "--world", "urban", "--seed", "3", "--pose", "3.5,0,0.05236", "-o", b}).exit_code, 0);
  const auto r = Cairn({"register", b, a, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  const auto& M = j["T_target_source"];
  EXPECT_NEAR(M[0][3].get<double>(), 1.5, 0.05);
  EXPECT_NEAR(M[1][3].get<double>(), 0.0, 0.05);
  EXPECT_NEAR(std::atan2(M[1][0].get<double>(), M[0][0].get<double>()), 0.05236, 0.005);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_GT(j["inlier_ratio"].get<double>(), 0.7);
  const auto text = Cairn({"register", b, a});
  ASSERT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("T_target_source ="), std::string::npos);
  ExpectUsageError(Cairn({"register", b, a, "--guess", "1,2,3"}), "--guess '1,2,3': expected x,y,z,roll,pitch,yaw");
  // The loop-closure gates: accepted from the identity guess, refused far from it.
  const auto ok = Cairn({"register", b, a, "--verify", "--json"});
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const json v = json::parse(ok.out)["verification"];
  EXPECT_TRUE(v["accepted"].get<bool>()) << v.dump();
  EXPECT_LT(v["disagreement_m"].get<double>(), 0.05);
  const auto bad = Cairn({"register", b, a, "--verify", "--guess", "12,-9,0,0,0,150"});
  ASSERT_EQ(bad.exit_code, 0) << bad.err;
  EXPECT_NE(bad.out.find("loop refused at the "), std::string::npos) << bad.out;
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// Clouds GICP cannot register (all on a line) are refused naming the shape; a flat one is
// registered with a warning that only the motion across its plane is pinned.
TEST(CliFiles, RegisterRefusesALineAndWarnsAboutAPlane) {
  const std::string line = Temp("line.ply"), plane = Temp("plane.ply"), plane2 = Temp("plane2.ply");
  std::vector<Eigen::Vector3f> on_line, on_plane, on_plane2;
  for (int i = 0; i < 1600; ++i) {
    on_line.emplace_back(0.01f * static_cast<float>(i), 0.0f, 0.0f);
    on_plane.emplace_back(0.1f * static_cast<float>(i % 40), 0.1f * static_cast<float>(i / 40), 0.0f);
    on_plane2.emplace_back(on_plane.back() + Eigen::Vector3f(0.05f, 0.0f, 0.02f));
  }
  ASSERT_TRUE(cloud_io::WritePly(line, on_line).ok());
  ASSERT_TRUE(cloud_io::WritePly(plane, on_plane).ok());
  ASSERT_TRUE(cloud_io::WritePly(plane2, on_plane2).ok());
  ExpectUsageError(Cairn({"register", line, plane}), "SOURCE " + line + ": its 1600 points lie on a line (principal spreads");
  const auto flat = Cairn({"register", plane2, plane, "--json"});
  ASSERT_EQ(flat.exit_code, 0) << flat.err;
  EXPECT_NE(flat.err.find("lie in a plane"), std::string::npos) << flat.err;
  EXPECT_NEAR(json::parse(flat.out)["T_target_source"][2][3].get<double>(), -0.02, 0.005);
  for (const auto& p : {line, plane, plane2}) std::filesystem::remove(p);
}

// Descriptors of organized scans from the simulator: the same place is near, another far.
TEST(CliFiles, DescribePrintsTheDescriptorAndTheDistance) {
  const std::string a = Temp("da.pcd"), b = Temp("db.pcd"), c = Temp("dc.pcd");
  ASSERT_EQ(Cairn({"sim", "scan", "--world", "urban", "--seed", "3", "--pose", "2,0,0", "-o", a}).exit_code, 0);
  ASSERT_EQ(Cairn({"sim", "scan", "--world", "urban", "--seed", "3", "--pose", "2.5,0.3,2.0", "-o", b}).exit_code, 0);
  ASSERT_EQ(Cairn({"sim", "scan", "--world", "urban", "--seed", "3", "--pose", "-30,25,0", "-o", c}).exit_code, 0);
  const auto near = Cairn({"describe", a, b, "--json"});
  ASSERT_EQ(near.exit_code, 0) << near.err;
  const json j = json::parse(near.out);
  EXPECT_EQ(j["scan"]["rows"].get<int>(), 16);
  EXPECT_EQ(j["scan"]["cols"].get<int>(), 1800);
  EXPECT_EQ(j["scan"]["key"].size(), 256u);
  EXPECT_EQ(j["wire_bytes"].get<int>(), 256);
  const auto far = Cairn({"describe", a, c, "--json"});
  ASSERT_EQ(far.exit_code, 0) << far.err;
  EXPECT_LT(j["distance"].get<double>(), json::parse(far.out)["distance"].get<double>());
  for (const char* method : {"sc++", "iris"}) {
    const auto r = Cairn({"describe", a, b, "--method", method});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("distance "), std::string::npos) << r.out;
  }
  ExpectUsageError(Cairn({"describe", a, "--method", "netvlad"}), "--method");
  ExpectUsageError(Cairn({"describe", "/nonexistent.pcd"}), "/nonexistent.pcd");
  for (const auto& f : {a, b, c}) std::filesystem::remove(f);
}

// `cairn loop` on two simulated scans of a reverse revisit (2 m apart, turned half a way round):
// closed with no guess, T_query_candidate the truth; on two real KITTI sweeps 16 m apart, refused
// at a gate with exit code 0; the gates listed in order, each with its verdict.
TEST(CliFiles, LoopClosesAReverseRevisitAndListsEveryGate) {
  const std::string a = Temp("la.pcd"), b = Temp("lb.pcd");
  ASSERT_EQ(Cairn({"sim", "scan", "--world", "urban", "--pose", "0,0,0", "-o", a}).exit_code, 0);
  ASSERT_EQ(Cairn({"sim", "scan", "--world", "urban", "--pose", "2,0.5,3.14159265", "-o", b}).exit_code, 0);
  const auto r = Cairn({"loop", a, b, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_TRUE(j["accepted"].get<bool>()) << j.dump();
  EXPECT_GT(std::abs(j["yaw_deg"].get<double>()), 170.0);
  const auto& T = j["T_query_candidate"];
  EXPECT_NEAR(T[0][3].get<double>(), 2.0, 0.1);
  EXPECT_NEAR(T[1][3].get<double>(), 0.5, 0.1);
  EXPECT_NEAR(T[0][0].get<double>(), -1.0, 1e-3);
  std::vector<std::string> names;
  for (const auto& g : j["gates"]) names.push_back(g["gate"]);
  EXPECT_EQ(names, (std::vector<std::string>{"descriptor", "converged", "inliers", "fitness", "bidirectional", "odometry"}));
  EXPECT_EQ(j["gates"][4]["verdict"], "pass");
  EXPECT_EQ(j["gates"][5]["verdict"], "not run");
  EXPECT_LE(j["descriptor_distance"].get<double>(), j["gates"][0]["limit"].get<double>());
  const auto text = Cairn({"loop", a, b});
  EXPECT_NE(text.out.find("loop accepted"), std::string::npos) << text.out;

  const std::string kitti = std::string(CAIRN_SOURCE_DIR) + "/data/real_scans/kitti00/velodyne/";
  const auto far = Cairn({"loop", kitti + "000000.bin", kitti + "000019.bin", "--lidar", "hdl64", "--json"});
  ASSERT_EQ(far.exit_code, 0) << far.err;
  const json f = json::parse(far.out);
  EXPECT_FALSE(f["accepted"].get<bool>());
  EXPECT_GT(f["query"]["returns"].get<int>(), 30000) << "of the 64 x 900 image";
  int failed = 0, not_run = 0;
  for (const auto& g : f["gates"]) {
    failed += g["verdict"] == "fail";
    not_run += g["verdict"] == "not run";
  }
  EXPECT_EQ(failed, 1) << f.dump();
  EXPECT_GE(not_run, 2);
  EXPECT_FALSE(f["reason"].get<std::string>().empty());
  ExpectUsageError(Cairn({"loop", a, b, "--lidar", "16:15"}), "expected rows:fov_up_deg:fov_down_deg[:cols]");
  ExpectUsageError(Cairn({"loop", a, "/nonexistent.pcd"}), "/nonexistent.pcd");
  for (const auto& p : {a, b}) std::filesystem::remove(p);
}

// `cairn recall` on a folder of scans: out along a street and back, 5 s apart (the way back's
// queries revisit the way out, at least 30 s older); every descriptor by default, the mapper's
// named as the default; the counts of poses and times checked against the scans.
TEST(CliFiles, RecallOnAFolderOfScansWithKittiPoses) {
  namespace fs = std::filesystem;
  const fs::path dir = Temp("sequence");
  fs::create_directories(dir / "velodyne");
  std::ofstream poses(dir / "poses.txt");
  int i = 0;
  for (int leg = 0; leg < 2; ++leg) {
    for (int k = 0; k < 9; ++k, ++i) {
      const double x = leg == 0 ? -16 + 4 * k : 16 - 4 * k, yaw = leg == 0 ? 0 : M_PI, c = std::cos(yaw), s = std::sin(yaw);
      char name[16];
      std::snprintf(name, sizeof name, "%04d.pcd", i);
      const std::string pose = std::to_string(x) + ",0," + std::to_string(yaw);
      ASSERT_EQ(Cairn({"sim", "scan", "--world", "urban", "--pose", pose, "-o", (dir / "velodyne" / name).string()}).exit_code, 0);
      poses << c << " " << -s << " 0 " << x << " " << s << " " << c << " 0 0 0 0 1 0\n";
    }
  }
  poses.close();
  const auto r = Cairn({"recall", dir.string(), "--rate", "0.2", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["default"], "sga");
  EXPECT_EQ(j["scans"].get<int>(), 18);
  EXPECT_GE(j["queries"].get<int>(), 5);
  for (const char* m : {"sga", "sc++", "iris"}) {
    ASSERT_TRUE(j["methods"].contains(m)) << j.dump();
    EXPECT_GE(j["methods"][m]["ar1"].get<double>(), 0.0);
    EXPECT_LE(j["methods"][m]["ar1"].get<double>(), j["methods"][m]["ar1_pct"].get<double>());
  }
  EXPECT_GE(j["methods"]["sga"]["ar1"].get<double>(), 0.5) << "reverse revisits of the same street";
  // 1 Hz: no scan is 30 s older than another, so no query.
  EXPECT_EQ(json::parse(Cairn({"recall", dir.string(), "--json", "--method", "sga", "--rate", "1"}).out)["queries"].get<int>(), 0);
  const auto text = Cairn({"recall", dir.string(), "--rate", "0.2", "--method", "sga"});
  EXPECT_NE(text.out.find("sequence"), std::string::npos) << text.out;
  {
    std::ofstream times(dir / "times.txt");
    times << "0\n5\nten\n";
  }
  ExpectUsageError(Cairn({"recall", dir.string(), "--times", (dir / "times.txt").string()}), "'ten' is not a time");
  {
    std::ofstream short_poses(dir / "short.txt");
    short_poses << "1 0 0 0 0 1 0 0 0 0 1 0\n";
  }
  ExpectUsageError(Cairn({"recall", dir.string(), "--poses", (dir / "short.txt").string()}), "1 poses for 18 scans");
  ExpectUsageError(Cairn({"recall", "/nonexistent"}), "/nonexistent: not a folder");
  fs::remove_all(dir);
}

TEST(CliFiles, BenchRecallPrintsTheTableAndWritesJsonAndSvg) {
  const std::string out = Temp("recall.json"), svg = Temp("recall.svg");
  const auto r = Cairn({"bench", "recall", "--scenario", "crossing", "--lidar", "vlp16", "--max-keyframes", "40", "-q", "--json", out,
                        "--svg", svg});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("crossing   vlp16"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("goal (SGA ahead of both baselines"), std::string::npos) << r.out;
  std::ifstream in(out);
  const json j = json::parse(in);
  ASSERT_EQ(j["rows"].size(), 3u);
  EXPECT_EQ(j["rows"][0]["method"], "sga");
  EXPECT_TRUE(std::filesystem::exists(svg));
  ExpectUsageError(Cairn({"bench", "recall", "--scenario", "moon"}), "--scenario");
  std::filesystem::remove(out);
  std::filesystem::remove(svg);
}

TEST(CliFiles, BenchPaperQuickWritesTheTrafficTableAndDenseSendsMore) {
  const std::string dir = Temp("paper");
  const auto r = Cairn({"bench", "paper", "--quick", "--table", "9", "--out", dir, "-q"}, std::chrono::seconds(400));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("Table IX"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Produced in"), std::string::npos) << r.out;
  for (const char* f : {"table9.md", "table9.csv", "table9.svg"}) EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  // The CSV's total row: dense sharing sends more than the sparse messages.
  std::ifstream csv(dir + "/table9.csv");
  std::string line, total;
  while (std::getline(csv, line)) {
    if (line.rfind("total,", 0) == 0) total = line;
  }
  ASSERT_FALSE(total.empty());
  const double ours = std::stod(total.substr(6)), dense = std::stod(total.substr(total.find(',', 6) + 1));
  EXPECT_GT(dense, 1.5 * ours) << total;
  ExpectUsageError(Cairn({"bench", "paper", "--table", "8x"}), "--table");
  ExpectUsageError(Cairn({"bench", "paper", "--drift-scale", "-1"}), "--drift-scale");
  std::filesystem::remove_all(dir);
}

TEST(CliFiles, BenchScaleWritesTheTableTheRunsAndTheCurves) {
  const std::string dir = Temp("scale");
  const auto r = Cairn({"bench", "scale", "--world", "open", "--size", "S", "--seeds", "2", "--limit", "6", "--out", dir, "-q"}, std::chrono::seconds(300));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // Six seconds cover no world to 90 %: no seed reaches the goal, and the goals are not met.
  EXPECT_NE(r.out.find("| open | mdvrp+loop | 0/2 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| no |"), std::string::npos) << r.out;
  for (const char* f : {"scale.md", "scale.csv", "scale_trials.csv", "coverage_open.svg"}) EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  std::ifstream trials(dir + "/scale_trials.csv");
  std::string line;
  int rows = -1;  // the header
  while (std::getline(trials, line)) ++rows;
  EXPECT_EQ(rows, 2);
  ExpectUsageError(Cairn({"bench", "scale", "--world", "moon"}), "--world");
  ExpectUsageError(Cairn({"bench", "scale", "--seeds", "0"}), "--seeds");
  std::filesystem::remove_all(dir);
}

// One fault of the schedule beside the same mission without it: completed, recovered, written.
TEST(CliFiles, BenchFaultsRunsAFaultBesideTheMissionWithoutIt) {
  const std::string dir = Temp("faults");
  const auto r = Cairn({"bench", "faults", "--seeds", "1", "--duration", "15", "--only", "kill allocator", "--out", dir},
                       std::chrono::seconds(300));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("kill:r1/allocator@5"), std::string::npos) << r.out;
  std::ifstream in(dir + "/faults.json");
  const json j = json::parse(in);
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["fault"], "kill allocator");
  EXPECT_EQ(j[0]["completed"], 1);
  ASSERT_EQ(j[0]["recover_s"].size(), 1u);
  EXPECT_LE(j[0]["recover_s"][0].get<double>(), 1.0) << j.dump();
  // A killed allocator holds no map: nothing the team made is missing at the end but the last
  // tick's messages.
  for (const char* what : {"keyframes", "deltas", "loops"}) EXPECT_LE(j[0]["not_held"][what].get<double>(), 3) << what << ": " << j.dump();
  EXPECT_EQ(j[0]["not_held"]["store_keyframes"].get<double>(), 0) << j.dump();
  ExpectUsageError(Cairn({"bench", "faults", "--only", "meteor"}), "--only");
  std::filesystem::remove_all(dir);
}

TEST(CliFiles, PlanTspPrintsTheTourWithTheFilesIds) {
  const std::string f = Temp("square.tsp");
  {
    std::ofstream out(f);
    out << "NAME : square\nTYPE : TSP\nDIMENSION : 5\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n"
           "1 0 0\n2 10 10\n3 10 0\n4 0 10\n5 5 -1\nEOF\n";
  }
  const auto r = Cairn({"plan", "tsp", f, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["length"].get<double>(), 40.0);  // 1-5-3-2-4: nint(5.099) twice, then three sides of 10
  EXPECT_EQ(j["tour"][0].get<int>(), 1);
  EXPECT_EQ(j["tour"].size(), 5u);
  EXPECT_TRUE(j["exact"].get<bool>());
  const auto path = Cairn({"plan", "tsp", f, "--start", "2", "--end", "4", "--json"});
  ASSERT_EQ(path.exit_code, 0) << path.err;
  const json p = json::parse(path.out);
  EXPECT_EQ(p["tour"].front().get<int>(), 2);
  EXPECT_EQ(p["tour"].back().get<int>(), 4);
  ExpectUsageError(Cairn({"plan", "tsp", f, "--end", "3"}), "--end needs --start");
  ExpectUsageError(Cairn({"plan", "tsp", f, "--start", "9"}), "the file has nodes 1..5");
  ExpectUsageError(Cairn({"plan", "tsp", "/nonexistent.tsp"}), "/nonexistent.tsp: cannot open the TSPLIB file");
  std::filesystem::remove(f);
}

TEST(CliFiles, PlanMtspAndMdvrpPrintRoutesWithTheFilesIds) {
  const std::string tsp = Temp("six.tsp"), cordeau = Temp("c.txt");
  {
    std::ofstream out(tsp);
    out << "NAME : six\nTYPE : TSP\nDIMENSION : 7\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n"
           "1 0 0\n2 10 0\n3 11 1\n4 -10 0\n5 -11 -1\n6 0 10\n7 1 11\nEOF\n";
  }
  const auto r = Cairn({"plan", "mtsp", tsp, "--robots", "3", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["routes"].size(), 3u);
  for (const auto& route : j["routes"]) {  // one pair of nearby nodes per salesman, closed at node 1
    EXPECT_EQ(route["nodes"].size(), 4u) << route.dump();
    EXPECT_EQ(route["nodes"].front().get<int>(), 1);
    EXPECT_EQ(route["nodes"].back().get<int>(), 1);
  }
  EXPECT_TRUE(j["exact"].get<bool>());
  {
    std::ofstream out(cordeau);  // 2 depots with 1 vehicle each (capacity 10), 4 customers of demand 5
    out << "2 1 4 2\n0 10\n0 10\n 1 10 0 0 5\n 2 11 0 0 5\n 3 -10 0 0 5\n 4 -11 0 0 5\n 5 9 0 0 0\n 6 -9 0 0 0\n";
  }
  const auto m = Cairn({"plan", "mdvrp", cordeau, "--json"});
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const json k = json::parse(m.out);
  EXPECT_NEAR(k["sum"].get<double>(), 2 * (1 + 1 + 2), 1e-9);  // each depot serves its side
  EXPECT_TRUE(k["unassigned"].empty());
  ExpectUsageError(Cairn({"plan", "mtsp", tsp, "--objective", "fastest"}), "--objective");
  ExpectUsageError(Cairn({"plan", "mdvrp", "/nonexistent.txt"}), "/nonexistent.txt: cannot open the Cordeau file");
  std::filesystem::remove(tsp);
  std::filesystem::remove(cordeau);
}

TEST(CliFiles, BadFilesAreUsageErrors) {
  ExpectUsageError(Cairn({"pgo", "/nonexistent.g2o"}), "/nonexistent.g2o: cannot open the g2o file");
  ExpectUsageError(Cairn({"ate", "/nonexistent.tum", "/nonexistent.tum"}), "cannot open the trajectory");
  const std::string bad = Temp("bad.g2o");
  { std::FILE* f = std::fopen(bad.c_str(), "w"); std::fputs("VERTEX_SE3:QUAT 0 1 2\n", f); std::fclose(f); }
  ExpectUsageError(Cairn({"pgo", bad}), ":1: vertex needs x y z qx qy qz qw");
  ExpectUsageError(Cairn({"pgo", bad, "--objective", "fast"}), "--objective");
  ExpectUsageError(Cairn({"register", "/nonexistent.ply", bad}), "SOURCE: /nonexistent.ply: cannot open the PLY file");
  ExpectUsageError(Cairn({"register", bad, bad}), "unknown point cloud format '.g2o'");
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace cairn
