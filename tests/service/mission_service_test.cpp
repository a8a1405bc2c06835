// Whole missions through the runner: the default mission to its time limit, results written,
// and a mission stopped from outside through its own service, with no process left behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <thread>

#include "cairn/mesh/rpc.hpp"
#include "cairn/mission.reflect.hpp"
#include "cairn/wire/sample.hpp"
#include "mission/runner.hpp"
#include "support/mesh_env.hpp"
#include "support/process.hpp"

namespace cairn::orchestration {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

std::string BinDir() {
  const std::string radio = testing::BinaryPath("cairn-radio");
  return radio.substr(0, radio.find_last_of('/'));
}

// data_lost of a 3-robot mission: every store gave back what its peers hold of it, and every robot
// holds the others' keyframes, deltas and loops but the last tick's (on their way at the end).
void ExpectNothingLost(const nlohmann::json& summary) {
  const auto& lost = summary["data_lost"];
  std::printf("data_lost %s\n", lost.dump().c_str());
  for (const char* robot : {"r1", "r2", "r3"}) {
    const auto& row = lost["by_robot"][robot];
    EXPECT_EQ(row["own_keyframes_lost"].get<double>(), 0) << robot;
    EXPECT_LE(row["keyframes_not_held"].get<double>(), 2) << robot;
    EXPECT_LE(row["deltas_not_held"].get<double>(), 2) << robot;
    EXPECT_LE(row["loops_missing"].get<double>(), 2) << robot;
  }
}

MissionSpec ShortMission(double limit_s) {
  MissionSpec m = DefaultMission(3);
  m.name = "test";
  m.time.limit_s = limit_s;
  m.robot_services = {"diag"};  // the mesh and the files; the tests that explore say so
  m.out_dir = fs::temp_directory_path() / testing::UniqueName("mission");
  fs::remove_all(m.out_dir);
  return m;
}

TEST(MissionService, DefaultMissionRunsToItsLimitAndWritesResults) {
  // Run it in a child-free way: the runner in this process, the services as processes.
  setenv("CAIRN_LEASE_S", "2", 1);
  const MissionSpec m = ShortMission(3.0);
  RunOptions o;
  o.bin_dir = BinDir();
  const MissionResult r = RunMission(m, testing::TestDomain(), o);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  EXPECT_EQ(r.summary["ticks"], 30);
  EXPECT_DOUBLE_EQ(r.summary["sim_time_s"].get<double>(), 3.0);
  EXPECT_EQ(r.summary["ended"], "time limit");
  for (const char* f : {"mission.yaml", "summary.json", "metrics.json", "traffic.svg", "traffic.csv", "logs/radio.log",
                        "logs/r1_diag.log", "logs/recorder.log", "logs/sim.log", "coverage.svg", "trajectories.png",
                        "trajectories/r1.gt.tum", "trajectories/r3.odom.tum"}) {
    EXPECT_TRUE(fs::exists(fs::path(m.out_dir) / f)) << f;
  }
  ASSERT_EQ(r.summary["processes"].size(), 6u);
  for (const auto& p : r.summary["processes"]) {
    EXPECT_EQ(p["state"], "exited") << p.dump();
    EXPECT_EQ(p["exit_code"], 0) << p.dump();
  }
  // Every service answered the recorder's metrics call.
  for (const char* s : {"sim", "radio", "r1/diag", "r2/diag", "r3/diag", "mission"}) {
    EXPECT_TRUE(r.summary["metrics"]["services"].contains(s)) << s;
    EXPECT_FALSE(r.summary["metrics"]["services"][s].contains("error")) << r.summary["metrics"]["services"][s].dump();
  }
}

// With a mapping service and an allocator per robot, the robots explore: the mapping services
// allocate their frontier tasks and drive to them, and the team covers more than it sees from
// its deployment area. Lockstep through the mesh: the same mission again gives the same run.
TEST(MissionService, MappingAndAllocatorsExploreAndTheSameMissionRepeats) {
  setenv("CAIRN_LEASE_S", "2", 1);
  MissionSpec idle = ShortMission(30.0);
  idle.robot_services = {"mapping"};
  MissionSpec explore = ShortMission(30.0);
  explore.out_dir += "-explore";
  fs::remove_all(explore.out_dir);
  explore.robot_services = {"mapping", "allocator", "loop_selector", "tsp_refiner"};
  RunOptions o;
  o.bin_dir = BinDir();
  const MissionResult a = RunMission(idle, testing::TestDomain(), o);
  ASSERT_EQ(a.exit_code, 0) << a.error;
  const MissionResult b = RunMission(explore, testing::TestDomain(), o);
  ASSERT_EQ(b.exit_code, 0) << b.error;
  const double idle_covered = a.summary["metrics"]["coverage"]["covered_m2"].get<double>();
  const double explored = b.summary["metrics"]["coverage"]["covered_m2"].get<double>();
  EXPECT_GT(explored, 1.1 * idle_covered) << "idle " << idle_covered << " m^2, exploring " << explored << " m^2";
  // The loops the robots announced reach the recorder (the rings of trajectories.png).
  EXPECT_GT(b.summary["metrics"]["exploration"]["loop_closures_announced"].get<double>(), 5);
  MissionSpec again = explore;
  again.out_dir += "-again";
  fs::remove_all(again.out_dir);
  const MissionResult d = RunMission(again, testing::TestDomain(), o);
  ASSERT_EQ(d.exit_code, 0) << d.error;
  auto same = [](nlohmann::json x) {
    x.erase("compute");  // wall times
    return x;
  };
  EXPECT_EQ(same(b.summary["metrics"]["exploration"]), same(d.summary["metrics"]["exploration"]));
  EXPECT_EQ(b.summary["metrics"]["coverage"]["covered_m2"], d.summary["metrics"]["coverage"]["covered_m2"]);
  for (const char* r : {"r1/mapping", "r2/mapping", "r3/mapping"}) {
    const auto& c = b.summary["metrics"]["services"][r]["counters"];
    EXPECT_GT(c["plans_sent"].get<double>(), 5) << r;
    EXPECT_GT(c["keyframes"].get<double>(), 10) << r;
  }
}

// In a closed room the LiDARs see nearly everything from where the robots stand: the few places
// they hide from each other are seen within seconds, and the mission ends once no robot has
// explored for 10 s, long before its limit.
TEST(MissionService, AMissionWithNothingLeftToExploreEnds) {
  setenv("CAIRN_LEASE_S", "2", 1);
  MissionSpec m = ShortMission(60.0);
  m.robot_services = {"mapping", "allocator"};
  m.time.coverage_goal = 0;
  const fs::path room = fs::path(m.out_dir).string() + "-room.yaml";
  {
    std::ofstream f(room);
    f << "name: room\nbounds: [[-8, -8], [8, 8]]\n"
         "boxes:\n"
         "  - {center: [0, 6.5, 1.25], size: [13, 0.5, 2.5], material: wall}\n"
         "  - {center: [0, -6.5, 1.25], size: [13, 0.5, 2.5], material: wall}\n"
         "  - {center: [6.5, 0, 1.25], size: [0.5, 13, 2.5], material: wall}\n"
         "  - {center: [-6.5, 0, 1.25], size: [0.5, 13, 2.5], material: wall}\n"
         "spawns: [[-2, 0, 0], [0, 0, 0], [2, 0, 0]]\n";
  }
  m.world.name = "file";
  m.world.file = room.string();
  RunOptions o;
  o.bin_dir = BinDir();
  const MissionResult r = RunMission(m, testing::TestDomain(), o);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  EXPECT_EQ(r.summary["ended"], "no reachable frontier");
  EXPECT_LT(r.summary["sim_time_s"].get<double>(), 30.0);
  fs::remove(room);
}

// kill -9 of a robot's mapping service mid-mission, injected at a tick boundary: the supervisor
// restarts it from its store (it recovers its keyframes, loops and deltas), the lockstep clock
// waits for it, and the mission goes on to its limit with about the coverage of the same mission
// without the fault. The 5 % is not a property a single seed holds: the restarted service
// plans from the tick it is back, the run parts from the fault-free one, and over seeds the
// difference spreads over -13..+19 % (`cairn bench faults`). Here +6.8 % with the ground laid
// between the rings (on since 2026-12-22), within 5 % before it; the bound is 10 %.
TEST(MissionService, AKilledMappingServiceRestartsFromItsStoreAndTheMissionGoesOn) {
  setenv("CAIRN_LEASE_S", "2", 1);
  MissionSpec clean = ShortMission(25.0);
  clean.robot_services = {"mapping", "allocator", "loop_selector", "tsp_refiner"};
  MissionSpec faulty = clean;
  faulty.out_dir += "-fault";
  fs::remove_all(faulty.out_dir);
  auto fault = ParseFault("kill:r2/mapping@12");
  ASSERT_TRUE(fault.ok()) << fault.error();
  faulty.faults = {*fault};
  RunOptions o;
  o.bin_dir = BinDir();
  const MissionResult a = RunMission(clean, testing::TestDomain(), o);
  ASSERT_EQ(a.exit_code, 0) << a.error;
  const MissionResult b = RunMission(faulty, testing::TestDomain(), o);
  ASSERT_EQ(b.exit_code, 0) << b.error;
  EXPECT_EQ(b.summary["ended"], "time limit");
  ASSERT_EQ(b.summary["faults"].size(), 1u);
  const auto& f = b.summary["faults"][0];
  EXPECT_DOUBLE_EQ(f["injected_s"].get<double>(), 12.0) << f.dump();
  ASSERT_TRUE(f["detected_s"].is_number()) << f.dump();
  ASSERT_TRUE(f["recovered_s"].is_number()) << f.dump();
  EXPECT_LE(f["detected_s"].get<double>(), 13.0) << f.dump();
  EXPECT_LE(f["recovered_s"].get<double>(), 17.0) << f.dump();
  EXPECT_EQ(b.summary["metrics"]["faults"], b.summary["faults"]);
  for (const auto& p : b.summary["processes"]) {
    EXPECT_EQ(p["restarts"], p["name"] == "r2/mapping" ? 1 : 0) << p.dump();
  }
  std::ifstream log(fs::path(faulty.out_dir) / "logs" / "r2_mapping.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  const auto at = text.find("recovered ");
  ASSERT_NE(at, std::string::npos) << text;
  EXPECT_GT(std::stoi(text.substr(at + 10)), 10) << text.substr(at, 120);
  const double covered = a.summary["metrics"]["coverage"]["covered_m2"].get<double>();
  EXPECT_NEAR(b.summary["metrics"]["coverage"]["covered_m2"].get<double>(), covered, 0.10 * covered);
  // Nothing lost: r2's store gave back every keyframe its peers hold of it, and they hold its
  // keyframes, deltas and loops (but the last tick's, on their way).
  EXPECT_EQ(b.summary["metrics"]["data_lost"], b.summary["data_lost"]);
  ExpectNothingLost(b.summary);
}

// The radio's faults go through its Configure call at their tick boundaries and end on time; a
// fault naming a process the mission does not have fails it before anything starts.
TEST(MissionService, RadioFaultsBeginAndEndOnTimeAndUnknownTargetsAreRefused) {
  setenv("CAIRN_LEASE_S", "2", 1);
  MissionSpec m = ShortMission(4.0);
  for (const char* spec : {"loss:1@1+1.5", "delay:2@2+1", "cut:r2@2+0.5"}) m.faults.push_back(*ParseFault(spec));
  RunOptions o;
  o.bin_dir = BinDir();
  const MissionResult r = RunMission(m, testing::TestDomain(), o);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  ASSERT_EQ(r.summary["faults"].size(), 3u);
  const auto& loss = r.summary["faults"][0];
  EXPECT_FALSE(loss.contains("error")) << loss.dump();
  EXPECT_DOUBLE_EQ(loss["injected_s"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(loss["recovered_s"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(r.summary["faults"][1]["recovered_s"].get<double>(), 3.0);
  std::ifstream log(fs::path(m.out_dir) / "logs" / "radio.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("link reconfigured: delay 2 s, jitter 0 s, bandwidth 0 bit/s, loss 1, range 0 m, corrupt 0, cut [r2]"), std::string::npos) << text;
  EXPECT_DOUBLE_EQ(r.summary["faults"][2]["recovered_s"].get<double>(), 2.5);

  MissionSpec bad = ShortMission(1.0);
  bad.faults = {*ParseFault("kill:r9/mapping@0.5")};
  const MissionResult refused = RunMission(bad, testing::TestDomain(), o);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.error.find("fault 'kill:r9/mapping@0.5': no process 'r9/mapping' in this mission"), std::string::npos) << refused.error;
}

// A robot out of radio contact for 30 s (the dropout goal's case; its peers count it absent after
// 5 s) and back: by the end it holds its peers' subgraphs as far as they made them (the deltas it
// missed asked for again), and they hold its.
TEST(MissionService, ARobotCutOffCatchesUpOnThePeersSubgraphsWhenBack) {
  setenv("CAIRN_LEASE_S", "2", 1);
  MissionSpec m = ShortMission(48.0);
  m.robot_services = {"mapping", "allocator", "loop_selector", "tsp_refiner"};
  m.faults = {*ParseFault("cut:r2@8+30")};
  RunOptions o;
  o.bin_dir = BinDir();
  const MissionResult r = RunMission(m, testing::TestDomain(), o);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  ASSERT_DOUBLE_EQ(r.summary["faults"][0]["recovered_s"].get<double>(), 38.0);
  const auto& services = r.summary["metrics"]["services"];
  for (const char* holder : {"r1", "r2", "r3"}) {
    for (const char* maker : {"r1", "r2", "r3"}) {
      if (std::string(holder) == maker) continue;
      const auto& held = services[std::string(holder) + "/mapping"]["counters"];
      const double made = services[std::string(maker) + "/mapping"]["counters"]["subgraph_deltas"].get<double>();
      // The last tick's deltas may still be on their way when the mission ends.
      EXPECT_GE(held["deltas_applied_" + std::string(maker)].get<double>(), made - 2) << holder << " holding " << maker << "'s";
      EXPECT_GT(made, 10) << maker;
    }
  }
  // The same in the summary's data_lost, with the keyframes and loops beside.
  ExpectNothingLost(r.summary);
  // Its peers counted it absent once its silence passed their 5 s, and shared its tasks out
  // within 5 s of that (the dropout goal); it counted them absent too, and heard them again.
  for (const char* peer : {"r1", "r3"}) {
    const auto& c = services[std::string(peer) + "/mapping"]["counters"];
    EXPECT_EQ(c["absences_r2"].get<double>(), 1.0) << peer;
    const double timeout_s = c["absent_timeout_s_r2"].get<double>();
    EXPECT_GE(timeout_s, 8.0 + 5.0 - 1.0) << peer << ": r2 last heard about a tick before the cut";
    EXPECT_LE(timeout_s, 8.0 + 5.0 + 1e-6) << peer;
    EXPECT_LE(c["absent_detected_s_r2"].get<double>() - timeout_s, 1.0 + 1e-6) << peer << ": at the next 1 Hz tick";
    const double shared_s = c["absent_shared_s_r2"].get<double>();
    EXPECT_GE(shared_s, timeout_s) << peer;
    EXPECT_LE(shared_s - timeout_s, 5.0) << peer;
    EXPECT_GE(c["absent_back_s_r2"].get<double>(), 38.0) << peer;
    EXPECT_LE(c["absent_back_s_r2"].get<double>(), 40.0) << peer;
    EXPECT_EQ(services["r2/mapping"]["counters"]["absences_" + std::string(peer)].get<double>(), 1.0);
  }
  const auto& cut = r.summary["faults"][0];
  ASSERT_TRUE(cut["detected_s"].is_number()) << cut.dump();
  EXPECT_LE(cut["detected_s"].get<double>() - cut["timeout_s"].get<double>(), 1.0 + 1e-6) << cut.dump();
  ASSERT_TRUE(cut["tasks_shared_s"].is_number()) << cut.dump();
  EXPECT_LE(cut["tasks_shared_s"].get<double>() - cut["timeout_s"].get<double>(), 5.0) << cut.dump();
  EXPECT_EQ(cut["noticed_by"], nlohmann::json::array({"r1", "r3"}));
}

TEST(MissionService, StopFromOutsideEndsItCleanly) {
  setenv("CAIRN_LEASE_S", "2", 1);
  const MissionSpec m = ShortMission(100000.0);
  RunOptions o;
  o.bin_dir = BinDir();
  o.stall_timeout = 10s;
  auto run = std::async(std::launch::async, [&] { return RunMission(m, testing::TestDomain(), o); });

  mesh::Participant p(testing::TestDomain(), "operator");
  mesh::RpcClient client(p, "mission");
  // Wait until it is running, then stop it through its service, as `cairn mission stop` does.
  std::vector<int> pids;
  for (int i = 0; i < 300; ++i) {
    wire::Owned<cairn_mission_StatusRequest> q;
    wire::Owned<cairn_mission_StatusReply> rep;
    if (client.Call("Status", *q, rep, 2s).ok() && wire::View(rep->state) == "running" && rep->tick > 10) {
      for (const auto& proc : wire::Elements(rep->processes)) pids.push_back(proc.pid);
      break;
    }
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_EQ(pids.size(), 6u);
  wire::Owned<cairn_mission_StopRequest> stop;
  wire::SetString(stop->reason, "test says stop");
  wire::Owned<cairn_mission_StopReply> ack;
  ASSERT_TRUE(client.Call("Stop", *stop, ack, 5s).ok());

  ASSERT_EQ(run.wait_for(60s), std::future_status::ready);
  const MissionResult r = run.get();
  EXPECT_EQ(r.exit_code, 130);
  EXPECT_EQ(r.summary["ended"], "stopped");
  EXPECT_EQ(r.summary["error"], "test says stop");
  EXPECT_TRUE(fs::exists(fs::path(m.out_dir) / "metrics.json"));
  for (int pid : pids) EXPECT_FALSE(testing::ProcessAlive(pid)) << pid;
}

TEST(MissionService, AMissingServiceBinaryFailsBeforeAnythingStarts) {
  MissionSpec m = ShortMission(1.0);
  RunOptions o;
  o.bin_dir = "/nonexistent";
  const MissionResult r = RunMission(m, testing::TestDomain(), o);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.error, "service 'sim': no executable /nonexistent/cairn-sim");
}

}  // namespace
}  // namespace cairn::orchestration
