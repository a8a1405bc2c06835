#include <gtest/gtest.h>

#include <cmath>

#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/rng.hpp"

namespace cairn::sim {
namespace {

TEST(DistanceTransform, MatchesBruteForce) {
  Stream rng(5, 1);
  for (int trial = 0; trial < 5; ++trial) {
    const int nx = 37, ny = 23;
    std::vector<std::uint8_t> blocked(nx * ny, 0);
    for (auto& b : blocked) b = rng.Uniform() < 0.03;
    blocked[0] = 1;
    const auto d = DistanceTransform(blocked, nx, ny);
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        double best = 1e9;
        for (int q = 0; q < ny; ++q) {
          for (int p = 0; p < nx; ++p) {
            if (blocked[q * nx + p]) best = std::min(best, std::hypot(p - i, q - j));
          }
        }
        ASSERT_NEAR(d[j * nx + i], best, 1e-4) << i << "," << j;
      }
    }
  }
}

World Yard() {
  World w;
  w.min = {-20, -20};
  w.max = {20, 20};
  w.terrain = FlatTerrain(w.min, w.max);
  w.spawns = {{-15, 0, 0}};
  return w;
}

TEST(NavGrid, ObstaclesStepsRampsAndReachability) {
  World w = Yard();
  w.boxes.push_back({{0, 0, 1}, {2, 2, 2}, 0.0, Material::kBuilding});             // a block
  w.boxes.push_back({{10, 10, 2.0}, {2, 2, 1}, 0.0, Material::kCar});               // floating 1.5-2.5 m: clears a 1 m robot
  w.cylinders.push_back({{-5, 5}, 0.05, 0.0, 3.0, Material::kPole});               // thinner than a cell
  w.boxes.push_back({{0, -10, -0.05}, {6, 3, 0.5}, 0.0, Material::kSidewalk});      // a 0.2 m high slab
  // A closed pen: walls around (10, -10) that nothing can enter.
  for (double s : {-1.0, 1.0}) {
    w.boxes.push_back({{10 + 3 * s, -10, 1}, {0.2, 6, 2}, 0.0, Material::kWall});
    w.boxes.push_back({{10, -10 + 3 * s, 1}, {6, 0.2, 2}, 0.0, Material::kWall});
  }
  Scene scene(w);
  NavGrid nav(w, scene, NavParams{});
  EXPECT_EQ(nav.State(0, 0), CellState::kObstacle);
  EXPECT_FALSE(nav.Drivable(0, 1.3));                       // too close to the block
  EXPECT_TRUE(nav.Drivable(0, 2.0));
  EXPECT_EQ(nav.State(10, 10), CellState::kFree);           // under the floating car
  EXPECT_EQ(nav.State(-5, 5), CellState::kObstacle);        // the thin pole is rasterised
  EXPECT_NEAR(nav.Ground(0, -10), 0.2, 1e-3);               // on the slab
  EXPECT_EQ(nav.State(-3.0, -10), CellState::kStep);        // its edge is a step
  EXPECT_TRUE(nav.Explorable(-15, 0));
  EXPECT_FALSE(nav.Explorable(10, -10));                    // inside the pen: drivable, unreachable
  EXPECT_TRUE(nav.Drivable(10, -10));
  EXPECT_FALSE(nav.Explorable(0, -10));                     // on the slab: no ramp up
  EXPECT_GT(nav.ExplorableArea(), 1000);
}

TEST(NavGrid, ARampMakesTheSlabReachable) {
  World w = Yard();
  w.boxes.push_back({{0, -10, -0.05}, {6, 3, 0.3}, 0.0, Material::kSidewalk});  // top at 0.1 m
  // A wedge from the ground up to the slab's west edge.
  Mesh ramp;
  ramp.material = Material::kRamp;
  ramp.vertices = {{-5, -11.5, -0.05f}, {-3, -11.5, -0.05f}, {-3, -8.5, -0.05f}, {-5, -8.5, -0.05f}, {-3, -11.5, 0.1f}, {-3, -8.5, 0.1f}};
  ramp.triangles = {{0, 1, 4}, {0, 4, 5}, {0, 5, 3}, {1, 2, 5}, {1, 5, 4}, {3, 5, 2}, {0, 3, 2}, {0, 2, 1}};
  w.meshes.push_back(ramp);
  Scene scene(w);
  NavGrid nav(w, scene, NavParams{});
  EXPECT_TRUE(nav.Explorable(0, -10));
}

}  // namespace
}  // namespace cairn::sim
