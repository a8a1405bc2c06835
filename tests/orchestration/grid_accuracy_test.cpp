// A robot's traversability grid against the simulator's world (MeasureGrid): labels per distance
// band and truth, and the ground height's error where the grid has one, against hand-made grids.
#include <gtest/gtest.h>

#include <cmath>

#include "trace.hpp"

namespace cairn::evaluation {
namespace {

sim::Simulator FlatSim(double half) {
  sim::World w;
  w.name = "flat";
  w.min = {-half, -half};
  w.max = {half, half};
  w.terrain = sim::FlatTerrain(w.min, w.max, 0.5);
  w.spawns = {{0, 0, 0}};
  return sim::Simulator(w, sim::SimConfig{}, {{"r1", w.spawns[0], *sim::LidarPreset("vlp16"), {}, sim::DriftParams::None()}});
}

// A grid of 60 m square at 0.5 m around the origin, every cell traversable at `ground(d)` for its
// distance d from the grid's centre.
template <class Ground>
topo::TraversabilityGrid Grid(Ground ground) {
  topo::TraversabilityGrid g;
  g.resolution_m = 0.5;
  g.origin = {-30, -30};
  g.nx = g.ny = 120;
  g.labels.assign(static_cast<std::size_t>(g.nx * g.ny), topo::CellLabel::kTraversable);
  g.ground_z.assign(g.labels.size(), 0.0f);
  const Eigen::Vector2d centre = g.Centre(g.nx / 2, g.ny / 2);
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) g.ground_z[g.Index(x, y)] = static_cast<float>(ground((g.Centre(x, y) - centre).norm()));
  }
  return g;
}

TEST(GridAccuracy, GroundErrorPerBandAgainstTheTerrain) {
  const sim::Simulator sim = FlatSim(40);
  // Ground 3 cm high up to 15 m, 30 cm high beyond (a far layer a step off), none past 28 m.
  const auto g = Grid([](double d) { return d < 15 ? 0.53 : d < 28 ? 0.8 : std::nan(""); });
  const GridAccuracy a = MeasureGrid(sim, g, Eigen::Isometry3d::Identity());
  for (std::size_t b = 0; b < 3; ++b) {
    EXPECT_GT(a.ground[b].cells, 0u);
    EXPECT_NEAR(a.ground[b].mean_m(), 0.03, 1e-6) << "band " << b;
    EXPECT_NEAR(a.ground[b].mean_abs_m(), 0.03, 1e-6);
    EXPECT_EQ(a.ground[b].off, 0u);
  }
  EXPECT_NEAR(a.ground[3].mean_m(), 0.3, 1e-6);
  EXPECT_DOUBLE_EQ(a.ground[3].off_share(), 1.0);
  // Cells without ground count in the labels, not in the error.
  std::size_t labelled = 0;
  for (const auto& by_label : a.counts[4]) labelled += by_label[static_cast<std::size_t>(topo::CellLabel::kTraversable)];
  EXPECT_GT(labelled, a.ground[4].cells);
  EXPECT_NEAR(a.ground[4].mean_m(), 0.3, 1e-6);
  // The map frame placed 3 cm low in the world: the near ground is right, the far layer 27 cm off.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().z() = -0.03;
  const GridAccuracy b = MeasureGrid(sim, g, T);
  EXPECT_NEAR(b.ground[0].mean_m(), 0.0, 1e-6);
  EXPECT_NEAR(b.ground[3].mean_m(), 0.27, 1e-6);
}

TEST(GridAccuracy, SignedErrorsDoNotCancelInTheAbsoluteMean) {
  const sim::Simulator sim = FlatSim(40);
  // Rings alternately 20 cm high and 20 cm low: the mean is near zero, the absolute mean is not.
  const auto g = Grid([](double d) { return 0.5 + (static_cast<int>(d) % 2 == 0 ? 0.2 : -0.2); });
  const GridAccuracy a = MeasureGrid(sim, g, Eigen::Isometry3d::Identity());
  EXPECT_LT(std::abs(a.ground[3].mean_m()), 0.03);
  EXPECT_NEAR(a.ground[3].mean_abs_m(), 0.2, 1e-6);
  EXPECT_DOUBLE_EQ(a.ground[3].off_share(), 1.0);
}

// One scan at the origin sees the flat ground to the coverage radius (10 m); a grid that knows the
// ground to 7 m reads unknown none of what was seen within 5 m and the part of 5-10 m beyond 7 m.
TEST(GridAccuracy, SeenGroundTheGridReadsUnknown) {
  sim::Simulator sim = FlatSim(40);
  (void)sim.TakeScan(0);
  auto g = Grid([](double) { return 0.5; });
  const Eigen::Vector2d centre = g.Centre(g.nx / 2, g.ny / 2);
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      if ((g.Centre(x, y) - centre).norm() > 7) g.labels[g.Index(x, y)] = topo::CellLabel::kUnknown;
    }
  }
  const GridAccuracy a = MeasureGrid(sim, g, Eigen::Isometry3d::Identity());
  EXPECT_GT(a.seen_free[0], 0u);
  EXPECT_DOUBLE_EQ(a.SeenFreeUnknown(0), 0.0);
  // (100 - 49) / (100 - 25) of the 5-10 m annulus, as far as the cells resolve it.
  EXPECT_NEAR(a.SeenFreeUnknown(1), 51.0 / 75.0, 0.06);
  EXPECT_EQ(a.seen_free[3], 0u);  // beyond the coverage radius nothing counts as seen
  EXPECT_DOUBLE_EQ(a.SeenFreeUnknown(3), 0.0);
}

}  // namespace
}  // namespace cairn::evaluation
