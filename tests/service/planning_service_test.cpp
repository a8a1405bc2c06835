// The stateless planning services over real DDS: allocator.Allocate and loop_selector.SelectLoops
// called with JSON through `cairn call`, answers checked, bad requests refused by field name.
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "support/mesh_env.hpp"
#include "support/process.hpp"

namespace cairn {
namespace {

using nlohmann::json;
using testing::BinaryPath;
using testing::RunCommand;

class PlanningServices : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    allocator_ = new testing::ChildProcess({BinaryPath("cairn-allocator"), "--robot", "r1"});
    selector_ = new testing::ChildProcess({BinaryPath("cairn-loop-selector"), "--robot", "r1"});
    refiner_ = new testing::ChildProcess({BinaryPath("cairn-tsp-refiner"), "--robot", "r1"});
    for (const char* s : {"r1/allocator", "r1/loop_selector", "r1/tsp_refiner"}) {
      for (int i = 0; i < 100; ++i) {
        if (Cairn({"call", s, "Health", "--timeout-ms", "500"}).exit_code == 0) break;
      }
    }
  }
  static void TearDownTestSuite() {
    delete allocator_;
    delete selector_;
    delete refiner_;
  }
  static testing::CommandResult Cairn(std::vector<std::string> args) {
    args.insert(args.begin(), BinaryPath("cairn"));
    return RunCommand(std::move(args));
  }
  static testing::ChildProcess* allocator_;
  static testing::ChildProcess* selector_;
  static testing::ChildProcess* refiner_;
};
testing::ChildProcess* PlanningServices::allocator_ = nullptr;
testing::ChildProcess* PlanningServices::selector_ = nullptr;
testing::ChildProcess* PlanningServices::refiner_ = nullptr;

// Two robots at x = 0 and x = 100, four viewpoints two near each: each robot takes its own pair.
json TwoRobots() {
  return {{"mode", "MDVRP"},
          {"robots", {"r1", "r2"}},
          {"task_count", 4},
          {"coordinates", {0, 0, 100, 0, 5, 0, 10, 0, 95, 0, 90, 0}},
          {"coordinate_dims", 2},
          {"lambda", 1.0},
          {"budget_ms", 20},
          {"seed", 1}};
}

TEST_F(PlanningServices, AllocateSplitsTheTasksBetweenTheRobots) {
  const auto r = Cairn({"call", "r1/allocator", "Allocate", "--json", TwoRobots().dump()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["routes"].size(), 2u);
  EXPECT_EQ(j["routes"][0]["tasks"], json({0, 1}));
  EXPECT_EQ(j["routes"][1]["tasks"], json({2, 3}));
  EXPECT_NEAR(j["objective"].get<double>(), 10 + 10 + 1.0 * 10, 1e-9);  // open routes: no return
  EXPECT_TRUE(j["proven_optimal"].get<bool>());
  EXPECT_TRUE(j["unassigned"].empty());
  json mtsp = TwoRobots();
  mtsp["mode"] = "MTSP";
  const auto m = Cairn({"call", "r1/allocator", "Allocate", "--json", mtsp.dump()});
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NEAR(json::parse(m.out)["objective"].get<double>(), 20 + 20, 1e-9);  // closed tours, min-sum
}

// An iteration budget and no time budget: the same request, the same answer, every time.
TEST_F(PlanningServices, AllocateWithAnIterationBudgetRepeats) {
  json q = {{"mode", "MDVRP"}, {"robots", {"r1", "r2", "r3"}}, {"task_count", 30}, {"coordinate_dims", 2}, {"lambda", 1.0},
            {"budget_ms", 0}, {"max_iterations", 200}, {"seed", 3}};
  json xy = json::array();
  for (int i = 0; i < 33; ++i) xy.push_back(std::fmod(i * 37.0, 101.0)), xy.push_back(std::fmod(i * 53.0, 97.0));
  q["coordinates"] = xy;
  std::string first;
  for (int k = 0; k < 2; ++k) {
    const auto r = Cairn({"call", "r1/allocator", "Allocate", "--json", q.dump()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    json j = json::parse(r.out);
    EXPECT_EQ(j["iterations"], 200);
    const std::string routes = j["routes"].dump() + j["objective"].dump();
    if (k == 0) first = routes;
    else EXPECT_EQ(routes, first);
  }
  q["max_iterations"] = 2000000;
  const auto bad = Cairn({"call", "r1/allocator", "Allocate", "--json", q.dump()});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE((bad.out + bad.err).find("max_iterations"), std::string::npos) << bad.out << bad.err;
}

TEST_F(PlanningServices, AllocateRefusesBadRequestsByField) {
  auto expect = [&](json q, const std::string& fragment) {
    const auto r = Cairn({"call", "r1/allocator", "Allocate", "--json", q.dump()});
    EXPECT_EQ(r.exit_code, 1) << r.out;
    EXPECT_NE(r.err.find("INVALID_ARGUMENT: " + fragment), std::string::npos) << r.err;
  };
  json q = TwoRobots();
  q["coordinates"] = {0, 0, 100};
  expect(q, "coordinates: 3 values, expected 6 x 2");
  q = TwoRobots();
  q["lambda"] = -1;
  expect(q, "lambda: must be finite and >= 0");
  q = TwoRobots();
  q["demand"] = {1, 1, 1, 1};
  expect(q, "capacity: needed with demand");
  q = TwoRobots();
  q["warm_start"] = {{{"tasks", {0, 9}}}, {{"tasks", json::array()}}};
  expect(q, "warm_start[0]: task 9 is not in 0..4 - 1");
  q = TwoRobots();
  q.erase("coordinates");
  expect(q, "cost or coordinates: one of them is required");
}

json Straight() {
  // r1 drives 10 m along x from the origin; r2's keyframes beside the segment's end, 1 and 6 m off.
  json increments = json::array();
  for (int n = 0; n < 10; ++n) {
    json noise = json::array();
    for (int i = 0; i < 21; ++i) noise.push_back(0.0);
    noise[0] = 1e-3, noise[6] = 1e-3, noise[11] = 1e-4, noise[15] = 1e-5, noise[18] = 1e-5, noise[20] = 1e-4;  // diagonal of the upper triangle
    increments.push_back({{"omega", {1, 0, 0, 0, 0, 0}}, {"noise", noise}});
  }
  json diag6 = json::array();
  for (int i = 0; i < 21; ++i) diag6.push_back(0.0);
  json R = diag6;
  R[0] = R[6] = R[11] = 0.01;
  R[15] = R[18] = R[20] = 1e-4;
  auto pose = [](double x, double y) { return json{{"position", {{"x", x}, {"y", y}, {"z", 0}}}, {"orientation", {{"w", 1}}}}; };
  return {{"robot", "r1"},
          {"start", pose(0, 0)},
          {"start_covariance", diag6},
          {"increments", increments},
          {"global_path", {{{"x", 0}, {"y", 0}, {"z", 0}}, {{"x", 40}, {"y", 0}, {"z", 0}}}},
          {"region_center", {{"x", 5}, {"y", 0}, {"z", 0}}},
          {"region_half_extent_m", 15},
          {"peers", {{{"robot", "r2"}, {"keyframe", 4}, {"pose", pose(10, 6)}, {"covariance", diag6}},
                     {{"robot", "r2"}, {"keyframe", 5}, {"pose", pose(10, 1)}, {"covariance", diag6}},
                     {{"robot", "r3"}, {"keyframe", 1}, {"pose", pose(60, 0)}, {"covariance", diag6}}}},
          {"measurement_noise", R},
          {"gamma_d", 0.1},
          {"top_k", 2},
          {"cooldown_s", 30},
          {"now_ns", 100000000000}};
}

TEST_F(PlanningServices, SelectLoopsRanksNearerPeerKeyframesFirst) {
  const auto r = Cairn({"call", "r1/loop_selector", "SelectLoops", "--json", Straight().dump()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["selected"].size(), 2u);
  EXPECT_EQ(j["selected"][0]["keyframe"], 5);
  EXPECT_EQ(j["selected"][0]["robot"], "r2");
  EXPECT_EQ(j["selected"][0]["predicted_index"], 10);
  EXPECT_NEAR(j["selected"][0]["distance_m"].get<double>(), 1.0, 1e-9);
  EXPECT_GT(j["selected"][0]["utility"].get<double>(), j["selected"][1]["utility"].get<double>());
  EXPECT_EQ(j["candidates_considered"], 2);  // r3's keyframe is outside R_p
  ASSERT_EQ(j["boundary_intersections"].size(), 1u);
  EXPECT_NEAR(j["boundary_intersections"][0]["x"].get<double>(), 20.0, 1e-9);
  // Closed 10 s ago: keyframe 5 is gated (and 4, within 5 m of it).
  json q = Straight();
  q["cooldown"] = {{{"robot", "r2"}, {"keyframe", 5}, {"closed_ns", 90000000000}}};
  const auto gated = Cairn({"call", "r1/loop_selector", "SelectLoops", "--json", q.dump()});
  ASSERT_EQ(gated.exit_code, 0) << gated.err;
  EXPECT_TRUE(json::parse(gated.out)["selected"].empty());
}

TEST_F(PlanningServices, SelectLoopsRefusesBadRequestsByField) {
  json q = Straight();
  q["gamma_d"] = 0;
  auto r = Cairn({"call", "r1/loop_selector", "SelectLoops", "--json", q.dump()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("INVALID_ARGUMENT: gamma_d must be finite and > 0"), std::string::npos) << r.err;
  q = Straight();
  q["peers"][1]["pose"]["orientation"]["w"] = 2;
  r = Cairn({"call", "r1/loop_selector", "SelectLoops", "--json", q.dump()});
  EXPECT_NE(r.err.find("INVALID_ARGUMENT: peers[1].pose.orientation: not a unit quaternion"), std::string::npos) << r.err;
  q = Straight();
  q["peers"][0]["robot"] = "r1";
  r = Cairn({"call", "r1/loop_selector", "SelectLoops", "--json", q.dump()});
  EXPECT_NE(r.err.find("peers[0].robot: 'r1' is the requesting robot itself"), std::string::npos) << r.err;
}

// A 5 x 5 lattice 1 m apart, free 0.2 m voxels around it (30 x 30 x 1, all zero bits).
json Lattice() {
  json vertices = json::array(), edges = json::array();
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 5; ++x) vertices.push_back({{"x", x}, {"y", y}, {"z", 0}});
  }
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 5; ++x) {
      if (x < 4) edges.push_back({{"a", y * 5 + x}, {"b", y * 5 + x + 1}, {"cost", 1}});
      if (y < 4) edges.push_back({{"a", y * 5 + x}, {"b", y * 5 + x + 5}, {"cost", 1}});
    }
  }
  auto pt = [](double x, double y) { return json{{"x", x}, {"y", y}, {"z", 0}}; };
  return {{"robot", "r1"},
          {"start", {{"position", pt(0, 0)}, {"orientation", {{"w", 1}}}}},
          {"boundary_intersections", {pt(0, 4)}},
          {"exit_intersection", 0},
          {"frontier_viewpoints", {pt(4, 4), pt(4, 0)}},
          {"loop_waypoints", {pt(2, 2)}},
          {"graph_vertices", vertices},
          {"graph_edges", edges},
          {"occupancy", {{"origin", {{"x", -1}, {"y", -1}, {"z", -0.2}}}, {"resolution_m", 0.2}, {"size_x", 30}, {"size_y", 30}, {"size_z", 1},
                         {"occupied", std::string(151, 'A') + "="}}},
          {"robot_radius_m", 0.3},
          {"robot_height_m", 0.8},
          {"budget_ms", 50},
          {"seed", 1}};
}

TEST_F(PlanningServices, RefineOrdersTheWaypointsAndEndsAtTheExit) {
  const auto r = Cairn({"call", "r1/tsp_refiner", "Refine", "--json", Lattice().dump()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["order"].size(), 5u);
  EXPECT_EQ(j["order"][0]["kind"], "START");
  EXPECT_EQ(j["order"][4]["kind"], "INTERSECTION");
  EXPECT_TRUE(j["blocked"].empty());
  EXPECT_TRUE(j["unreachable"].empty());
  EXPECT_NEAR(j["path"].back()["position"]["y"].get<double>(), 4.0, 1e-6);
  EXPECT_LE(j["path_length_m"].get<double>(), j["tour_cost"].get<double>() + 1e-6);
  json bad = Lattice();
  bad["exit_intersection"] = 3;
  const auto e = Cairn({"call", "r1/tsp_refiner", "Refine", "--json", bad.dump()});
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.err.find("INVALID_ARGUMENT: exit_intersection 3 is not -1 or an index into 1 intersections"), std::string::npos) << e.err;
  bad = Lattice();
  bad["occupancy"]["size_x"] = 31;
  const auto o = Cairn({"call", "r1/tsp_refiner", "Refine", "--json", bad.dump()});
  EXPECT_NE(o.err.find("INVALID_ARGUMENT: occupancy.occupied has 113 bytes, expected 117"), std::string::npos) << o.err;
}

}  // namespace
}  // namespace cairn
