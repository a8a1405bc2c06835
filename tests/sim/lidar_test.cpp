// The LiDAR against analytic geometry: a plane, a box and a cylinder, to 1 mm; and repeatable.
#include <gtest/gtest.h>

#include <cmath>

#include "cairn/sim/lidar.hpp"
#include "cairn/sim/rng.hpp"
#include "cairn/sim/scene.hpp"

namespace cairn::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

World Empty() {
  World w;
  w.min = {-50, -50};
  w.max = {50, 50};
  w.terrain = FlatTerrain(w.min, w.max, 0.0, 2.0);
  return w;
}

// Distance along the ray o + t d to the plane z = 0 (or inf).
double PlaneHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d) { return d.z() < 0 ? -o.z() / d.z() : INFINITY; }

// Slab test against an axis-aligned box.
double BoxHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  double t0 = 0, t1 = INFINITY;
  for (int k = 0; k < 3; ++k) {
    const double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
    t0 = std::max(t0, std::min(a, b));
    t1 = std::min(t1, std::max(a, b));
  }
  return t0 <= t1 ? t0 : INFINITY;
}

// A vertical cylinder (side only) of radius r around (cx, cy), between z0 and z1.
double CylinderHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double cx, double cy, double r, double z0, double z1) {
  const double ox = o.x() - cx, oy = o.y() - cy;
  const double a = d.x() * d.x() + d.y() * d.y(), b = 2 * (ox * d.x() + oy * d.y()), c = ox * ox + oy * oy - r * r;
  const double disc = b * b - 4 * a * c;
  if (a == 0 || disc < 0) return INFINITY;
  const double t = (-b - std::sqrt(disc)) / (2 * a);
  const double z = o.z() + t * d.z();
  return (t > 0 && z >= z0 && z <= z1) ? t : INFINITY;
}

[[maybe_unused]] Eigen::Vector3d RandomDir(Stream& rng, double el_lo, double el_hi) {
  const double az = rng.Uniform(-kPi, kPi), el = rng.Uniform(el_lo, el_hi);
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

TEST(Lidar, HitsAPlaneToAMillimetre) {
  World w = Empty();
  Scene scene(w);
  Stream rng(1, 1);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o(rng.Uniform(-20, 20), rng.Uniform(-20, 20), rng.Uniform(0.3, 3.0));
    const Eigen::Vector3d d = RandomDir(rng, -1.4, -0.05);
    const double want = PlaneHit(o, d);
    const Eigen::Vector3d at = o + want * d;
    if (std::abs(at.x()) > 49 || std::abs(at.y()) > 49) continue;  // beyond the terrain's edge
    const Hit h = scene.Cast(o, d, 200);
    ASSERT_TRUE(h.hit());
    EXPECT_NEAR(h.t, want, 1e-3);
    EXPECT_EQ(h.material, Material::kGround);
    ++hits;
  }
  EXPECT_GT(hits, 1500);
}

TEST(Lidar, HitsABoxToAMillimetre) {
  World w = Empty();
  const Eigen::Vector3d c(8, 3, 2), size(4, 6, 4);
  w.boxes.push_back({c, size, 0.0, Material::kBuilding});
  Scene scene(w);
  Stream rng(2, 1);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o(rng.Uniform(-5, 0), rng.Uniform(-5, 10), rng.Uniform(0.5, 3.5));
    // Aim around the box: faces, edges, misses above and beside it, the ground before it.
    const Eigen::Vector3d target = c + Eigen::Vector3d(rng.Uniform(-3, 3), rng.Uniform(-4.5, 4.5), rng.Uniform(-2.5, 3));
    const Eigen::Vector3d d = (target - o).normalized();
    const double want = std::min(BoxHit(o, d, c - size / 2, c + size / 2), PlaneHit(o, d));
    if (!std::isfinite(want)) continue;
    const Eigen::Vector3d at = o + want * d;
    if (std::abs(at.x()) > 49 || std::abs(at.y()) > 49) continue;
    const Hit h = scene.Cast(o, d, 200);
    ASSERT_TRUE(h.hit());
    EXPECT_NEAR(h.t, want, 1e-3);
    hits += h.material == Material::kBuilding;
  }
  EXPECT_GT(hits, 800);
}

TEST(Lidar, HitsACylinderToAMillimetre) {
  World w = Empty();
  w.cylinders.push_back({{5, 0}, 0.8, 0.0, 6.0, Material::kPole});
  Scene scene(w);
  Stream rng(3, 1);
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d o(rng.Uniform(-3, 1), rng.Uniform(-3, 3), rng.Uniform(0.5, 3));
    // Aim near the axis so that incidence stays away from grazing.
    const Eigen::Vector3d target(5, rng.Uniform(-0.5, 0.5), rng.Uniform(0.5, 5));
    const Eigen::Vector3d d = (target - o).normalized();
    const double want = CylinderHit(o, d, 5, 0, 0.8, 0, 6);
    if (!std::isfinite(want)) continue;
    const Hit h = scene.Cast(o, d, 200);
    ASSERT_TRUE(h.hit());
    EXPECT_NEAR(h.t, want, 1e-3);
    EXPECT_EQ(h.material, Material::kPole);
    ++hits;
  }
  EXPECT_GT(hits, 2000);
}

TEST(Lidar, OrganizedScanGeometry) {
  World w = Empty();
  Scene scene(w);
  const LidarModel m = *LidarPreset("vlp16");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 1.0);
  const Scan s = CastScan(scene, m, T, -1, 0, /*noise=*/false);
  ASSERT_EQ(s.rows, 16);
  ASSERT_EQ(s.cols, 1800);
  // Row 15 (-15 deg) hits the ground at 1 / tan(15 deg) horizontally, in every column.
  const double want = 1.0 / std::sin(15 * kPi / 180);
  for (int c = 0; c < s.cols; c += 37) EXPECT_NEAR(s.range[s.Index(15, c)], want, 1e-3);
  // Upward beams see nothing in an empty world.
  EXPECT_EQ(s.range[s.Index(0, 0)], 0.0f);
  EXPECT_TRUE(std::isnan(s.xyz[s.Index(0, 0)].x()));
  // Column W/2 looks forward (+x), column W/4 left (+y).
  EXPECT_GT(s.xyz[s.Index(15, 900)].x(), 3.0f);
  EXPECT_NEAR(s.xyz[s.Index(15, 900)].y(), 0.0f, 0.01f);
  EXPECT_GT(s.xyz[s.Index(15, 450)].y(), 3.0f);
}

TEST(Lidar, SameKeySameScanOtherKeyOtherNoise) {
  World w = Empty();
  w.boxes.push_back({{10, 0, 2}, {2, 20, 4}, 0.3, Material::kBuilding});
  Scene scene(w);
  const LidarModel m = *LidarPreset("hdl32");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 0.8);
  const Scan a = CastScan(scene, m, T, -1, 42), b = CastScan(scene, m, T, -1, 42), c = CastScan(scene, m, T, -1, 43);
  EXPECT_EQ(a.range, b.range);
  EXPECT_NE(a.range, c.range);
  // Noise has the configured size: compare with the exact scan.
  const Scan exact = CastScan(scene, m, T, -1, 42, false);
  double sum = 0, sum2 = 0;
  int n = 0, dropped = 0;
  for (std::size_t i = 0; i < a.range.size(); ++i) {
    if (exact.range[i] <= 0) continue;
    if (a.range[i] <= 0) {
      ++dropped;
      continue;
    }
    const double e = a.range[i] - exact.range[i];
    sum += e;
    sum2 += e * e;
    ++n;
  }
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(sum / n, 0.0, 0.002);
  EXPECT_NEAR(std::sqrt(sum2 / n), m.range_noise_m, 0.1 * m.range_noise_m);
  EXPECT_NEAR(static_cast<double>(dropped) / (n + dropped), m.dropout, 0.5 * m.dropout);
}

TEST(Lidar, RobotsSeeEachOtherButNotThemselves) {
  World w = Empty();
  Scene scene(w);
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = Eigen::Isometry3d::Identity();
  b.translation() = Eigen::Vector3d(5, 0, 0);
  scene.SetRobots({{a, {0.8, 0.6, 0.5}}, {b, {0.8, 0.6, 0.5}}});
  // From robot 0's sensor: a ray down through its own body hits the ground, not the body.
  const Hit own = scene.Cast({0, 0, 0.75}, Eigen::Vector3d(0.2, 0, -1).normalized(), 10, 0);
  ASSERT_TRUE(own.hit());
  EXPECT_EQ(own.robot, -1);
  EXPECT_EQ(own.material, Material::kGround);
  // Towards robot 1: its body (front face at x = 4.6).
  const Hit other = scene.Cast({0, 0, 0.3}, {1, 0, 0}, 10, 0);
  ASSERT_TRUE(other.hit());
  EXPECT_EQ(other.robot, 1);
  EXPECT_NEAR(other.t, 4.6, 1e-3);
}

TEST(Lidar, PresetsAndErrors) {
  EXPECT_EQ(LidarPreset("hdl64")->rows(), 64);
  EXPECT_NEAR(LidarPreset("hdl64")->elevation_deg.back(), -24.8, 1e-9);
  EXPECT_EQ(LidarPreset("hdl32")->rows(), 32);
  EXPECT_EQ(LidarPreset("os0-128")->rows(), 128);
  EXPECT_NEAR(LidarPreset("os0-128")->elevation_deg.front(), 45, 1e-9);
  EXPECT_EQ(LidarPreset("os1-64")->columns, 1024);
  EXPECT_NEAR(LidarPreset("os1-128")->elevation_deg.back(), -22.5, 1e-9);
  for (const std::string& name : LidarPresetNames()) EXPECT_TRUE(LidarPreset(name).ok()) << name;
  auto bad = LidarPreset("ouster");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error(), "unknown LiDAR 'ouster' (vlp16, hdl32, hdl64, os0-128, os1-64, os1-128, or rows:fov_up_deg:fov_down_deg[:cols])");
}

// Any spinning LiDAR by rows and field of view (and columns): beams evenly spaced from up to down;
// every malformed spec is refused with what is wrong.
TEST(Lidar, AGenericSpinningLidarFromRowsAndFieldOfView) {
  const auto m = LidarPreset("32:15:-25:1024");
  ASSERT_TRUE(m.ok()) << m.error();
  EXPECT_EQ(m->rows(), 32);
  EXPECT_EQ(m->columns, 1024);
  EXPECT_NEAR(m->elevation_deg.front(), 15, 1e-12);
  EXPECT_NEAR(m->elevation_deg.back(), -25, 1e-12);
  EXPECT_NEAR(m->elevation_deg[1] - m->elevation_deg[0], -40.0 / 31, 1e-12);
  EXPECT_EQ(LidarPreset("16:15:-15")->columns, 1800);
  const std::pair<const char*, const char*> bad[] = {
      {"16:15", "expected rows:fov_up_deg:fov_down_deg[:cols]"},
      {"16:15:-15:900:1", "expected rows:fov_up_deg:fov_down_deg[:cols]"},
      {"16:up:-15", "'up' is not a number"},
      {"16:15:-15:", "'' is not a number"},
      {"16.5:15:-15", "rows must be a whole number in [2, 512]"},
      {"1:15:-15", "rows must be a whole number in [2, 512]"},
      {"16:-15:15", "up above down"},
      {"16:95:-15", "within [-90, 90] deg"},
      {"16:15:-15:8", "cols must be a whole number in [16, 8192]"},
      {"16:nan:-15", "'nan' is not a number"},
  };
  for (const auto& [spec, why] : bad) {
    const auto r = LidarPreset(spec);
    ASSERT_FALSE(r.ok()) << spec;
    EXPECT_NE(r.error().find(why), std::string::npos) << spec << ": " << r.error();
    EXPECT_NE(r.error().find(std::string("'") + spec + "'"), std::string::npos) << r.error();
  }
}

}  // namespace
}  // namespace cairn::sim
