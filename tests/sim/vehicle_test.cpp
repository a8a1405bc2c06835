// Vehicles follow their paths and never enter obstacles or each other, checked against the
// world's exact geometry (not the grid they drive by).
#include <gtest/gtest.h>

#include <cmath>

#include "cairn/sim/rng.hpp"
#include "cairn/sim/simulator.hpp"
#include "cairn/sim/worldgen.hpp"

namespace cairn::sim {
namespace {

// Distance from (x, y) to the footprint of a primitive that reaches into the band [z0, z1].
double DistanceToBox(const Box& b, double x, double y) {
  const double c = std::cos(b.yaw), s = std::sin(b.yaw), dx = x - b.center.x(), dy = y - b.center.y();
  const double lx = std::abs(c * dx + s * dy) - 0.5 * b.size.x(), ly = std::abs(-s * dx + c * dy) - 0.5 * b.size.y();
  return std::hypot(std::max(lx, 0.0), std::max(ly, 0.0)) + std::min(std::max(lx, ly), 0.0);
}

double NearestObstacle(const World& w, const NavGrid& nav, double x, double y) {
  const double g = nav.Ground(x, y), lo = g + nav.params().max_step_m, hi = g + nav.params().height_m;
  double best = 1e9;
  for (const Box& b : w.boxes) {
    if (Walkable(b.material)) continue;
    if (b.center.z() + 0.5 * b.size.z() <= lo || b.center.z() - 0.5 * b.size.z() >= hi) continue;
    best = std::min(best, DistanceToBox(b, x, y));
  }
  for (const Cylinder& c : w.cylinders) {
    if (c.z1 <= lo || c.z0 >= hi) continue;
    best = std::min(best, std::hypot(x - c.center.x(), y - c.center.y()) - c.radius);
  }
  return best;
}

// Flat ground from -half to half in x and y, nothing on it yet.
World FlatWorld(double half) {
  World w;
  w.min = {-half, -half};
  w.max = {half, half};
  w.terrain = FlatTerrain(w.min, w.max);
  return w;
}

TEST(Vehicle, ReachesItsGoalAlongThePath) {
  World w = FlatWorld(20);
  w.spawns = {{-10, 0, 0}};
  Simulator sim(w, SimConfig{}, {{"r1", w.spawns[0], *LidarPreset("vlp16"), {}, DriftParams::None()}});
  sim.SetPath(0, {{-10, 0}, {0, 0}, {0, 10}, {8, 10}}, 7);
  for (int k = 0; k < 600 && sim.vehicle(0).state().mode != DriveMode::kArrived; ++k) sim.Step(0.1);
  const auto& s = sim.vehicle(0).state();
  EXPECT_EQ(s.mode, DriveMode::kArrived);
  EXPECT_NEAR(s.x, 8, 0.35);
  EXPECT_NEAR(s.y, 10, 0.35);
  EXPECT_EQ(s.path_id, 7u);
  EXPECT_GT(s.odometer_m, 26.0);  // 28 m of path, corners cut by pure pursuit
  EXPECT_LT(s.odometer_m, 29.0);
}

TEST(Vehicle, RespectsSpeedAndTurnRateLimits) {
  World w = FlatWorld(30);
  w.spawns = {{0, 0, 0}};
  VehicleParams p;
  Simulator sim(w, SimConfig{}, {{"r1", w.spawns[0], *LidarPreset("vlp16"), p, DriftParams::None()}});
  sim.SetPath(0, {{0, 0}, {20, 0}, {20, 20}, {-20, 20}}, 1);
  double prev_yaw = 0;
  for (int k = 0; k < 400; ++k) {
    sim.Step(0.1);
    const auto& s = sim.vehicle(0).state();
    EXPECT_LE(std::abs(s.v), p.max_speed_mps + 1e-9);
    EXPECT_LE(std::abs(s.w), p.max_yaw_rate + 1e-9);
    const double dyaw = std::atan2(std::sin(s.yaw - prev_yaw), std::cos(s.yaw - prev_yaw));
    EXPECT_LE(std::abs(dyaw), p.max_yaw_rate * 0.1 + 1e-6);
    prev_yaw = s.yaw;
  }
}

TEST(Vehicle, ARobotInTheWayBlocksAndIsReportedThenItGoesAround) {
  // r2 stands on r1's path: r1 stops short of it and says why; after 2 s of waiting it plans
  // around r2 and arrives, never closer than the two footprints allow.
  World w = FlatWorld(20);
  w.spawns = {{-5, 0, 0}, {0, 0, 3.14159}};
  Simulator sim(w, SimConfig{}, {{"r1", w.spawns[0], *LidarPreset("vlp16"), {}, {}}, {"r2", w.spawns[1], *LidarPreset("vlp16"), {}, {}}});
  sim.SetPath(0, {{-5, 0}, {5, 0}}, 1);
  const double gap = 2 * NavParams{}.radius_m;
  std::string reason;
  for (int k = 0; k < 300 && sim.vehicle(0).state().mode != DriveMode::kArrived; ++k) {
    sim.Step(0.1);
    const auto& s = sim.vehicle(0).state();
    if (s.mode == DriveMode::kBlocked && reason.empty()) reason = s.reason;
    ASSERT_GE(std::hypot(s.x - 0, s.y - 0), gap - 1e-6);
  }
  EXPECT_NE(reason.find("another robot in the way"), std::string::npos) << reason;
  EXPECT_EQ(sim.vehicle(0).state().mode, DriveMode::kArrived) << sim.vehicle(0).state().reason;
  EXPECT_NEAR(sim.vehicle(0).state().x, 5, 0.35);
}

TEST(Vehicle, AtAWallItTurnsOnTheSpotToAPathThatLeadsAway) {
  // Driven against a wall too long to go around within the local planner's reach, then given a
  // path back along its side: the footprint is a disc, so it turns where it stands and goes (it
  // used to stay blocked, trying to creep forward).
  World w = FlatWorld(20);
  w.boxes.push_back({{3, 0, 1}, {1, 40, 2}, 0, Material::kWall});
  w.spawns = {{-5, 0, 0}};
  Simulator sim(w, SimConfig{}, {{"r1", w.spawns[0], *LidarPreset("vlp16"), {}, DriftParams::None()}});
  sim.SetPath(0, {{-5, 0}, {10, 0}}, 1);
  for (int k = 0; k < 200; ++k) sim.Step(0.1);
  ASSERT_EQ(sim.vehicle(0).state().mode, DriveMode::kBlocked);
  EXPECT_NE(sim.vehicle(0).state().reason.find("obstacle ahead"), std::string::npos) << sim.vehicle(0).state().reason;
  const double x0 = sim.vehicle(0).state().x;
  sim.SetPath(0, {{x0, 0}, {x0 - 1.5, 0.8}, {x0 - 1.5, 6}}, 2);  // first, a waypoint 150 deg off its heading
  for (int k = 0; k < 200 && sim.vehicle(0).state().mode != DriveMode::kArrived; ++k) sim.Step(0.1);
  const auto& s = sim.vehicle(0).state();
  EXPECT_EQ(s.mode, DriveMode::kArrived) << s.reason;
  EXPECT_NEAR(s.y, 6, 0.35);
  EXPECT_GE(NearestObstacle(w, sim.nav(), s.x, s.y), sim.nav().params().radius_m);
}

TEST(Vehicle, GoesAroundAParkedCarOnItsPathAndBackOntoIt) {
  // A car across a straight path (the global plan did not know it): the base's local planner
  // drives around it and the vehicle arrives, never touching it. Without the detour it stops.
  World w = FlatWorld(20);
  w.boxes.push_back({{0, 0.3, 0.75}, {4.5, 1.8, 1.5}, 0.2, Material::kCar});
  w.spawns = {{-8, 0, 0}};
  for (const double radius : {10.0, 0.0}) {
    VehicleParams p;
    p.detour_radius_m = radius;
    Simulator sim(w, SimConfig{}, {{"r1", w.spawns[0], *LidarPreset("vlp16"), p, DriftParams::None()}});
    sim.SetPath(0, {{-8, 0}, {8, 0}}, 1);
    for (int k = 0; k < 600 && sim.vehicle(0).state().mode != DriveMode::kArrived; ++k) {
      sim.Step(0.1);
      const auto& s = sim.vehicle(0).state();
      ASSERT_GE(NearestObstacle(w, sim.nav(), s.x, s.y), sim.nav().params().radius_m) << "at (" << s.x << ", " << s.y << ")";
    }
    const auto& s = sim.vehicle(0).state();
    if (radius > 0) {
      EXPECT_EQ(s.mode, DriveMode::kArrived) << s.reason;
      EXPECT_NEAR(s.x, 8, 0.35);
      EXPECT_GT(s.odometer_m, 16.5);  // longer than the straight line: it went around
    } else {
      EXPECT_EQ(s.mode, DriveMode::kBlocked);
      EXPECT_LT(s.x, -2);
    }
  }
}

TEST(Vehicle, TwoRobotsMeetingHeadOnGetPastEachOther) {
  // Each one's path runs through the other: after waiting 2 s for the other to move, each plans
  // around it (they used to wait for each other for good).
  World w = FlatWorld(20);
  w.spawns = {{-6, 0, 0}, {6, 0, 3.14159}};
  Simulator sim(w, SimConfig{}, {{"r1", w.spawns[0], *LidarPreset("vlp16"), {}, DriftParams::None()}, {"r2", w.spawns[1], *LidarPreset("vlp16"), {}, DriftParams::None()}});
  sim.SetPath(0, {{-6, 0}, {6, 0}}, 1);
  sim.SetPath(1, {{6, 0}, {-6, 0}}, 2);
  const double gap = 2 * sim.nav().params().radius_m;
  for (int k = 0; k < 600; ++k) {
    if (sim.vehicle(0).state().mode == DriveMode::kArrived && sim.vehicle(1).state().mode == DriveMode::kArrived) break;
    sim.Step(0.1);
    const auto &a = sim.vehicle(0).state(), &b = sim.vehicle(1).state();
    ASSERT_GE(std::hypot(a.x - b.x, a.y - b.y), gap - 1e-6);
  }
  EXPECT_EQ(sim.vehicle(0).state().mode, DriveMode::kArrived) << sim.vehicle(0).state().reason;
  EXPECT_EQ(sim.vehicle(1).state().mode, DriveMode::kArrived) << sim.vehicle(1).state().reason;
  EXPECT_NEAR(sim.vehicle(0).state().x, 6, 0.35);
  EXPECT_NEAR(sim.vehicle(1).state().x, -6, 0.35);
}

TEST(Vehicle, TwoRobotsStoppedCloserThanTheGapGetPastEachOther) {
  // Where two robots stood 143 s in urban-M (seed 101): 0.9 m apart on a diagonal, each path
  // leading past the other, a plan every second as the explorer sends them. The detour search
  // found no open cell next to either, all lying nearer the other robot than the footprints' gap
  // (it fails so without moving away counting as free).
  const auto world = MakeWorld({"urban", 'M', 101, ""});
  ASSERT_TRUE(world.ok()) << world.error();
  World w = *world;
  w.spawns = {{-55.24, -12.31, 0.0}, {-54.75, -13.06, 3.14159}};
  Simulator sim(w, SimConfig{}, {{"r1", w.spawns[0], *LidarPreset("vlp16"), {}, DriftParams::None()}, {"r2", w.spawns[1], *LidarPreset("vlp16"), {}, DriftParams::None()}});
  for (int k = 0; k < 300; ++k) {
    if (k % 10 == 0) {
      const auto &a = sim.vehicle(0).state(), &b = sim.vehicle(1).state();
      sim.SetPath(0, {{a.x, a.y}, {-51.49, -12.88}}, 1 + static_cast<std::uint64_t>(k));
      sim.SetPath(1, {{b.x, b.y}, {-55.5, -12.85}, {-56.67, -12.69}}, 1000 + static_cast<std::uint64_t>(k));
    }
    sim.Step(0.1);
    const auto &a = sim.vehicle(0).state(), &b = sim.vehicle(1).state();
    ASSERT_GE(std::hypot(a.x - b.x, a.y - b.y), 0.89) << "closer than where they stopped";
  }
  EXPECT_NEAR(sim.vehicle(0).state().x, -51.49, 0.35) << sim.vehicle(0).state().reason;
  EXPECT_NEAR(sim.vehicle(1).state().x, -56.67, 0.35) << sim.vehicle(1).state().reason;
}

TEST(Vehicle, LongRandomDrivesNeverEnterObstaclesOrEachOther) {
  const auto w = MakeWorld({"urban", 'S', 9, ""});
  ASSERT_TRUE(w.ok());
  std::vector<SimRobotSpec> specs;
  for (int i = 0; i < 4; ++i) specs.push_back({"r" + std::to_string(i + 1), w->spawns[i], *LidarPreset("vlp16"), {}, {}});
  Simulator sim(*w, SimConfig{}, specs);
  const double radius = sim.nav().params().radius_m;
  Stream rng(4, 2);
  // Goals anywhere, straight lines through anything: only the vehicles' own checks keep them out.
  auto goal = [&](std::size_t i) {
    const auto& s = sim.vehicle(i).state();
    sim.SetPath(i, {{s.x, s.y}, {rng.Uniform(w->min.x(), w->max.x()), rng.Uniform(w->min.y(), w->max.y())}}, rng.Next());
  };
  for (std::size_t i = 0; i < 4; ++i) goal(i);
  double driven = 0;
  for (int k = 0; k < 12000; ++k) {  // 20 minutes of sim time
    sim.Step(0.1);
    for (std::size_t i = 0; i < 4; ++i) {
      const auto& s = sim.vehicle(i).state();
      if (s.mode != DriveMode::kMoving || rng.Uniform() < 0.002) goal(i);
      ASSERT_GE(NearestObstacle(*w, sim.nav(), s.x, s.y), radius) << "robot " << i << " at (" << s.x << ", " << s.y << ")";
      ASSERT_TRUE(sim.nav().Inside(s.x, s.y));
      for (std::size_t j = 0; j < i; ++j) {
        const auto& o = sim.vehicle(j).state();
        ASSERT_GE(std::hypot(s.x - o.x, s.y - o.y), 2 * radius - 1e-6);
      }
    }
  }
  for (std::size_t i = 0; i < 4; ++i) driven += sim.vehicle(i).state().odometer_m;
  EXPECT_GT(driven, 500.0) << "the robots must actually have moved";
}

}  // namespace
}  // namespace cairn::sim
