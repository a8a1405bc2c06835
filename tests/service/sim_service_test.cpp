// cairn-sim over DDS on the lockstep clock: two runs with the same seed publish byte-identical
// ground truth, odometry and scans; bad path commands are refused with a reason.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "cairn/mesh/clock.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/sim.reflect.hpp"
#include "cairn/wire/cdr.hpp"
#include "cairn/wire/sample.hpp"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "nav_msgs/msg/Path.reflect.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"
#include "support/mesh_env.hpp"
#include "support/process.hpp"

namespace cairn::mesh {
namespace {

using namespace std::chrono_literals;

constexpr std::int64_t kTick = 100'000'000;

std::uint64_t Fnv(std::uint64_t h, const std::vector<std::uint8_t>& bytes) {
  for (std::uint8_t b : bytes) h = (h ^ b) * 1099511628211ull;
  return h;
}

struct RunResult {
  std::uint64_t hash = 1469598103934665603ull;
  int truths = 0, odoms = 0, clouds = 0;
  double moved = 0;
};

class SimHarness {
 public:
  explicit SimHarness(const std::string& seed) {
    child_ = std::make_unique<testing::ChildProcess>(std::vector<std::string>{
        testing::BinaryPath("cairn-sim"), "--world", "urban", "--size", "S", "--robots", "r1,r2", "--seed", seed});
    p_ = std::make_unique<Participant>(testing::TestDomain(), "harness");
    clock_ = std::make_unique<ClockSource>(*p_, ClockConfig{kTick, true, 1.0});
    for (const char* r : {"r1", "r2"}) {
      truth_[r] = std::make_unique<Reader<nav_msgs_msg_dds__Odometry_>>(*p_, EvalTopic(r, "ground_truth"), QosProfile::kSensorStream);
      odom_[r] = std::make_unique<Reader<nav_msgs_msg_dds__Odometry_>>(*p_, RosTopic(r, "odom"), QosProfile::kSensorStream);
      points_[r] = std::make_unique<Reader<sensor_msgs_msg_dds__PointCloud2_>>(*p_, RosTopic(r, "points"), QosProfile::kSensorStream);
      plans_[r] = std::make_unique<Writer<nav_msgs_msg_dds__Path_>>(*p_, RosTopic(r, "plan"), QosProfile::kReliableState);
    }
  }

  bool Ready() {
    if (!clock_->WaitForMembers({"sim"}, 30s)) return false;
    for (auto& [r, w] : plans_) {
      if (!w->WaitForReaders(1, 10s)) return false;
    }
    return truth_["r1"]->WaitForWriters(1, 10s) && points_["r2"]->WaitForWriters(1, 10s);
  }

  void Plan(const std::string& robot, const std::string& frame, std::vector<std::pair<double, double>> pts) {
    wire::Owned<nav_msgs_msg_dds__Path_> path;
    wire::SetString(path->header.frame_id, frame);
    path->header.stamp.sec = 1;
    auto poses = wire::Resize(path->poses, static_cast<std::uint32_t>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) poses[i].pose.position = {pts[i].first, pts[i].second, 0.0};
    ASSERT_TRUE(plans_[robot]->Write(*path).ok());
  }

  /// Runs `ticks` ticks; after each, waits for both robots' ground truth of that tick.
  RunResult Drive(int ticks) {
    RunResult run;
    for (int k = 1; k <= ticks; ++k) {
      for (int attempt = 0; !clock_->Advance(5s).complete; ++attempt) {
        if (attempt > 3) {
          ADD_FAILURE() << "tick " << k << " did not complete";
          return run;
        }
      }
      const std::int64_t want = k * kTick;
      for (const char* r : {"r1", "r2"}) {
        std::int64_t seen = 0;
        const auto end = std::chrono::steady_clock::now() + 5s;
        while (seen < want && std::chrono::steady_clock::now() < end) {
          Collect(*truth_[r], run, run.truths, &seen);
          std::this_thread::sleep_for(200us);
        }
        Collect(*odom_[r], run, run.odoms, nullptr);
        points_[r]->Take([&](const sensor_msgs_msg_dds__PointCloud2_& c, const dds_sample_info_t&) {
          run.hash = Fnv(run.hash, *wire::Serialize(c));
          ++run.clouds;
        });
      }
    }
    return run;
  }

  ClockSource& clock() { return *clock_; }
  Participant& participant() { return *p_; }

 private:
  void Collect(Reader<nav_msgs_msg_dds__Odometry_>& reader, RunResult& run, int& count, std::int64_t* latest) {
    reader.Take([&](const nav_msgs_msg_dds__Odometry_& o, const dds_sample_info_t&) {
      const std::int64_t stamp = std::int64_t{o.header.stamp.sec} * 1'000'000'000 + o.header.stamp.nanosec;
      if (stamp == 0) return;  // the state published at start-up may or may not reach us
      run.hash = Fnv(run.hash, *wire::Serialize(o));
      ++count;
      run.moved = std::max(run.moved, std::abs(o.twist.twist.linear.x));
      if (latest) *latest = std::max(*latest, stamp);
    });
  }

  std::unique_ptr<testing::ChildProcess> child_;
  std::unique_ptr<Participant> p_;
  std::unique_ptr<ClockSource> clock_;
  std::map<std::string, std::unique_ptr<Reader<nav_msgs_msg_dds__Odometry_>>> truth_, odom_;
  std::map<std::string, std::unique_ptr<Reader<sensor_msgs_msg_dds__PointCloud2_>>> points_;
  std::map<std::string, std::unique_ptr<Writer<nav_msgs_msg_dds__Path_>>> plans_;
};

RunResult OneRun(const std::string& seed) {
  SimHarness h(seed);
  EXPECT_TRUE(h.Ready());
  // The urban-S deployment area is at x = +-1.5 on the first north-south road.
  h.Plan("r1", "world", {{1.5, -6}, {1.5, 20}});
  h.Plan("r2", "world", {{-1.5, -6}, {-1.5, -15}});
  std::this_thread::sleep_for(200ms);
  return h.Drive(40);
}

TEST(SimService, LockstepRunsWithTheSameSeedAreIdentical) {
  const RunResult a = OneRun("5");
  const RunResult b = OneRun("5");
  EXPECT_EQ(a.truths, 80);
  EXPECT_EQ(a.odoms, 80);
  EXPECT_EQ(a.clouds, 80);  // 10 Hz scans on 0.1 s ticks
  EXPECT_GT(a.moved, 0.3) << "the robots followed their paths";
  EXPECT_EQ(a.hash, b.hash);
  EXPECT_EQ(a.clouds, b.clouds);
  const RunResult c = OneRun("6");
  EXPECT_NE(a.hash, c.hash) << "another seed, other noise and drift";
}

TEST(SimService, BadPlansAreRefusedWithAReason) {
  SimHarness h("1");
  ASSERT_TRUE(h.Ready());
  Reader<cairn_sim_VehicleStatus> status(h.participant(), "cairn/sim/r1/status", QosProfile::kReliableState);
  h.Plan("r1", "moon", {{0, 0}, {5, 5}});
  std::this_thread::sleep_for(200ms);
  h.Drive(3);
  std::string reason;
  for (int i = 0; i < 100 && reason.empty(); ++i) {
    status.Take([&](const cairn_sim_VehicleStatus& s, const dds_sample_info_t&) {
      if (!wire::View(s.reason).empty()) reason = wire::View(s.reason);
    });
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_EQ(reason, "plan rejected: frame 'moon' (use world, map or r1/odom)");
}

TEST(SimService, BadFlagsAreRefused) {
  const auto r = testing::RunCommand({testing::BinaryPath("cairn-sim"), "--robots", "r1", "--world", "moon"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown world 'moon'"), std::string::npos) << r.out << r.err;
  const auto s = testing::RunCommand({testing::BinaryPath("cairn-sim"), "--robots", "r1", "--starts", "0,0"});
  EXPECT_EQ(s.exit_code, 2);
}

}  // namespace
}  // namespace cairn::mesh
