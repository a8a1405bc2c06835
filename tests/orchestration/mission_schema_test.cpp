#include <gtest/gtest.h>

#include <unistd.h>

#include "mission/catalog.hpp"
#include "mission/faults.hpp"
#include "mission/mission.hpp"

namespace cairn::orchestration {
namespace {

TEST(MissionSchema, EmptyFileIsTheDefaultMission) {
  auto m = ParseMission("", "empty.yaml");
  ASSERT_TRUE(m.ok()) << m.error();
  EXPECT_EQ(m->robots.size(), 3u);
  EXPECT_EQ(m->robots[2].id, "r3");
  EXPECT_EQ(m->world.name, "urban");
  EXPECT_TRUE(m->time.lockstep);
}

TEST(MissionSchema, FullFileParsesAndRoundTrips) {
  const char* text = R"(
name: delay-test
seed: 42
robots:
  - {id: alpha, start: [0, 0, 0], yaw: 0.5}
  - {id: bravo, start: [3, 0, 0]}  # every robot has a start, or none
world: {name: industrial, size: M, seed: 9}
time: {lockstep: false, tick_s: 0.05, speed: 2.0, limit_s: 300}
radio: {delay_s: 1.0, jitter_s: 0.1, bandwidth_mbps: 2.5, loss: 0.01, range_m: 120, queue_limit: 500}
relay: true
stack: {mission: [sim, radio], robot: [diag]}
settings: {diag: {workers: "2"}}
out: results/x
)";
  auto m = ParseMission(text, "m.yaml");
  ASSERT_TRUE(m.ok()) << m.error();
  EXPECT_EQ(m->name, "delay-test");
  EXPECT_EQ(m->robots[0].id, "alpha");
  EXPECT_DOUBLE_EQ(m->robots[0].start_yaw, 0.5);
  EXPECT_EQ(m->world.size, "M");
  EXPECT_FALSE(m->time.lockstep);
  EXPECT_DOUBLE_EQ(m->radio.bandwidth_bps, 2.5e6);
  EXPECT_EQ(m->radio.queue_limit, 500u);
  EXPECT_EQ(m->settings.at("diag").at("workers"), "2");
  auto again = ParseMission(ToYaml(*m), "resolved.yaml");
  ASSERT_TRUE(again.ok()) << again.error() << "\n" << ToYaml(*m);
  EXPECT_EQ(ToYaml(*again), ToYaml(*m));
}

struct Bad {
  const char* yaml;
  const char* error;
};

class MissionSchemaErrors : public ::testing::TestWithParam<Bad> {};

TEST_P(MissionSchemaErrors, NameTheFieldAndTheReason) {
  auto m = ParseMission(GetParam().yaml, "bad.yaml");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error(), std::string("bad.yaml: ") + GetParam().error);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, MissionSchemaErrors,
    ::testing::Values(
        Bad{"robot: 3", "robot: unknown key (allowed: faults, known_starts, name, out, radio, relay, robots, seed, settings, stack, time, world)"},
        Bad{"robots: 0", "robots: expected 1 to 16 robots, got 0"},
        Bad{"robots: many", "robots: expected a non-negative integer, got 'many'"},
        Bad{"robots: [{id: r1}, {id: r1}]", "robots[1].id: duplicate robot id 'r1'"},
        Bad{"robots: [{id: R1}]", "robots[0].id: robot id 'R1': must start with a lowercase letter"},
        Bad{"robots: [{name: r1}]", "robots[0].name: unknown key (allowed: id, start, yaw)"},
        Bad{"robots: [{id: r1, start: [1, 2]}]", "robots[0].start: expected [x, y, z], got a list"},
        Bad{"robots: [{id: r1, start: [1, 2, 0]}, {id: r2}]", "robots[1].start: give every robot a start, or none"},
        Bad{"robots: [{id: r1, yaw: 1}]", "robots[0].yaw: needs a start"},
        Bad{"world: {name: moon}", "world.name: unknown world 'moon' (urban, campus, industrial, suburban, open, kitti, file)"},
        Bad{"world: {size: XL}", "world.size: expected S, M or L"},
        Bad{"world: {name: file}", "world.file: required when world.name is 'file'"},
        Bad{"time: {tick_s: abc}", "time.tick_s: expected a number, got 'abc'"},
        Bad{"time: {tick_s: 0}", "time.tick_s: expected 0.001 to 10 s"},
        Bad{"time: {lockstep: maybe}", "time.lockstep: expected true or false, got 'maybe'"},
        Bad{"time: {limit_s: .inf}", "time.limit_s: expected a finite number, got '.inf'"},
        Bad{"radio: {loss: 1.5}", "radio.loss: must be in [0, 1]"},
        Bad{"radio: {delay: 1}", "radio.delay: unknown key (allowed: bandwidth_mbps, burst_bytes, corrupt, delay_s, jitter_s, loss, queue_limit, range_m)"},
        Bad{"radio: {delay_s: 0.1, jitter_s: 0.5}", "radio.jitter_s: must not exceed delay_s (a delay cannot be negative)"},
        Bad{"stack: {robot: [diag; rm -rf]}", "stack.robot: bad service name 'diag; rm -rf'"},
        Bad{"settings: {diag: {workers: \"1 2\"}}", "settings.diag.workers: value '1 2' has unsafe characters"},
        Bad{"name: [a]", "name: expected a string, got a list"},
        Bad{"time: [1, 2", "not valid YAML: yaml-cpp: error at line 1, column 1: end of sequence flow not found"}));

TEST(MissionSchema, FaultsParseRoundTripAndBadOnesAreNamed) {
  const auto m = ParseMission("faults: ['kill:r2/mapping@25', 'stop:r1/allocator@10+5', 'loss:0.3@0+60']\n", "f.yaml");
  ASSERT_TRUE(m.ok()) << m.error();
  ASSERT_EQ(m->faults.size(), 3u);
  EXPECT_TRUE(m->faults[2].OnRadio());
  EXPECT_EQ(m->faults[2].value, 0.3);
  EXPECT_EQ(m->faults[0].kind, "kill");
  EXPECT_EQ(m->faults[0].target, "r2/mapping");
  EXPECT_EQ(m->faults[0].at_s, 25.0);
  EXPECT_EQ(m->faults[1].for_s, 5.0);
  const auto back = ParseMission(ToYaml(*m), "back.yaml");
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back->faults.size(), 3u);
  EXPECT_EQ(ToString(back->faults[1]), "stop:r1/allocator@10+5");
  EXPECT_EQ(ToString(back->faults[2]), "loss:0.3@0+60");
  struct Case {
    const char* spec;
    const char* error;
  } cases[] = {
      {"kill:r2/mapping", "expected KIND:TARGET@T[+D]"},
      {"flood:0.01@10+20", "kind 'flood' is not one cairn injects yet (kill, stop, loss, delay, bandwidth, cut, corrupt)"},
      {"corrupt:2@1+1", "corrupt '2' is not a number in [0, 1]"},
      {"cut:r3@20", "cut needs a duration"},
      {"kill:@3", "bad target ''"},
      {"kill:r2/mapping@-1", "time '-1' is not a sim time in [0, 86400] s"},
      {"kill:r2/mapping@3+2", "kill takes no duration"},
      {"stop:r2/mapping@3", "stop needs a duration"},
      {"loss:1.5@3+2", "loss '1.5' is not a number in [0, 1]"},
      {"delay:2@3", "delay needs a duration"},
      {"stop:r2/mapping@3+0", "duration '0' is not a positive number of seconds"},
  };
  for (const auto& c : cases) {
    const auto f = ParseFault(c.spec);
    ASSERT_FALSE(f.ok()) << c.spec;
    EXPECT_NE(f.error().find(c.error), std::string::npos) << f.error();
  }
  const auto bad = ParseMission("faults: ['kill:r2@x']\n", "f.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("faults[0]"), std::string::npos) << bad.error();
}

TEST(MissionSchema, MissingFileIsAnError) {
  auto m = LoadMission("/nonexistent/mission.yaml");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error(), "/nonexistent/mission.yaml: cannot open the mission file");
}

TEST(Catalog, PlansProcessesAndRejectsUnknownServices) {
  MissionSpec m = DefaultMission(2);
  m.robot_services = {"diag"};
  auto bad = PlanProcesses(m, "/nonexistent/bin", "/tmp/out");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error(), "service 'sim': no executable /nonexistent/bin/cairn-sim");
  m.mission_services = {};
  m.robot_services = {"teleporter"};
  bad = PlanProcesses(m, "/bin", "/tmp/out");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("stack.robot: unknown service 'teleporter'"), std::string::npos) << bad.error();
  m.robot_services = {"radio"};
  bad = PlanProcesses(m, "/bin", "/tmp/out");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("mission-wide service"), std::string::npos) << bad.error();
}

}  // namespace
}  // namespace cairn::orchestration

namespace cairn::orchestration {
namespace {

// The example missions in docs/ must stay valid.
TEST(MissionSchema, DocumentedExamplesLoad) {
  const std::string dir = std::string(CAIRN_SOURCE_DIR) + "/docs/missions";
  int n = 0;
  for (const char* f : {"default.yaml", "delay.yaml", "realtime.yaml"}) {
    auto m = LoadMission(dir + "/" + f);
    EXPECT_TRUE(m.ok()) << m.error();
    ++n;
  }
  EXPECT_EQ(n, 3);
}

// data_lost from the mapping services' counters: r2 made 10 keyframes and 6 deltas; r1 holds 10
// and 6 of them, r3 8 and 4 (it was cut off). r3 made 5 keyframes, but r1 holds 7 of them: r3's
// store lost 2. r1's graph holds 12 loops, r2's 12, r3's 9.
TEST(DataLost, WhatTheFewestPeersHoldAgainstWhatTheMakerMade) {
  auto mapping = [](double keyframes, double deltas, double loops, nlohmann::json held) {
    held["keyframes"] = keyframes;
    held["subgraph_deltas"] = deltas;
    held["loops_held"] = loops;
    return nlohmann::json{{"counters", held}};
  };
  nlohmann::json services = {
      {"r1/mapping", mapping(4, 3, 12, {{"keyframes_held_r2", 10}, {"deltas_applied_r2", 6}, {"keyframes_held_r3", 7}, {"deltas_applied_r3", 2}})},
      {"r2/mapping", mapping(10, 6, 12, {{"keyframes_held_r1", 4}, {"deltas_applied_r1", 3}, {"keyframes_held_r3", 5}, {"deltas_applied_r3", 2}})},
      {"r3/mapping", mapping(5, 2, 9, {{"keyframes_held_r1", 4}, {"deltas_applied_r1", 3}, {"keyframes_held_r2", 8}, {"deltas_applied_r2", 4}})},
      {"r1/allocator", {{"counters", {{"keyframes", 99}}}}},
  };
  const nlohmann::json lost = DataLost(services, {"r1", "r2", "r3", "r4"});
  EXPECT_EQ(lost["by_robot"]["r2"]["keyframes_not_held"].get<double>(), 2);
  EXPECT_EQ(lost["by_robot"]["r2"]["deltas_not_held"].get<double>(), 2);
  EXPECT_EQ(lost["by_robot"]["r2"]["own_keyframes_lost"].get<double>(), 0);
  EXPECT_EQ(lost["by_robot"]["r3"]["own_keyframes_lost"].get<double>(), 2);
  EXPECT_EQ(lost["by_robot"]["r3"]["keyframes_not_held"].get<double>(), 0);
  EXPECT_EQ(lost["by_robot"]["r1"]["keyframes_not_held"].get<double>(), 0);
  EXPECT_EQ(lost["by_robot"]["r3"]["loops_missing"].get<double>(), 3);
  EXPECT_EQ(lost["by_robot"]["r1"]["loops_missing"].get<double>(), 0);
  EXPECT_EQ(lost["keyframes_not_held"].get<double>(), 2);
  EXPECT_EQ(lost["own_keyframes_lost"].get<double>(), 2);
  EXPECT_EQ(lost["deltas_not_held"].get<double>(), 2);
  EXPECT_EQ(lost["loops_missing"].get<double>(), 3);
  EXPECT_EQ(lost["unknown"], nlohmann::json::array({"r4"}));  // no mapping service counted
}

// How the peers saw a cut robot go: r2 cut at 8 s for 12 s; r1 counted it absent at 13.1 s (its
// timeout 12.1 s) and shared its tasks at 13.1 s, r3 at 14.1 s (timeout 12.6 s) and 15.1 s. A
// spell of r3's from before the cut does not count for a second cut; r4 has no counters.
TEST(PeersNoticed, TheFirstPeerToCountTheCutRobotAbsentAndTheLastToShareItsTasks) {
  auto absent = [](double timeout_s, double detected_s, double shared_s) {
    return nlohmann::json{{"absent_timeout_s_r2", timeout_s}, {"absent_detected_s_r2", detected_s}, {"absent_shared_s_r2", shared_s}};
  };
  const nlohmann::json services = {
      {"r1/mapping", {{"counters", absent(12.1, 13.1, 13.1)}}},
      {"r3/mapping", {{"counters", absent(12.6, 14.1, 15.1)}}},
      {"r2/mapping", {{"counters", nlohmann::json::object()}}},
  };
  auto fault = [](const char* spec, const char* kind, const char* target, double injected_s) {
    return nlohmann::json{{"spec", spec}, {"kind", kind}, {"target", target}, {"injected_s", injected_s}, {"detected_s", nullptr}};
  };
  nlohmann::json faults = {fault("cut:r2@8+12", "cut", "r2", 8), fault("cut:r2@30+5", "cut", "r2", 30), fault("kill:r2/mapping@3", "kill", "r2/mapping", 3)};
  PeersNoticed(faults, services, {"r1", "r2", "r3", "r4"});
  EXPECT_DOUBLE_EQ(faults[0]["detected_s"].get<double>(), 13.1);
  EXPECT_DOUBLE_EQ(faults[0]["timeout_s"].get<double>(), 12.1);
  EXPECT_DOUBLE_EQ(faults[0]["tasks_shared_s"].get<double>(), 15.1);
  EXPECT_EQ(faults[0]["noticed_by"], nlohmann::json::array({"r1", "r3"}));
  EXPECT_TRUE(faults[1]["detected_s"].is_null()) << "the spells began before this cut";
  EXPECT_FALSE(faults[1].contains("noticed_by"));
  EXPECT_FALSE(faults[2].contains("noticed_by"));

  // A peer that has not shared the tasks yet: none shared.
  nlohmann::json pending = services;
  pending["r3/mapping"]["counters"]["absent_shared_s_r2"] = -1;
  nlohmann::json one = nlohmann::json::array({faults[0]});
  one[0].erase("noticed_by");
  PeersNoticed(one, pending, {"r1", "r2", "r3"});
  EXPECT_TRUE(one[0]["tasks_shared_s"].is_null());
}

}  // namespace
}  // namespace cairn::orchestration
