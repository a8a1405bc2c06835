#include "cairn/loop_selector/selector.hpp"

#include <gtest/gtest.h>

#include <random>

namespace cairn::loop_selector {
namespace {

using geometry::Exp;
using geometry::Log;
using geometry::Matrix6d;
using geometry::Vector6d;

Vector6d V(double a, double b, double c, double d, double e, double f) { return (Vector6d() << a, b, c, d, e, f).finished(); }

// F and Phi of Eq. 18 against central differences of xi_n = Log(Exp(Omega)^-1 Exp(xi) Exp(Omega + w)).
TEST(Propagation, JacobiansMatchNumericDifferentiation) {
  const Vector6d omega = V(0.8, 0.1, -0.05, 0.02, -0.03, 0.3);
  const StepJacobians J = PropagationJacobians(omega);
  const double h = 1e-6;
  Matrix6d F, Phi;
  for (int i = 0; i < 6; ++i) {
    const Vector6d e = Vector6d::Unit(i) * h;
    F.col(i) = (Log(Exp(-omega) * Exp(e) * Exp(omega)) - Log(Exp(-omega) * Exp(-e) * Exp(omega))) / (2 * h);
    Phi.col(i) = (Log(Exp(-omega) * Exp(omega + e)) - Log(Exp(-omega) * Exp(omega - e))) / (2 * h);
  }
  EXPECT_LT((F - J.F).norm(), 1e-6);
  EXPECT_LT((Phi - J.Phi).norm(), 1e-6);
}

TEST(Selector, MeasurementJacobianMatchesNumericDifferentiation) {
  PredictedPose l;
  l.T_world_body = Exp(V(3, 1, 0.2, 0.05, -0.02, 0.7));
  PeerKeyframe m;
  m.T_world_body = Exp(V(1, -2, 0.1, -0.03, 0.04, -1.2));
  Eigen::Matrix<double, 6, 12> H;
  (void)InnovationCovariance(l, m, Matrix6d::Identity(), &H);
  const double h = 1e-6;
  auto z = [&](const Vector6d& xl, const Vector6d& xm) { return Log((m.T_world_body * Exp(xm)).inverse() * l.T_world_body * Exp(xl)); };
  for (int i = 0; i < 6; ++i) {
    const Vector6d e = Vector6d::Unit(i) * h;
    const Vector6d dl = (z(e, Vector6d::Zero()) - z(-e, Vector6d::Zero())) / (2 * h);
    const Vector6d dm = (z(Vector6d::Zero(), e) - z(Vector6d::Zero(), -e)) / (2 * h);
    EXPECT_LT((dl - H.col(i)).norm(), 1e-6) << i;
    EXPECT_LT((dm - H.col(6 + i)).norm(), 1e-6) << i;
  }
}

// Eq. 18 against a Monte Carlo of the motion model (Eq. 16): 10k trajectories of 20 steps.
TEST(Propagation, CovarianceMatchesMonteCarloWithinFivePercent) {
  const Vector6d omega = V(0.5, 0.0, 0.0, 0.0, 0.0, 0.05);
  Matrix6d Q = V(4e-4, 1e-4, 1e-4, 2e-5, 2e-5, 1e-4).asDiagonal();
  PredictedPose start;
  start.covariance = V(1e-3, 1e-3, 1e-4, 1e-5, 1e-5, 1e-4).asDiagonal();
  const int steps = 20, samples = 10000;
  const auto predicted = Propagate(start, std::vector<Vector6d>(steps, omega), {Q});
  ASSERT_EQ(predicted.size(), 21u);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  const Eigen::LLT<Matrix6d> q_llt(Q), s_llt(start.covariance);
  Matrix6d sum = Matrix6d::Zero();
  for (int k = 0; k < samples; ++k) {
    Vector6d g;
    for (int i = 0; i < 6; ++i) g(i) = normal(rng);
    Eigen::Isometry3d X = Exp(s_llt.matrixL() * g);
    for (int n = 0; n < steps; ++n) {
      for (int i = 0; i < 6; ++i) g(i) = normal(rng);
      X = X * Exp(omega + q_llt.matrixL() * g);
    }
    const Vector6d xi = Log(predicted.back().T_world_body.inverse() * X);
    sum += xi * xi.transpose();
  }
  const Matrix6d mc = sum / samples;
  const double rel = (mc - predicted.back().covariance).norm() / mc.norm();
  RecordProperty("relative_frobenius_error", std::to_string(rel));
  EXPECT_LT(rel, 0.05) << "Monte Carlo\n" << mc << "\nEq. 18\n" << predicted.back().covariance;
}

std::vector<PredictedPose> StraightSegment(int steps) {
  PredictedPose start;
  start.covariance = Matrix6d::Identity() * 1e-6;
  return Propagate(start, std::vector<Vector6d>(steps, V(1.0, 0, 0, 0, 0, 0)), {Matrix6d(V(1e-3, 1e-3, 1e-4, 1e-5, 1e-5, 1e-4).asDiagonal())});
}

TEST(Selector, LogDetSGrowsAlongAStraightSegment) {
  const auto predicted = StraightSegment(15);
  PeerKeyframe m;
  m.covariance = Matrix6d::Identity() * 1e-5;
  const SelectorOptions o;
  double previous = -1e300;
  for (std::size_t n = 1; n < predicted.size(); ++n) {
    m.T_world_body = predicted[n].T_world_body;
    const Matrix6d S = InnovationCovariance(predicted[n], m, o.measurement_noise);
    const double log_det = std::log(S.determinant());
    EXPECT_GT(log_det, previous) << n;
    previous = log_det;
  }
}

TEST(Selector, UtilityFallsWithDistanceAndTopKIsRanked) {
  const auto predicted = StraightSegment(10);
  std::vector<PeerKeyframe> peers;
  for (int k = 0; k < 5; ++k) {  // beside the end of the segment, 0 to 8 m off it
    PeerKeyframe m;
    m.robot = 2;
    m.keyframe = static_cast<std::uint64_t>(k);
    m.T_world_body.translation() = Eigen::Vector3d(10, 2.0 * k, 0);
    peers.push_back(m);
  }
  Region region;
  region.centre = Eigen::Vector2d(8, 0);
  SelectorOptions o;
  o.top_k = 5;
  const auto s = SelectLoops(predicted, peers, region, {}, 0.0, o);
  ASSERT_TRUE(s.ok()) << s.error();
  ASSERT_EQ(s->selected.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(s->selected[i].keyframe, i);  // nearer first
    EXPECT_EQ(s->selected[i].predicted, 10u);
    EXPECT_NEAR(s->selected[i].distance_m, 2.0 * static_cast<double>(i), 1e-9);
    EXPECT_GT(s->selected[i].utility, 0.0);
    if (i > 0) {
      EXPECT_LT(s->selected[i].utility, s->selected[i - 1].utility);
    }
  }
  // A floor on the utility keeps only the candidates above it (the two nearest here).
  SelectorOptions floor = o;
  floor.min_utility = 0.5 * (s->selected[1].utility + s->selected[2].utility);
  const auto worth = SelectLoops(predicted, peers, region, {}, 0.0, floor);
  ASSERT_EQ(worth->selected.size(), 2u);
  EXPECT_EQ(worth->selected[1].keyframe, 1u);
  o.top_k = 2;
  EXPECT_EQ(SelectLoops(predicted, peers, region, {}, 0.0, o)->selected.size(), 2u);
  // Keyframes outside R_p take no part.
  region.half_size_m = 3;
  const auto small = SelectLoops(predicted, peers, region, {}, 0.0, o);
  EXPECT_EQ(small->in_region, 2u);
}

TEST(Selector, CooldownSuppressesARecentlyClosedPair) {
  const auto predicted = StraightSegment(10);
  PeerKeyframe a, b;
  a.robot = b.robot = 3;
  a.keyframe = 7;
  b.keyframe = 8;
  a.T_world_body.translation() = Eigen::Vector3d(5, 1, 0);
  b.T_world_body.translation() = Eigen::Vector3d(5, -12, 0);
  Region region;
  region.centre = Eigen::Vector2d(5, 0);
  const std::vector<RecentLoop> recent = {{3, 7, 100.0, Eigen::Vector3d(5, 1, 0)}};
  const auto during = SelectLoops(predicted, {a, b}, region, recent, 110.0);
  ASSERT_TRUE(during.ok());
  EXPECT_EQ(during->gated, 1u);
  ASSERT_EQ(during->selected.size(), 1u);
  EXPECT_EQ(during->selected[0].keyframe, 8u);
  const auto after = SelectLoops(predicted, {a, b}, region, recent, 131.0);  // 30 s later the gate opens
  EXPECT_EQ(after->gated, 0u);
  EXPECT_EQ(after->selected.size(), 2u);
  // Another keyframe within the cooldown radius of the closed loop is gated too.
  PeerKeyframe near = a;
  near.keyframe = 9;
  near.T_world_body.translation() = Eigen::Vector3d(7, 3, 0);
  EXPECT_EQ(SelectLoops(predicted, {near}, region, recent, 110.0)->gated, 1u);
}

TEST(Selector, BoundaryIntersectionsOfThePathWithTheRegion) {
  Region region;
  region.centre = Eigen::Vector2d(0, 0);
  region.half_size_m = 10;
  // From inside out through x = 10, back in through y = 10, out through the corner (-10, -10).
  const std::vector<Eigen::Vector3d> path = {{0, 0, 0}, {20, 0, 2}, {5, 20, 2}, {5, 5, 2}, {-15, -15, 2}};
  const auto x = BoundaryIntersections(path, region);
  ASSERT_EQ(x.size(), 3u);
  EXPECT_NEAR((x[0] - Eigen::Vector3d(10, 0, 1)).norm(), 0, 1e-12);
  EXPECT_NEAR((x[1] - Eigen::Vector3d(5, 10, 2)).norm(), 0, 1e-12);
  EXPECT_NEAR((x[2] - Eigen::Vector3d(-10, -10, 2)).norm(), 0, 1e-12);
  EXPECT_TRUE(BoundaryIntersections({{1, 1, 0}, {2, 2, 0}}, region).empty());
}

TEST(Selector, BadInputIsNamed) {
  auto predicted = StraightSegment(3);
  PeerKeyframe m;
  SelectorOptions o;
  o.gamma_d = 0;
  EXPECT_EQ(SelectLoops(predicted, {m}, {}, {}, 0, o).error(), "gamma_d must be finite and > 0");
  o = {};
  o.top_k = 0;
  EXPECT_EQ(SelectLoops(predicted, {m}, {}, {}, 0, o).error(), "top_k must be at least 1");
  o = {};
  o.measurement_noise(0, 0) = 0;
  EXPECT_EQ(SelectLoops(predicted, {m}, {}, {}, 0, o).error(), "measurement noise R is not positive definite");
  o = {};
  m.covariance(0, 1) = 1;
  EXPECT_EQ(SelectLoops(predicted, {m}, {}, {}, 0, o).error(), "peers[0] covariance is not symmetric");
  m.covariance = Matrix6d::Zero();
  m.covariance(2, 2) = -1;
  EXPECT_EQ(SelectLoops(predicted, {m}, {}, {}, 0, o).error(), "peers[0] covariance is not positive semi-definite");
  predicted[1].T_world_body.translation().x() = std::nan("");
  EXPECT_EQ(SelectLoops(predicted, {}, {}, {}, 0, o).error(), "predicted[1] pose is not finite");
}

}  // namespace
}  // namespace cairn::loop_selector
