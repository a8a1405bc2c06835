#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "cairn/sim/lidar.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/world.hpp"
#include "cairn/topo/block_table.hpp"
#include "cairn/topo/fused_graph.hpp"
#include "cairn/topo/graph_distances.hpp"
#include "cairn/topo/subgraph.hpp"
#include "cairn/topo/traversability.hpp"
#include "cairn/topo/voxel_map.hpp"

namespace cairn::topo {
namespace {

// A flat 60 m yard: a 20 m wall at x = 5, a parked car, a 10 cm curb and a canopy 2 m up.
sim::World Yard() {
  sim::World w;
  w.name = "yard";
  w.min = {-30, -30};
  w.max = {30, 30};
  w.terrain = sim::FlatTerrain(w.min, w.max, 0.0, 2.0);
  w.boxes.push_back({{5, 0, 1}, {0.4, 20, 2}, 0, sim::Material::kBuilding});      // wall
  w.boxes.push_back({{-6, 4, 0.75}, {4, 2, 1.5}, 0, sim::Material::kCar});    // car
  w.boxes.push_back({{0, -8, 0.05}, {6, 1, 0.1}, 0, sim::Material::kSidewalk});       // curb
  w.boxes.push_back({{-6, -6, 2.5}, {3, 3, 1}, 0, sim::Material::kFoliage});   // canopy
  return w;
}

// Flat open ground, 2 * half_m across (1 m terrain cells).
sim::World Field(const char* name, double half_m) {
  sim::World w;
  w.name = name;
  w.min = {-half_m, -half_m};
  w.max = {half_m, half_m};
  w.terrain = sim::FlatTerrain(w.min, w.max, 0.0, 1.0);
  return w;
}

// Boxes that block a robot on the ground (the curb and the canopy do not).
std::vector<sim::Box> Obstacles(const sim::World& w) { return {w.boxes[0], w.boxes[1]}; }

double DistanceToBox(const Eigen::Vector2d& p, const sim::Box& b) {
  const Eigen::Vector2d d = ((p - b.center.head<2>()).cwiseAbs() - 0.5 * b.size.head<2>()).cwiseMax(0.0);
  return d.norm();
}

double SegmentDistanceToBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const sim::Box& box) {
  double d = 1e9;
  for (int i = 0; i <= 200; ++i) d = std::min(d, DistanceToBox(a + (b - a) * (i / 200.0), box));
  return d;
}

std::vector<Eigen::Vector3f> Scan(const sim::Scene& scene, const sim::LidarModel& model, const Eigen::Isometry3d& T, std::uint64_t key) {
  return sim::CastScan(scene, model, T, -1, key, true).xyz;
}

Eigen::Isometry3d SensorAt(double x, double y, double yaw = 0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.8);
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

struct Mapped {
  sim::World world = Yard();
  sim::Scene scene{world};
  sim::LidarModel lidar = *sim::LidarPreset("vlp16");
  VoxelMap map;
  std::vector<Eigen::Isometry3d> poses;
  bool lay_ring_ground = false;

  /// Drives through the corners, a keyframe every 2 m (laying ground between each scan's rings).
  explicit Mapped(const std::vector<Eigen::Vector2d>& corners, bool ring_ground = false) : lay_ring_ground(ring_ground) {
    Stop(corners.front());
    for (std::size_t i = 1; i < corners.size(); ++i) {
      const Eigen::Vector2d a = corners[i - 1], b = corners[i];
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 2.0)));
      for (int j = 1; j <= n; ++j) Stop(a + (b - a) * (static_cast<double>(j) / n));
    }
  }
  void Stop(const Eigen::Vector2d& s) {
    poses.push_back(SensorAt(s.x(), s.y(), 0.3 * static_cast<double>(poses.size())));
    const std::vector<Eigen::Vector3f> scan = Scan(scene, lidar, poses.back(), poses.size());
    map.Integrate(scan, poses.back());
    if (lay_ring_ground) {
      Eigen::Isometry3d T_base_sensor = Eigen::Isometry3d::Identity();
      T_base_sensor.translation().z() = poses.back().translation().z();
      map.AddLaidGround(GroundBetweenRings(scan, T_base_sensor), poses.back());
    }
    map.AddFootprint({s.x(), s.y(), 0.0}, 0.5);
  }
};

TEST(VoxelMap, RaysMissEveryVoxelTheyCrossAndHitTheirEnd) {
  VoxelMap map;
  const Eigen::Isometry3d T = SensorAt(0.05, 0.13);
  const std::vector<Eigen::Vector3f> points = {{3.3f, 1.7f, -0.6f}, {-2.1f, 0.4f, 0.9f}};
  const auto stats = map.Integrate(points, T);
  EXPECT_EQ(stats.rays, 2u);
  for (const auto& ps : points) {
    const Eigen::Vector3d o = T.translation(), p = T * ps.cast<double>();
    const VoxelMap::Key end = map.KeyOf(p);
    EXPECT_EQ(map.State(end), VoxelState::kOccupied);
    // Brute force: every voxel a fine sampling of the ray passes through was crossed.
    for (int i = 0; i < 4000; ++i) {
      const VoxelMap::Key k = map.KeyOf(o + (p - o) * (i / 4000.0));
      if (k == end || (p.z() < o.z() && k.z() <= end.z())) continue;  // the ground guard
      ASSERT_NE(map.Find(k), nullptr) << "sample " << i;
      EXPECT_GE(map.Find(k)->misses, 1);
    }
  }
  map.Integrate(points, T, -1);  // removing the scan leaves nothing
  for (const auto& ps : points) EXPECT_EQ(map.State(map.KeyOf(T * ps.cast<double>())), VoxelState::kUnknown);
}

// A bumper's mark on a place the scans saw through hundreds of times (urban-M 101: 20 hits
// against 192-1561 misses left every marked voxel free, and the robot stood at a curb for 438 s):
// the marked voxels are occupied, stay so through as many misses again as they had, and fade
// only after more.
TEST(VoxelMap, AMarkOutweighsTheRaysSeenBeforeAndFadesOnlyAfterAsManyAgain) {
  VoxelMap map;
  const Eigen::Isometry3d T = SensorAt(0, 0);
  const std::vector<Eigen::Vector3f> through = {{6.0f, 0.1f, 0.06f}};  // rising from 0.8 m, along y = 0.1
  const VoxelMap::Key k = map.KeyOf({2.1, 0.1, T.translation().z() + 0.06 * 2.1 / 6.0});
  for (int i = 0; i < 300; ++i) map.Integrate(through, T);
  ASSERT_NE(map.Find(k), nullptr);
  const int before = map.Find(k)->misses;
  ASSERT_GE(before, 300);
  ASSERT_EQ(map.State(k), VoxelState::kFree);
  ASSERT_EQ(map.State(k + VoxelMap::Key(3, 0, 0)), VoxelState::kFree);
  map.MarkOccupied(map.Centre(k), 0.25);
  EXPECT_EQ(map.State(k), VoxelState::kOccupied);
  EXPECT_EQ(map.State(k + VoxelMap::Key(1, 0, 0)), VoxelState::kOccupied);  // the disc, not one voxel
  EXPECT_EQ(map.State(k + VoxelMap::Key(3, 0, 0)), VoxelState::kFree);      // outside it
  for (int i = 0; i < before - 2; ++i) map.Integrate(through, T);
  EXPECT_EQ(map.State(k), VoxelState::kOccupied) << map.Find(k)->hits << " hits, " << map.Find(k)->misses << " misses";
  for (int i = 0; i < before / 2 + 10; ++i) map.Integrate(through, T);
  EXPECT_EQ(map.State(k), VoxelState::kFree);
  // An unseen place: the floor of 20 misses holds.
  VoxelMap fresh;
  fresh.MarkOccupied({1, 1, 0.5}, 0.1);
  const VoxelMap::Key f = fresh.KeyOf({1, 1, 0.5});
  ASSERT_EQ(fresh.State(f), VoxelState::kOccupied);
  const Voxel& v = *fresh.Find(f);
  EXPECT_GE(v.hits, 0.3 * (v.hits + 20));
  EXPECT_NEAR(v.z_sum / v.hits, 0.5, 1e-4);
}

TEST(VoxelMap, AScanIntegratedAndRemovedLeavesAnEmptyMap) {
  Mapped m({{0, 0}});
  EXPECT_GT(m.map.block_count(), 100u);
  m.map.Integrate(Scan(m.scene, m.lidar, m.poses[0], 1), m.poses[0], -1);
  m.map.AddFootprint({0, 0, 0}, 0.5, -1);
  std::size_t observed = 0;
  m.map.ForEachObserved({-500, -500, -50}, {500, 500, 50}, [&](const VoxelMap::Key&, const Voxel&) { ++observed; });
  EXPECT_EQ(observed, 0u);
}

TEST(VoxelMap, LaidGroundChangesNoVoxelAndComesOutAgain) {
  VoxelMap map;
  const Eigen::Isometry3d T = SensorAt(1, 2);
  const std::vector<Eigen::Vector3f> points = {{5.1f, 0.1f, -0.7f}, {5.12f, 0.12f, -0.68f}, {9.1f, 3.1f, -0.7f}, {std::nanf(""), 0, 0}};
  map.AddLaidGround(points, T);
  std::size_t observed = 0;
  map.ForEachObserved({-500, -500, -50}, {500, 500, 50}, [&](const VoxelMap::Key&, const Voxel&) { ++observed; });
  EXPECT_EQ(observed, 0u);  // no voxel hit, none missed
  const VoxelMap::Key k = map.KeyOf(T * Eigen::Vector3d(5.1, 0.1, -0.7));
  EXPECT_NEAR(map.LaidGround(k.x(), k.y()), 0.11, 1e-5);  // two points share a column: the mean of 0.1 and 0.12
  const VoxelMap::Key far = map.KeyOf(T * Eigen::Vector3d(9.1, 3.1, -0.7));
  EXPECT_NEAR(map.LaidGround(far.x(), far.y()), 0.1, 1e-5);
  EXPECT_TRUE(std::isnan(map.LaidGround(k.x() + 3, k.y())));
  map.AddLaidGround(points, T, -1);
  EXPECT_TRUE(std::isnan(map.LaidGround(k.x(), k.y())));
  EXPECT_TRUE(std::isnan(map.LaidGround(far.x(), far.y())));
}

// Laid ground stands in only where no ground was observed, and is labelled as observed ground
// would be: level ground traversable, a step a step, something standing on it an obstacle.
TEST(Traversability, LaidGroundStandsOnlyWhereNoGroundWasObserved) {
  const auto in_frame = [](const Eigen::Isometry3d& T_map_sensor, const std::vector<Eigen::Vector3f>& map_points) {
    std::vector<Eigen::Vector3f> out;
    for (const auto& p : map_points) out.push_back((T_map_sensor.inverse() * p.cast<double>()).cast<float>());
    return out;
  };
  VoxelMap map;
  // Observed ground, x 0-4, y 0-4, seen from above.
  std::vector<Eigen::Vector3f> ground;
  for (double x = 0.1; x < 4; x += 0.2) {
    for (double y = 0.1; y < 4; y += 0.2) ground.push_back(Eigen::Vector3f(x, y, 0.05f));
  }
  Eigen::Isometry3d above = Eigen::Isometry3d::Identity();
  above.translation() = Eigen::Vector3d(2, 2, 3);
  map.Integrate(in_frame(above, ground), above);
  // A canopy 0.4-0.6 m up at x 4.5-5, y 5.5-6, seen from a low sensor whose rays to a wall
  // beyond the grid pass under it.
  std::vector<Eigen::Vector3f> low_scan;
  for (double y = 5.52; y < 6; y += 0.05) {
    for (double z = 0.42; z < 0.6; z += 0.05) low_scan.push_back(Eigen::Vector3f(4.7f, y, z));  // its face
  }
  for (double y = 4.5; y < 7; y += 0.02) low_scan.push_back(Eigen::Vector3f(10.5f, y, 0.35f));
  Eigen::Isometry3d low = Eigen::Isometry3d::Identity();
  low.translation() = Eigen::Vector3d(2, 5.75, 0.3);
  map.Integrate(in_frame(low, low_scan), low);
  // Laid ground: level with the observed ground at x 4-6 (and y 5-7, under the canopy), a
  // plateau a step up at x 6-8, y 0-4, and a point inside the observed square 0.3 m up.
  std::vector<Eigen::Vector3f> laid;
  for (double x = 4.1; x < 8; x += 0.2) {
    for (double y = 0.1; y < 4; y += 0.2) laid.push_back(Eigen::Vector3f(x, y, x < 6 ? 0.05f : 0.4f));
  }
  for (double x = 4.1; x < 6; x += 0.2) {
    for (double y = 5.1; y < 7; y += 0.2) laid.push_back(Eigen::Vector3f(x, y, 0.05f));
  }
  laid.push_back(Eigen::Vector3f(1.1f, 1.1f, 0.35f));
  map.AddLaidGround(laid, Eigen::Isometry3d::Identity());
  const TraversabilityGrid g = ComputeTraversability(map, {0, 0}, {8, 7}, 0.0);
  const auto ground_at = [&](const Eigen::Vector2d& p) { return g.ground_z[g.Index(g.CellOf(p).x(), g.CellOf(p).y())]; };
  EXPECT_EQ(g.LabelAt({1.1, 1.1}), CellLabel::kTraversable);  // observed ground wins
  EXPECT_NEAR(ground_at({1.1, 1.1}), 0.05, 0.01);
  EXPECT_EQ(g.LabelAt({5.1, 0.5}), CellLabel::kTraversable);  // level laid ground beside it
  EXPECT_NEAR(ground_at({5.1, 0.5}), 0.05, 1e-4);
  EXPECT_EQ(g.LabelAt({5.5, 6.5}), CellLabel::kTraversable);  // and beside the canopy
  EXPECT_EQ(g.LabelAt({4.7, 5.7}), CellLabel::kObstacle);     // under it: blocked, as seen
  EXPECT_EQ(g.LabelAt({5.9, 0.5}), CellLabel::kUntraversable);  // both sides of the step
  EXPECT_EQ(g.LabelAt({6.1, 0.5}), CellLabel::kUntraversable);
  std::size_t plateau = 0, plateau_traversable = 0;
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      const Eigen::Vector2d c = g.Centre(x, y);
      if (c.x() > 6.3 && c.x() < 8 && c.y() < 4) ++plateau, plateau_traversable += g.Label(x, y) == CellLabel::kTraversable;
    }
  }
  EXPECT_EQ(plateau_traversable, plateau);  // flat in itself
  // Without the laid ground, the columns are unknown.
  map.AddLaidGround(laid, Eigen::Isometry3d::Identity(), -1);
  const TraversabilityGrid bare = ComputeTraversability(map, {0, 0}, {8, 7}, 0.0);
  EXPECT_EQ(bare.LabelAt({5.1, 0.5}), CellLabel::kUnknown);
  EXPECT_EQ(bare.LabelAt({6.5, 0.5}), CellLabel::kUnknown);
  // Where ground was observed, the laid ground changed nothing.
  std::size_t observed = 0;
  for (std::size_t i = 0; i < bare.ground_z.size(); ++i) {
    if (std::isnan(bare.ground_z[i]) || bare.Centre(static_cast<int>(i % bare.nx), static_cast<int>(i / bare.nx)).x() > 4) continue;
    ++observed;
    EXPECT_EQ(g.ground_z[i], bare.ground_z[i]);
  }
  EXPECT_GT(observed, 300u);
}

TEST(VoxelMap, ExclusionsDropAnotherRobotsPoints) {
  sim::World w = Yard();
  w.boxes.push_back({{3, 3, 0.6}, {1, 0.8, 1.2}, 0, sim::Material::kRobot});  // a robot standing there
  sim::Scene scene(w);
  const auto lidar = *sim::LidarPreset("vlp16");
  VoxelMap map;
  const auto stats = map.Integrate(Scan(scene, lidar, SensorAt(0, 0), 1), SensorAt(0, 0), 1, {Exclusion{{3, 3, 0}, 0.8, 1.5}});
  EXPECT_GT(stats.excluded, 20u);
  const collision::Occupancy occ = map.Occupied({2.3, 2.3, 0.2}, {3.7, 3.7, 1.4});
  for (std::uint8_t byte : occ.bits) EXPECT_EQ(byte, 0);
}

// With and without the ground laid between the rings (none of the cells reads wrong either way;
// before the walk told a face's foot from ground and took no step for a slope, 4 of 24416 read
// wrong with it, at the end of the wall).
TEST(Traversability, LabelsMatchTheWorld) {
  std::size_t checked_free_without = 0;
  for (const bool ring_ground : {false, true}) {
    SCOPED_TRACE(ring_ground ? "with ring ground" : "without");
    Mapped m({{0, 0}, {-8, 0}, {-10, -8}, {0, -12}}, ring_ground);
    const TraversabilityGrid g = ComputeTraversability(m.map, {-20, -20}, {20, 20}, 0.0);
    const auto obstacles = Obstacles(m.world);
    std::size_t checked_free = 0, checked_blocked = 0, wrong = 0;
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        const CellLabel l = g.Label(x, y);
        if (l == CellLabel::kUnknown) continue;
        const Eigen::Vector2d c = g.Centre(x, y);
        double clearance = 1e9;
        for (const auto& b : obstacles) clearance = std::min(clearance, DistanceToBox(c, b));
        if (clearance > 0.45) {  // two cells from any obstacle: must be drivable (curb and canopy included)
          ++checked_free;
          wrong += l != CellLabel::kTraversable;
        } else if (clearance == 0.0 && l != CellLabel::kUntraversable) {
          ++checked_blocked;
          wrong += l != CellLabel::kObstacle;
        }
      }
    }
    EXPECT_GT(checked_free, 5000u);
    EXPECT_GT(checked_blocked, 30u);
    EXPECT_LE(wrong, (checked_free + checked_blocked) / 200) << wrong << " wrong of " << checked_free + checked_blocked;
    // Under the canopy and on the curb.
    EXPECT_EQ(g.LabelAt({-6, -6}), CellLabel::kTraversable);
    EXPECT_EQ(g.LabelAt({0, -8}), CellLabel::kTraversable);
    if (ring_ground) {
      EXPECT_GT(checked_free, 11 * checked_free_without / 10);  // more of the free ground is known
    }
    checked_free_without = checked_free;
  }
}

// One scan of open ground from a VLP-16 0.75 m up, with a 0.5 m box 6 m out along +x: the ground
// laid between its rings lies on the ground, fills the gap between the -5 and -3 degree rings
// (8.6 and 14.3 m) where nothing stood, and nothing past the box along it (what the box hides
// stays unseen) or past the -3 degree ring (the next, at 43 m, is too far to bridge). Integrated
// with the scan, the gap reads traversable in the grid, where the scan alone leaves it unknown.
TEST(RingGround, TheGapBetweenTwoRingsIsLaidWithGroundWhereNothingStood) {
  sim::World w = Field("field", 60);
  w.boxes.push_back({{6.5, 0, 0.25}, {1, 2, 0.5}, 0, sim::Material::kCar});
  const sim::Scene scene(w);
  Eigen::Isometry3d T_base_sensor = Eigen::Isometry3d::Identity();
  T_base_sensor.translation() = Eigen::Vector3d(0, 0, 0.75);
  const std::vector<Eigen::Vector3f> scan = Scan(scene, *sim::LidarPreset("vlp16"), T_base_sensor, 1);
  const std::vector<Eigen::Vector3f> laid = GroundBetweenRings(scan, T_base_sensor);
  ASSERT_GT(laid.size(), 5000u);
  std::size_t in_gap = 0;
  double abs_z = 0;
  for (const Eigen::Vector3f& q : laid) {
    const Eigen::Vector3d p = T_base_sensor * q.cast<double>();
    const double r = p.head<2>().norm(), bearing = std::atan2(p.y(), p.x());
    // (Up to the lowest hit on the box's face, a few cm up, the ramp is below any step.)
    EXPECT_NEAR(p.z(), 0.0, 0.12) << "at " << p.transpose();
    abs_z += std::abs(p.z()) / static_cast<double>(laid.size());
    EXPECT_LT(r, 14.5) << "at " << p.transpose();
    if (std::abs(bearing) < 0.1) {
      EXPECT_LT(r, 6.0) << "behind the box at " << p.transpose();
    }
    in_gap += r > 9 && r < 14;
  }
  EXPECT_GT(in_gap, laid.size() / 2);
  EXPECT_LT(abs_z, 0.02);
  // In the grid: the annulus 10.5-12.5 m off the box's side.
  VoxelMap alone, with;
  alone.Integrate(scan, T_base_sensor);
  with.Integrate(scan, T_base_sensor);
  with.AddLaidGround(laid, T_base_sensor);
  const auto share_traversable = [](const TraversabilityGrid& g) {
    std::size_t cells = 0, known = 0;
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        const Eigen::Vector2d c = g.Centre(x, y);
        if (c.norm() < 10.5 || c.norm() >= 12.5 || c.x() > 0) continue;
        ++cells;
        known += g.Label(x, y) == CellLabel::kTraversable;
      }
    }
    return static_cast<double>(known) / static_cast<double>(cells);
  };
  EXPECT_LT(share_traversable(ComputeTraversability(alone, {-30, -30}, {30, 30}, 0.0)), 0.2);
  EXPECT_GT(share_traversable(ComputeTraversability(with, {-30, -30}, {30, 30}, 0.0)), 0.9);
  RingGroundConfig off;
  off.max_gap_m = 0;
  EXPECT_TRUE(GroundBetweenRings(scan, T_base_sensor, off).empty());
  EXPECT_TRUE(GroundBetweenRings({}, T_base_sensor).empty());
}

// What the walk along a bin must not take for ground to bridge to. A wall 20 m out: the -1 degree
// ring meets it 0.4 m up, 5.7 m past the last ground ring, and only the +1 degree ring's hit above
// it at the same range tells its face from a rise of the ground (laid up to it, the ground ramped
// to 0.4 m). A slab 0.15 m high from x = 10 m on (a sidewalk past its curb): the ring on the slab
// is a step above the ring before it, and a line between them would lay a ramp over the road and
// the curb; the step ends the walk. Every laid point lies on the road within the walk's tolerance
// (a face lower than the rings' spacing there is one return, as ground is: the -3 degree ring
// meets the curb's face 3-7 cm up where the slab's edge lies 13-15 m out, and the ground is laid
// up to it), 1 cm on average; the ground before the wall is laid, and nothing on the slab.
TEST(RingGround, AFarFaceOrAStepIsNoGroundToBridgeTo) {
  Eigen::Isometry3d T_base_sensor = Eigen::Isometry3d::Identity();
  T_base_sensor.translation() = Eigen::Vector3d(0, 0, 0.75);
  const auto lidar = *sim::LidarPreset("vlp16");
  for (const bool slab : {false, true}) {
    SCOPED_TRACE(slab ? "slab" : "wall");
    sim::World w = Field("field", 60);
    if (slab) {
      w.boxes.push_back({{20, 0, 0.075}, {20, 40, 0.15}, 0, sim::Material::kSidewalk});
    } else {
      w.boxes.push_back({{20.2, 0, 1.5}, {0.4, 20, 3}, 0, sim::Material::kBuilding});
    }
    const sim::Scene scene(w);
    const std::vector<Eigen::Vector3f> laid = GroundBetweenRings(Scan(scene, lidar, T_base_sensor, 1), T_base_sensor);
    ASSERT_GT(laid.size(), 3000u);
    std::size_t before_wall = 0, on_slab = 0;
    double abs_z = 0;
    for (const Eigen::Vector3f& q : laid) {
      const Eigen::Vector3d p = T_base_sensor * q.cast<double>();
      EXPECT_NEAR(p.z(), 0.0, 0.08) << "at " << p.transpose();
      abs_z += std::abs(p.z()) / static_cast<double>(laid.size());
      before_wall += p.x() > 9 && std::abs(p.y()) < 0.3 * p.x();
      on_slab += p.x() > 10 && std::abs(p.y()) < 20;
    }
    EXPECT_LT(abs_z, 0.01);
    if (slab) {
      EXPECT_EQ(on_slab, 0u);
    } else {
      EXPECT_GT(before_wall, 100u);
    }
  }
}

// A scan seen from a pose whose height is off by dz lies dz off the map's ground: the offset
// comes back with the opposite sign, on a 3.4 degree slope too (it compares heights in the same
// cells), and an offset too large for drift, a scan without ground or a map without ground
// gives none.
TEST(GroundLock, TheOffsetLaysTheScansGroundOnTheMaps) {
  sim::World w = Field("slope", 30);
  for (int y = 0; y < w.terrain.ny; ++y) {
    for (int x = 0; x < w.terrain.nx; ++x) w.terrain.z[static_cast<std::size_t>(y * w.terrain.nx + x)] = static_cast<float>(0.06 * (w.terrain.origin.x() + x * w.terrain.cell));
  }
  w.boxes.push_back({{5, 0, 1}, {0.4, 20, 2}, 0, sim::Material::kBuilding});
  const sim::Scene scene(w);
  const auto lidar = *sim::LidarPreset("vlp16");
  const auto sensor = [&](double x, double y) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(x, y, w.terrain.Height(x, y) + 0.8);
    return T;
  };
  VoxelMap map;
  std::uint64_t key = 1;
  for (double x = -10; x <= 0; x += 2) {
    const Eigen::Isometry3d T = sensor(x, 1.0);
    map.Integrate(Scan(scene, lidar, T, key++), T);
  }
  const TraversabilityGrid grid = ComputeTraversability(map, {-25, -20}, {10, 20}, 0.0);
  const Eigen::Isometry3d truth = sensor(-3, -1);
  const std::vector<Eigen::Vector3f> scan = Scan(scene, lidar, truth, key++);
  const auto offset_at = [&](double dz) {
    Eigen::Isometry3d predicted = truth;
    predicted.translation().z() += dz;
    std::vector<Eigen::Vector3f> points;
    for (const auto& p : scan) points.push_back((predicted * p.cast<double>()).cast<float>());
    return GroundOffset(grid, points, predicted.translation() - Eigen::Vector3d(0, 0, 0.8));
  };
  for (const double dz : {0.0, 0.04, -0.07, 0.095}) {
    const auto o = offset_at(dz);
    ASSERT_TRUE(o.has_value()) << "dz " << dz;
    EXPECT_NEAR(*o, -dz, 0.01) << "dz " << dz;
  }
  EXPECT_FALSE(offset_at(0.2).has_value()) << "0.2 m between keyframes is no drift";
  EXPECT_FALSE(GroundOffset(grid, {}, truth.translation()).has_value());
  EXPECT_FALSE(GroundOffset(ComputeTraversability(VoxelMap{}, {-25, -20}, {10, 20}, 0.0), scan, truth.translation()).has_value());
}


// The yard driven around the wall (up one side, down the other), its traversability grid with
// every keyframe as a seed, and a builder whose horizon covers it all.
struct AroundTheWall {
  Mapped m{{{0, -12}, {0, 12}, {8, 12}, {8, -12}}};
  SubgraphConfig config = [] {
    SubgraphConfig c;
    c.horizon_m = 50;
    return c;
  }();
  SubgraphBuilder builder{config};
  KeyframePose pose = [this](std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return m.poses.at(k); };
  TraversabilityGrid g = [this] {
    std::vector<Eigen::Vector2d> seeds;
    for (const auto& T : m.poses) seeds.push_back(T.translation().head<2>());
    return ComputeTraversability(m.map, {-28, -28}, {28, 28}, 0.0, {}, seeds);
  }();
};

TEST(Subgraph, EdgesKeepTheFootprintOffObstaclesAndTheWallSplitsTheYard) {
  AroundTheWall fixture;
  auto& [m, config, builder, pose, g] = fixture;
  const SubgraphDelta d = builder.Update(0, m.poses[0], m.map, g, pose);
  EXPECT_EQ(d.seq, 1u);
  EXPECT_GT(d.vertices.size(), 500u);
  EXPECT_GT(d.edges.size(), 2 * d.vertices.size());
  std::unordered_map<std::uint32_t, Eigen::Vector3d> at;
  for (const auto& v : d.vertices) {
    at[v.id] = m.poses[0] * v.offset;
    const bool curb = DistanceToBox(at[v.id].head<2>(), m.world.boxes[2]) < 0.3;  // on or at the edge of the curb
    EXPECT_TRUE(std::abs(at[v.id].z()) < 0.05 || (curb && std::abs(at[v.id].z() - 0.1) < 0.05)) << "a vertex off the ground at " << at[v.id].transpose();
  }
  for (const auto& e : d.edges) {
    for (const auto& b : Obstacles(m.world)) {
      EXPECT_GE(SegmentDistanceToBox(at[e.a].head<2>(), at[e.b].head<2>(), b), config.robot.radius_m - 0.2)
          << "edge " << at[e.a].transpose() << " -> " << at[e.b].transpose();
    }
    EXPECT_LE(e.cost, config.edge_max_m + 1e-9);
  }
  // Nothing new from the same map: no delta, no sequence number spent.
  EXPECT_TRUE(builder.Update(0, m.poses[0], m.map, g, pose).empty());
  EXPECT_EQ(builder.last_seq(), 1u);
  // A peer fuses it; the way from one side of the wall to the other goes round its end.
  FusedGraph fused;
  const auto anchors = [&](const std::string&, std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return m.poses.at(k); };
  fused.Offer("a", d, anchors, nullptr);
  EXPECT_EQ(fused.node_count(), d.vertices.size());
  EXPECT_EQ(fused.edge_count(), d.edges.size());
  const int from = fused.Nearest({2, 0, 0}, 1.0), to = fused.Nearest({8, 0, 0}, 1.0);
  ASSERT_GE(from, 0);
  ASSERT_GE(to, 0);
  const auto path = fused.ShortestPath(from, to);
  ASSERT_TRUE(path.has_value());
  EXPECT_GT(path->cost, 2 * std::hypot(3.0, 10.0) - 1.0);
  EXPECT_NEAR(path->cost, fused.Distances(from)[static_cast<std::size_t>(to)], 1e-9);
}

TEST(Subgraph, GroundCutOffOrUnknownForNowKeepsItsEdgesGroundSeenBlockedLosesThem) {
  // The graph is rebuilt from grids that change as the robot moves: ground that another
  // obstacle cuts off from the robot (unreachable) or that is out of the map's reach for now
  // (unknown) must not cost the graph its vertices or edges (it split into islands that came and
  // went); ground seen blocked must.
  AroundTheWall fixture;
  auto& [m, config, builder, pose, g] = fixture;
  const SubgraphDelta built = builder.Update(0, m.poses[0], m.map, g, pose);
  ASSERT_GT(built.edges.size(), 1000u);

  TraversabilityGrid later = g;
  for (int y = 0; y < later.ny; ++y) {
    for (int x = 0; x < later.nx; ++x) {
      CellLabel& l = later.labels[later.Index(x, y)];
      const Eigen::Vector2d c = later.Centre(x, y);
      if (c.x() > 5.5 && l == CellLabel::kTraversable) l = CellLabel::kUnreachable;
      if (c.y() > 8) l = CellLabel::kUnknown;
    }
  }
  const SubgraphDelta unchanged = builder.Update(0, m.poses[0], m.map, later, pose);
  EXPECT_TRUE(unchanged.removed.empty()) << unchanged.removed.size() << " vertices removed";
  EXPECT_TRUE(unchanged.removed_edges.empty()) << unchanged.removed_edges.size() << " edges removed";

  const Eigen::Vector2d block(-3, -4);
  for (int y = 0; y < later.ny; ++y) {
    for (int x = 0; x < later.nx; ++x) {
      if ((later.Centre(x, y) - block).norm() < 1.0) later.labels[later.Index(x, y)] = CellLabel::kObstacle;
    }
  }
  const SubgraphDelta cut = builder.Update(0, m.poses[0], m.map, later, pose);
  EXPECT_FALSE(cut.removed.empty());  // (their edges go with them)
  const double reach = 1.0 + config.robot.radius_m + 0.2;
  std::unordered_map<std::uint32_t, Eigen::Vector2d> at;
  for (const auto& v : built.vertices) at[v.id] = (m.poses[0] * v.offset).head<2>();
  for (std::uint32_t id : cut.removed) EXPECT_LT((at.at(id) - block).norm(), reach) << "vertex at " << at.at(id).transpose();
  for (const auto& e : cut.removed_edges) {
    const Eigen::Vector2d a = at.at(e.a), b = at.at(e.b);
    double d = 1e9;
    for (int i = 0; i <= 20; ++i) d = std::min(d, (a + (b - a) * (i / 20.0) - block).norm());
    EXPECT_LT(d, reach) << "edge " << a.transpose() << " -> " << b.transpose();
  }
}

TEST(Subgraph, GroundSeenBlockedFromAfarKeepsWhatWasBuiltThereFromNearLosesIt) {
  // Flat ground seen 15-25 m away reads as steps in rings (the tilt errors of the keyframes that
  // saw it differ by tenths of a degree): a vertex goes only when a keyframe within
  // removal_radius_m sees its ground blocked.
  AroundTheWall fixture;
  auto& [m, config, builder, pose, g] = fixture;
  const SubgraphDelta built = builder.Update(0, m.poses[0], m.map, g, pose);
  const Eigen::Vector2d block(-3, 8);
  std::size_t under = 0;
  for (const auto& v : built.vertices) under += ((m.poses[0] * v.offset).head<2>() - block).norm() < 1.0;
  ASSERT_GT(under, 0u);
  TraversabilityGrid later = g;
  for (int y = 0; y < later.ny; ++y) {
    for (int x = 0; x < later.nx; ++x) {
      if ((later.Centre(x, y) - block).norm() < 1.0) later.labels[later.Index(x, y)] = CellLabel::kUntraversable;
    }
  }
  ASSERT_GT((m.poses[0].translation().head<2>() - block).norm(), config.removal_radius_m + 5.0);
  const SubgraphDelta afar = builder.Update(0, m.poses[0], m.map, later, pose);
  EXPECT_TRUE(afar.removed.empty()) << afar.removed.size() << " vertices removed from " << (m.poses[0].translation().head<2>() - block).norm() << " m";
  EXPECT_TRUE(afar.removed_edges.empty()) << afar.removed_edges.size() << " edges removed";
  // The keyframe nearest the place sees the same: now they go.
  std::size_t nearest = 0;
  for (std::size_t k = 0; k < m.poses.size(); ++k) {
    if ((m.poses[k].translation().head<2>() - block).norm() < (m.poses[nearest].translation().head<2>() - block).norm()) nearest = k;
  }
  ASSERT_LT((m.poses[nearest].translation().head<2>() - block).norm(), config.removal_radius_m);
  const SubgraphDelta near = builder.Update(static_cast<std::uint32_t>(nearest), m.poses[nearest], m.map, later, pose);
  EXPECT_FALSE(near.removed.empty());
  // Without the radius (0), the far keyframe's word removes them too.
  SubgraphConfig anywhere = config;
  anywhere.removal_radius_m = 0;
  SubgraphBuilder old(anywhere);
  ASSERT_FALSE(old.Update(0, m.poses[0], m.map, g, pose).empty());
  EXPECT_FALSE(old.Update(0, m.poses[0], m.map, later, pose).removed.empty());
}

// The fused graph of one robot's first keyframe in the yard of Mapped({0, 0}, {-8, 0}, {-8, -10}).
FusedGraph YardGraph() {
  Mapped m({{0, 0}, {-8, 0}, {-8, -10}});
  SubgraphBuilder builder;
  const auto pose = [&](std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return m.poses.at(k); };
  const auto d = builder.Update(0, m.poses[0], m.map, ComputeTraversability(m.map, {-22, -22}, {22, 22}, 0.0), pose);
  FusedGraph fused;
  fused.Offer("a", d, [&](const std::string&, std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return m.poses.at(k); }, nullptr);
  return fused;
}

// Robot h's vertices 0-5, 10 m apart on a line, with edges 0-1, 1-2 and 3-4 (5 stands alone).
FusedGraph ChainsByHand() {
  SubgraphDelta hand;
  hand.seq = 1;
  for (std::uint32_t v = 0; v < 6; ++v) hand.vertices.push_back({v, 0, Eigen::Vector3d(10.0 * v, 0, 0)});
  hand.edges = {{0, 1, 10}, {1, 2, 10}, {3, 4, 10}};
  FusedGraph graph;
  graph.Offer("h", hand, [](const std::string&, std::uint32_t) -> std::optional<Eigen::Isometry3d> { return Eigen::Isometry3d::Identity(); }, nullptr);
  return graph;
}

// A* against Dijkstra on every pair of a sample, and the path's edges add up to its cost.
TEST(FusedGraph, AStarMatchesDijkstra) {
  const FusedGraph fused = YardGraph();
  int checked = 0;
  for (int from = 0; from < fused.node_capacity(); from += 97) {
    const auto dist = fused.Distances(from);
    for (int to = 0; to < fused.node_capacity(); to += 31) {
      const auto path = fused.ShortestPath(from, to);
      if (!std::isfinite(dist[static_cast<std::size_t>(to)])) {
        EXPECT_FALSE(path.has_value());
        continue;
      }
      ASSERT_TRUE(path.has_value());
      EXPECT_NEAR(path->cost, dist[static_cast<std::size_t>(to)], 1e-9);
      double sum = 0;
      for (std::size_t i = 0; i + 1 < path->nodes.size(); ++i) sum += fused.Adjacent(path->nodes[i]).at(path->nodes[i + 1]);
      EXPECT_NEAR(sum, path->cost, 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

// Components against reachability: two nodes share a component exactly when Dijkstra from one
// reaches the other.
TEST(FusedGraph, ComponentsAreTheSetsDijkstraReaches) {
  const FusedGraph fused = YardGraph();
  const std::vector<int> component = fused.Components();
  ASSERT_EQ(component.size(), static_cast<std::size_t>(fused.node_capacity()));
  for (int from = 0; from < fused.node_capacity(); from += 13) {
    if (!fused.Alive(from)) {
      EXPECT_EQ(component[static_cast<std::size_t>(from)], -1);
      continue;
    }
    const auto dist = fused.Distances(from);
    for (int to = 0; to < fused.node_capacity(); ++to) {
      if (!fused.Alive(to)) continue;
      EXPECT_EQ(std::isfinite(dist[static_cast<std::size_t>(to)]), component[static_cast<std::size_t>(from)] == component[static_cast<std::size_t>(to)]) << from << " -> " << to;
    }
  }
  // Two chains and a lone vertex, by hand: three components, numbered in node order.
  const FusedGraph small = ChainsByHand();
  std::vector<int> of(6);
  for (std::uint32_t v = 0; v < 6; ++v) of[v] = small.Components()[static_cast<std::size_t>(small.NodeOf("h", v))];
  EXPECT_EQ(of, (std::vector<int>{0, 0, 0, 1, 1, 2}));
}

// The snapshot's one-to-many costs are Dijkstra's over the whole graph, to the last bit, however
// early a query stops; targets that are no node, or a start that is none, cost infinity.
TEST(GraphDistances, TheCostsToTheTargetsAreDijkstrasExactly) {
  const FusedGraph fused = YardGraph();
  const GraphDistances distances(fused);
  std::vector<int> targets;
  for (int to = 0; to < fused.node_capacity(); to += 23) targets.push_back(to);
  const std::vector<int> few = {targets[1], targets[1], -1, fused.node_capacity() + 5};
  int finite = 0;
  for (int from = 0; from < fused.node_capacity(); from += 41) {
    const std::vector<double> all = fused.Distances(from);
    const std::vector<double> got = distances.From(from, targets);
    ASSERT_EQ(got.size(), targets.size());
    for (std::size_t i = 0; i < targets.size(); ++i) {
      EXPECT_EQ(got[i], all[static_cast<std::size_t>(targets[i])]) << from << " -> " << targets[i];
      finite += std::isfinite(got[i]) ? 1 : 0;
    }
    const std::vector<double> some = distances.From(from, few);
    EXPECT_EQ(some[0], all[static_cast<std::size_t>(targets[1])]);
    EXPECT_EQ(some[1], some[0]);
    EXPECT_TRUE(std::isinf(some[2]) && std::isinf(some[3]));
  }
  EXPECT_GT(finite, 100);
  EXPECT_TRUE(std::isinf(distances.From(-1, targets).front()));
  // Two chains by hand: no way across, the costs along a chain summed.
  const FusedGraph small = ChainsByHand();
  const std::vector<int> ends = {small.NodeOf("h", 2), small.NodeOf("h", 4)};
  const std::vector<double> from0 = GraphDistances(small).From(small.NodeOf("h", 0), ends);
  EXPECT_DOUBLE_EQ(from0[0], small.Distances(small.NodeOf("h", 0))[static_cast<std::size_t>(ends[0])]);
  EXPECT_GT(from0[0], 0.0);
  EXPECT_TRUE(std::isinf(from0[1]));
}

// The block table against an ordered map on coordinates that collide under its mask and cross
// the sign: every block found where it was added and nowhere else, at a fixed address.
TEST(BlockTable, FindsWhatWasAddedAndNothingElseAsItGrows) {
  struct Cell {
    int value = 0;
  };
  BlockTable<3, Cell> table;
  std::map<std::tuple<int, int, int>, Cell*> reference;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3i c((i * 37) % 101 - 50, (i * 11) % 13 - 6, i % 7 == 0 ? -(i / 7) : i / 3);
    Cell& cell = table.FindOrAdd(c);
    auto [it, fresh] = reference.try_emplace({c.x(), c.y(), c.z()}, &cell);
    if (fresh) cell.value = i;
    EXPECT_EQ(it->second, &cell);
  }
  EXPECT_EQ(table.size(), reference.size());
  for (const auto& [key, cell] : reference) {
    const auto& [x, y, z] = key;
    EXPECT_EQ(table.Find(Eigen::Vector3i{x, y, z}), cell);
  }
  EXPECT_EQ(table.Find(Eigen::Vector3i(1000, 1000, 1000)), nullptr);
  const BlockTable<2, Cell> plane;
  EXPECT_EQ(plane.Find(Eigen::Vector2i(0, 0)), nullptr);
}

// Two robots map overlapping ground; fusing both leaves one node per place, and deltas apply in
// order whatever order they come in.
TEST(FusedGraph, OverlappingSubgraphsFuseWithoutDuplicates) {
  Mapped ma({{-8, 0}, {-8, -10}}), mb({{-6, -4}, {-2, -10}});  // b starts where a went
  SubgraphBuilder a, b;
  const auto pa = [&](std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return ma.poses.at(k); };
  const auto pb = [&](std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return mb.poses.at(k); };
  const auto da = a.Update(0, ma.poses[0], ma.map, ComputeTraversability(ma.map, {-25, -25}, {15, 15}, 0.0), pa);
  const auto db1 = b.Update(0, mb.poses[0], mb.map, ComputeTraversability(mb.map, {-25, -25}, {15, 15}, 0.0), pb);
  // b drives on and maps more: a second delta.
  for (const Eigen::Vector2d& s : {Eigen::Vector2d(-6, -12), Eigen::Vector2d(-10, -13), Eigen::Vector2d(-14, -14)}) mb.Stop(s);
  const auto db2 = b.Update(static_cast<std::uint32_t>(mb.poses.size() - 1), mb.poses.back(), mb.map, ComputeTraversability(mb.map, {-35, -35}, {5, 5}, 0.0), pb);
  ASSERT_EQ(db2.seq, 2u);
  ASSERT_FALSE(db2.vertices.empty());

  bool b_known = false;  // b's keyframe odometry has not arrived yet
  const auto anchors = [&](const std::string& r, std::uint32_t k) -> std::optional<Eigen::Isometry3d> {
    if (r == "a") return ma.poses.at(k);
    if (!b_known) return std::nullopt;
    return mb.poses.at(k);
  };
  FusedGraph fused;
  fused.Offer("a", da, anchors, nullptr);
  fused.Offer("b", db2, anchors, nullptr);  // early: waits for 1
  ASSERT_EQ(fused.MissingRanges().size(), 1u);
  EXPECT_EQ(fused.MissingRanges()[0].second, (std::pair<std::uint64_t, std::uint64_t>{1, 1}));
  fused.Offer("b", db1, anchors, nullptr);  // anchors unknown: waits
  EXPECT_EQ(fused.LastApplied("b"), 0u);
  b_known = true;
  fused.Retry(anchors, nullptr);
  EXPECT_EQ(fused.LastApplied("b"), 2u);
  EXPECT_TRUE(fused.MissingRanges().empty());
  fused.Offer("b", db1, anchors, nullptr);  // a repeat
  EXPECT_EQ(fused.stats().duplicates, 1u);
  EXPECT_GT(fused.stats().vertices_merged, 100u);
  // One node per place: no two nodes of different robots' first members within the merge radius.
  const std::size_t total = da.vertices.size() + db1.vertices.size() + db2.vertices.size();
  EXPECT_EQ(fused.stats().vertices_added + fused.stats().vertices_merged, total);
  EXPECT_LE(fused.node_count(), fused.stats().vertices_added);
  for (int i = 0; i < fused.node_capacity(); ++i) {
    if (!fused.Alive(i)) continue;
    const int n = fused.Nearest(fused.Position(i), 0.45);
    EXPECT_EQ(n, i) << "node " << i << " has a twin at " << fused.Position(i).transpose();
  }
  // The robots' graphs are joined: b's far corner reaches a's start.
  const int from = fused.Nearest({-14, -14, 0}, 1.0), to = fused.Nearest({-8, 0, 0}, 1.0);
  ASSERT_GE(from, 0);
  ASSERT_GE(to, 0);
  EXPECT_TRUE(fused.ShortestPath(from, to).has_value());
  // An edge check that refuses everything keeps new edges out.
  FusedGraph strict;
  strict.Offer("a", da, anchors, [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return false; });
  EXPECT_EQ(strict.edge_count(), 0u);
  EXPECT_EQ(strict.stats().edges_blocked, da.edges.size());
}

TEST(Subgraph, ApplyingTheDeltasRebuildsTheGraph) {
  Mapped m({{0, 0}, {-8, 0}});
  SubgraphBuilder live;
  const auto pose = [&](std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return m.poses.at(k); };
  std::vector<SubgraphDelta> log;
  log.push_back(live.Update(0, m.poses[0], m.map, ComputeTraversability(m.map, {-22, -22}, {22, 22}, 0.0), pose));
  // An obstacle appears across edges: the edges through what is seen of it go.
  sim::World w = m.world;
  w.boxes.push_back({{-3, 0, 0.6}, {1.2, 1.2, 1.2}, 0, sim::Material::kProp});
  sim::Scene scene(w);
  m.poses.push_back(SensorAt(-1, 0));
  m.map.Integrate(Scan(scene, m.lidar, m.poses.back(), 5), m.poses.back());
  log.push_back(live.Update(2, m.poses.back(), m.map, ComputeTraversability(m.map, {-22, -22}, {22, 22}, 0.0), pose));
  EXPECT_FALSE(log.back().removed_edges.empty());
  SubgraphBuilder replay;
  for (const auto& d : log) replay.Apply(d);
  EXPECT_EQ(replay.vertex_count(), live.vertex_count());
  EXPECT_EQ(replay.edge_count(), live.edge_count());
  EXPECT_EQ(replay.last_seq(), 2u);
}

}  // namespace
}  // namespace cairn::topo
