// cairn-mapping over real DDS with cairn-sim and cairn-radio on the lockstep clock: two robots
// start near each other and drive the same road, so inter-robot loops are detected, verified
// and broadcast through the radio; a mapping service killed with SIGKILL and started again on
// its store recovers every keyframe; bad sensor input is refused and counted.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <thread>

#include "cairn/geometry/trajectory.hpp"
#include "cairn/mesh/clock.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/mesh/rpc.hpp"
#include "cairn/rpc.reflect.hpp"
#include "cairn/store/record_store.hpp"
#include "cairn/wire/sample.hpp"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "nav_msgs/msg/Path.reflect.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"
#include "support/mesh_env.hpp"
#include "support/process.hpp"

namespace cairn::mesh {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr std::int64_t kTick = 100'000'000;

// The ring yard of the mapper test as a world file: an off-centre block, buildings outside.
std::string WriteWorld(const fs::path& dir) {
  std::ofstream f(dir / "ring.yaml");
  f << "name: ring\nbounds: [[-40, -40], [40, 40]]\nboxes:\n";
  f << "  - {center: [-2, 1, 2], size: [16, 18, 4], material: building}\n";
  f << "  - {center: [7.5, -6, 1.5], size: [4, 6, 3], yaw: 0.3, material: building}\n";
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-36, 36), size(1.5, 6), height(1, 6), yaw(0, 3);
  for (int n = 0; n < 43;) {
    const double x = u(rng), y = u(rng);
    if (std::max(std::abs(x), std::abs(y)) < 21) continue;
    const double h = height(rng);
    f << "  - {center: [" << x << ", " << y << ", " << h / 2 << "], size: [" << size(rng) << ", " << size(rng) << ", " << h
      << "], yaw: " << yaw(rng) << ", material: building}\n";
    ++n;
  }
  f << "spawns: [[-15, -15, 0], [-11, -15, 0]]\n";
  return (dir / "ring.yaml").string();
}

class MappingHarness {
 public:
  explicit MappingHarness(std::vector<std::string> sim_flags = {}) : dir_(fs::temp_directory_path() / testing::UniqueName("mapping")) {
    fs::remove_all(dir_);  // no store of an earlier run
    fs::create_directories(dir_);
    world_ = WriteWorld(dir_);
    std::vector<std::string> sim = {testing::BinaryPath("cairn-sim"), "--world", "file", "--file", world_, "--robots", "r1,r2", "--seed", "3"};
    sim.insert(sim.end(), sim_flags.begin(), sim_flags.end());
    sim_ = Start(sim, "sim");
    radio_ = Start({testing::BinaryPath("cairn-radio"), "--robots", "r1,r2", "--seed", "3"}, "radio");
    for (const char* r : {"r1", "r2"}) StartMapping(r);
    p_ = std::make_unique<Participant>(testing::TestDomain(), "harness");
    clock_ = std::make_unique<ClockSource>(*p_, ClockConfig{kTick, true, 1.0});
    for (const char* r : {"r1", "r2"}) {
      plans_[r] = std::make_unique<Writer<nav_msgs_msg_dds__Path_>>(*p_, RosTopic(r, "plan"), QosProfile::kReliableState);
      trajectories_[r] = std::make_unique<Reader<nav_msgs_msg_dds__Path_>>(*p_, RosTopic(r, "trajectory"), QosProfile::kReliableState);
      truth_readers_[r] = std::make_unique<Reader<nav_msgs_msg_dds__Odometry_>>(*p_, EvalTopic(r, "ground_truth"), QosProfile::kSensorStream);
      odom_readers_[r] = std::make_unique<Reader<nav_msgs_msg_dds__Odometry_>>(*p_, RosTopic(r, "odom"), QosProfile::kSensorStream);
    }
    bad_points_ = std::make_unique<Writer<sensor_msgs_msg_dds__PointCloud2_>>(*p_, RosTopic("r1", "points"), QosProfile::kSensorStream);
  }

  std::unique_ptr<testing::ChildProcess> Start(std::vector<std::string> argv, const std::string& name) {
    return std::make_unique<testing::ChildProcess>(std::move(argv), (dir_ / (name + ".log")).string());
  }
  void StartMapping(const std::string& robot) {
    mapping_[robot] = Start({testing::BinaryPath("cairn-mapping"), "--robot", robot, "--team", "r1,r2", "--store", Store(robot)},
                            robot + "-mapping-" + std::to_string(++starts_[robot]));
  }
  std::string Store(const std::string& robot) const { return (dir_ / (robot + ".db")).string(); }
  std::string Log(const std::string& name) const {
    std::ifstream f(dir_ / (name + ".log"));
    return std::string(std::istreambuf_iterator<char>(f), {});
  }

  bool Ready() {
    if (!clock_->WaitForMembers({"sim", "radio", "r1/mapping", "r2/mapping"}, 60s)) return false;
    for (auto& [r, w] : plans_) {
      if (!w->WaitForReaders(1, 10s)) return false;
    }
    // The bad scan goes best-effort: sent before r1's mapping has matched this writer, it would
    // be lost (and never refused) on a loaded machine.
    return bad_points_->WaitForReaders(1, 10s);
  }

  void Plan(const std::string& robot, std::vector<std::pair<double, double>> pts) {
    wire::Owned<nav_msgs_msg_dds__Path_> path;
    wire::SetString(path->header.frame_id, "world");
    path->header.stamp.sec = static_cast<std::int32_t>(++plan_id_);
    auto poses = wire::Resize(path->poses, static_cast<std::uint32_t>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) poses[i].pose.position = {pts[i].first, pts[i].second, 0.0};
    ASSERT_TRUE(plans_[robot]->Write(*path).ok());
  }

  /// Runs `ticks` lockstep ticks, keeping the ground truth and odometry.
  bool Drive(int ticks) {
    for (int k = 0; k < ticks;) {
      const auto step = clock_->Advance(10s);
      if (step.complete) {
        ++k;
        Collect();
        continue;
      }
      std::string waiting;
      for (const auto& w : step.waiting_for) waiting += w + " ";
      ADD_FAILURE() << "tick " << step.tick << " stalled waiting for [" << waiting << "]; logs in " << dir_;
      return false;
    }
    return true;
  }

  std::map<std::string, double> Metrics(const std::string& robot) {
    RpcClient client(*p_, robot + "/mapping");
    wire::Owned<cairn_rpc_MetricsRequest> req;
    wire::Owned<cairn_rpc_MetricsReply> rep;
    std::map<std::string, double> out;
    const Status st = client.Call("Metrics", *req, rep, 10s);
    EXPECT_TRUE(st.ok()) << st.ToString();
    for (const auto& c : wire::Elements(rep->counters)) out[std::string(wire::View(c.name))] = c.value;
    return out;
  }

  void Collect() {
    auto pose = [](const nav_msgs_msg_dds__Odometry_& o) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      const auto& p = o.pose.pose;
      T.linear() = Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z).normalized().toRotationMatrix();
      T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
      return geometry::StampedPose{o.header.stamp.sec + o.header.stamp.nanosec * 1e-9, T};
    };
    for (auto& [r, reader] : truth_readers_) reader->Take([&](const nav_msgs_msg_dds__Odometry_& o, const dds_sample_info_t&) { truth_[r].push_back(pose(o)); });
    for (auto& [r, reader] : odom_readers_) reader->Take([&](const nav_msgs_msg_dds__Odometry_& o, const dds_sample_info_t&) { odom_[r].push_back(pose(o)); });
  }

  /// The last published trajectory estimate.
  geometry::Trajectory Estimate(const std::string& robot) {
    trajectories_[robot]->Take([&](const nav_msgs_msg_dds__Path_& p, const dds_sample_info_t&) {
      estimate_[robot].clear();
      for (const auto& ps : wire::Elements(p.poses)) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = Eigen::Quaterniond(ps.pose.orientation.w, ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z).normalized().toRotationMatrix();
        T.translation() = Eigen::Vector3d(ps.pose.position.x, ps.pose.position.y, ps.pose.position.z);
        estimate_[robot].push_back({ps.header.stamp.sec + ps.header.stamp.nanosec * 1e-9, T});
      }
      last_length_[robot] = p.poses._length;
    });
    return estimate_[robot];
  }

  /// ATE of the estimate and of the odometry at the estimate's keyframes.
  std::pair<double, double> Ate(const std::string& robot) {
    const geometry::Trajectory est = Estimate(robot);
    geometry::Trajectory odom_at_keyframes;
    for (const auto& e : est) {
      for (const auto& o : odom_[robot]) {
        if (std::abs(o.t - e.t) < 1e-6) odom_at_keyframes.push_back(o);
      }
    }
    const auto a = geometry::AbsoluteTrajectoryError(truth_[robot], est, 1e-3);
    const auto b = geometry::AbsoluteTrajectoryError(truth_[robot], odom_at_keyframes, 1e-3);
    EXPECT_TRUE(a.ok() && b.ok()) << (a.ok() ? "" : a.error()) << (b.ok() ? "" : b.error());
    return {a.ok() ? a->rmse : 1e9, b.ok() ? b->rmse : 0};
  }

  std::size_t TrajectoryLength(const std::string& robot) {
    trajectories_[robot]->Take([&](const nav_msgs_msg_dds__Path_& p, const dds_sample_info_t&) { last_length_[robot] = p.poses._length; });
    return last_length_[robot];
  }

  void SendBadScan() {
    wire::Owned<sensor_msgs_msg_dds__PointCloud2_> c;  // no fields, no data
    c->height = 16;
    c->width = 1800;
    c->header.stamp.sec = 1;
    ASSERT_TRUE(bad_points_->Write(*c).ok());
  }

  fs::path dir_;
  std::string world_;
  std::unique_ptr<testing::ChildProcess> sim_, radio_;
  std::map<std::string, std::unique_ptr<testing::ChildProcess>> mapping_;
  std::map<std::string, int> starts_;
  std::unique_ptr<Participant> p_;
  std::unique_ptr<ClockSource> clock_;
  std::map<std::string, std::unique_ptr<Writer<nav_msgs_msg_dds__Path_>>> plans_;
  std::map<std::string, std::unique_ptr<Reader<nav_msgs_msg_dds__Path_>>> trajectories_;
  std::unique_ptr<Writer<sensor_msgs_msg_dds__PointCloud2_>> bad_points_;
  std::map<std::string, std::size_t> last_length_;
  std::map<std::string, std::unique_ptr<Reader<nav_msgs_msg_dds__Odometry_>>> truth_readers_, odom_readers_;
  std::map<std::string, geometry::Trajectory> truth_, odom_, estimate_;
  int plan_id_ = 0;
};

TEST(MappingService, LoopsAcrossTheRadioRecoveryAfterKillNineAndBadInput) {
  MappingHarness h;
  ASSERT_TRUE(h.Ready()) << "services did not join; logs in " << h.dir_;
  // Both along the south road and up the east side, r1 four metres behind r2.
  h.Plan("r1", {{-15, -15}, {15, -15}, {15, 10}});
  h.Plan("r2", {{-11, -15}, {15, -15}, {15, 15}});
  h.SendBadScan();
  ASSERT_TRUE(h.Drive(200));
  auto m1 = h.Metrics("r1"), m2 = h.Metrics("r2");
  EXPECT_GT(m1["keyframes"], 10);
  EXPECT_GT(m2["keyframes"], 10);
  EXPECT_GE(m1["loops_inter_verified"] + m2["loops_inter_verified"], 1) << "no inter-robot loop";
  EXPECT_GE(m1["loops_received"] + m2["loops_received"], 1) << "no loop came across the radio";
  EXPECT_EQ(m1["tied_r2"], 1);
  EXPECT_EQ(m2["tied_r1"], 1);
  EXPECT_GT(m1["graph_vertices_merged"], 0) << "the subgraphs did not fuse";
  EXPECT_EQ(m1["refused_input_scan"], 1) << "the bad scan was not refused exactly once";
  EXPECT_GT(h.TrajectoryLength("r1"), 10u);
  // kill -9 r1's mapping, start it again on its store: nothing is lost, and it goes on.
  const double before = m1["keyframes"];
  h.mapping_["r1"]->Signal(SIGKILL);
  ASSERT_EQ(h.mapping_["r1"]->Wait(10s) & 0x7f, SIGKILL);
  {
    auto store = store::RecordStore::Open(h.Store("r1"), "r1");
    ASSERT_TRUE(store.ok()) << store.error();
    EXPECT_GT((*store)->count(), static_cast<std::size_t>(3 * before));
  }
  h.StartMapping("r1");
  ASSERT_TRUE(h.clock_->WaitForMembers({"r1/mapping"}, 60s));
  ASSERT_TRUE(h.Drive(60));
  m1 = h.Metrics("r1");
  EXPECT_EQ(m1["recovered_keyframes"], before);
  EXPECT_GT(m1["keyframes"], before);
  EXPECT_EQ(m1["tied_r2"], 1) << "the recovered loops did not tie r2 again";
  EXPECT_NE(h.Log("r1-mapping-2").find("recovered"), std::string::npos);
}

// Both robots drive the whole ring road one behind the other, with odometry whose heading drifts
// (10x the default; scale error 0.2 %): the loops they find and share over the radio make both
// trajectory estimates better than their odometry.
TEST(MappingService, SharedLoopsImproveBothRobotsTrajectories) {
  MappingHarness h({"--drift-scale", "10", "--odom-scale-sigma", "0.002"});
  ASSERT_TRUE(h.Ready()) << "services did not join; logs in " << h.dir_;
  h.Plan("r1", {{-15, -15}, {15, -15}, {15, 15}, {-15, 15}, {-15, -8}});
  h.Plan("r2", {{-11, -15}, {15, -15}, {15, 15}, {-15, 15}, {-15, -11}});
  ASSERT_TRUE(h.Drive(1100));
  for (const char* r : {"r1", "r2"}) {
    const auto m = h.Metrics(r);
    EXPECT_GT(m.at("keyframes"), 80) << r;
    EXPECT_GT(m.at("loops_inter_verified") + m.at("loops_received"), 5) << r;
    const auto [est, odom] = h.Ate(r);
    std::printf("%s: ATE estimate %.3f m, odometry %.3f m, %.0f keyframes, %.0f loops verified, %.0f received\n", r, est, odom, m.at("keyframes"),
                m.at("loops_inter_verified") + m.at("loops_intra"), m.at("loops_received"));
    EXPECT_LT(est, 0.8 * odom) << r;
  }
}

TEST(MappingService, BadFlagsAndAnotherRobotsStoreAreRefused) {
  const auto dir = fs::temp_directory_path() / testing::UniqueName("mapping-flags");
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto r = testing::RunCommand({testing::BinaryPath("cairn-mapping"), "--robot", "r9", "--team", "r1,r2"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE((r.out + r.err).find("--robot 'r9' is not in --team"), std::string::npos) << r.out << r.err;
  const std::string db = (dir / "a.db").string();
  ASSERT_TRUE(store::RecordStore::Open(db, "r1").ok());
  r = testing::RunCommand({testing::BinaryPath("cairn-mapping"), "--robot", "r2", "--team", "r1,r2", "--store", db});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE((r.out + r.err).find("belongs to robot 'r1'"), std::string::npos) << r.out << r.err;
}

}  // namespace
}  // namespace cairn::mesh
