// The shared mission metrics against brute force and hand-computed cases.
#include "metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace cairn::evaluation {
namespace {

Track Line(double t0, Eigen::Vector3d a, Eigen::Vector3d b, double speed, double dt) {
  Track out;
  const double len = (b - a).norm();
  for (double s = 0, t = t0; s <= len + 1e-9; s += speed * dt, t += dt) out.push_back({t, a + (b - a) * (s / len)});
  return out;
}

// Overlap by definition, over the resampled samples, in O(n^2).
double BruteOverlap(const std::vector<Track>& tracks, const OverlapOptions& o) {
  struct S {
    double t, s, seg;
    Eigen::Vector3d p;
    std::size_t k;
  };
  std::vector<S> all;
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    const Track r = Resample(tracks[k], o.step_m);
    double s = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double seg = i ? (r[i].p - r[i - 1].p).norm() : 0.0;
      s += seg;
      all.push_back({r[i].t, s, seg, r[i].p, k});
    }
  }
  double total = 0;
  for (const S& a : all) {
    bool near = false;
    for (const S& b : all) {
      const bool earlier = b.k == a.k ? b.s <= a.s - o.own_gap_m && b.t < a.t : b.t < a.t;
      near = near || (earlier && (b.p - a.p).norm() <= o.radius_m);
    }
    if (near) total += a.seg;
  }
  return total;
}

TEST(Metrics, PathLengthAndResampleKeepTheLength) {
  const Track t = {{0, {0, 0, 0}}, {1, {3, 0, 0}}, {2, {3, 4, 0}}};
  EXPECT_DOUBLE_EQ(PathLength(t), 7.0);
  const Track r = Resample(t, 0.5);
  EXPECT_NEAR(PathLength(r), 7.0, 1e-9);
  EXPECT_EQ(r.size(), 15u);  // 0, 0.5, ..., 7
  EXPECT_NEAR(r[6].t, 1.0, 1e-9);  // 3 m along: the corner, at t = 1
  EXPECT_TRUE(r[6].p.isApprox(Eigen::Vector3d(3, 0, 0)));
}

TEST(Metrics, APeerDrivingTheSameStreetLaterOverlapsAll) {
  // r1 drives 0 -> 20 m first; r2 drives the same street 2 m beside it afterwards.
  const Track r1 = Line(0, {0, 0, 0}, {20, 0, 0}, 1.0, 0.1);
  const Track r2 = Line(30, {0, 1, 0}, {20, 1, 0}, 1.0, 0.1);
  const Overlap o = OverlapDistance({r1, r2});
  EXPECT_NEAR(o.per_robot_m[0], 0.0, 1e-9);
  EXPECT_NEAR(o.per_robot_m[1], 20.0, 0.3);
  // Side by side at once: each drives where the other was a moment before (duplicated work).
  const Track r3 = Line(0, {0, 1, 0}, {20, 1, 0}, 1.0, 0.1);
  const Overlap both = OverlapDistance({r1, r3});
  EXPECT_NEAR(both.per_robot_m[0], 20.0, 0.3);
  EXPECT_NEAR(both.per_robot_m[1], 20.0, 0.3);
  // Far apart: nothing.
  EXPECT_NEAR(OverlapDistance({r1, Line(0, {0, 5, 0}, {20, 5, 0}, 1.0, 0.1)}).total_m, 0.0, 1e-9);
}

TEST(Metrics, DrivingBackOverOwnPathOverlapsButTheStretchJustDrivenDoesNot) {
  Track out = Line(0, {0, 0, 0}, {20, 0, 0}, 1.0, 0.1);
  const Track back = Line(out.back().t + 0.1, {20, 0.5, 0}, {0, 0.5, 0}, 1.0, 0.1);
  out.insert(out.end(), back.begin(), back.end());
  OverlapOptions o;
  const Overlap ov = OverlapDistance({out}, o);
  // Back over the street, less the stretch after the turn where the outbound samples within the
  // radius are under own_gap_m of path behind: 20 - x with 2 (20 - x) + 0.5 - sqrt(r^2 - 0.5^2) = gap.
  const double lost = (o.own_gap_m - 0.5 - std::sqrt(o.radius_m * o.radius_m - 0.25)) / 2;
  EXPECT_NEAR(ov.total_m, 20.0 - lost, 0.4);
  EXPECT_NEAR(OverlapDistance({Line(0, {0, 0, 0}, {50, 0, 0}, 1.0, 0.1)}).total_m, 0.0, 1e-9);
}

TEST(Metrics, OverlapMatchesBruteForceOnRandomWalks) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> turn(0, 0.4);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Track> tracks;
    for (int k = 0; k < 3; ++k) {
      Track t;
      Eigen::Vector3d p(static_cast<double>(k), 0, 0);
      double yaw = 0;
      for (int i = 0; i < 300; ++i) {
        t.push_back({0.1 * i + 0.03 * k, p});
        yaw += turn(rng);
        p += 0.12 * Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
      }
      tracks.push_back(t);
    }
    OverlapOptions o;
    o.radius_m = 1.0;
    o.own_gap_m = 3.0;
    EXPECT_NEAR(OverlapDistance(tracks, o).total_m, BruteOverlap(tracks, o), 1e-6) << "trial " << trial;
  }
}

TEST(Metrics, BalanceAndExplorationTime) {
  EXPECT_DOUBLE_EQ(PathBalance({10, 10, 10}), 1.0);
  EXPECT_NEAR(PathBalance({10, 20}), 1.0 - 5.0 / 15.0, 1e-12);
  EXPECT_DOUBLE_EQ(PathBalance({}), 0.0);
  const std::vector<std::pair<double, double>> cov = {{0, 0.1}, {10, 0.5}, {20, 0.91}, {30, 0.95}};
  EXPECT_DOUBLE_EQ(*ExplorationTime(cov, 0.9), 20.0);
  EXPECT_FALSE(ExplorationTime(cov, 0.99).has_value());
}

}  // namespace
}  // namespace cairn::evaluation
