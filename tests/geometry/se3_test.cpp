#include "cairn/geometry/se3.hpp"

#include <gtest/gtest.h>

#include <random>

#include "support/se3_expect.hpp"

namespace cairn::geometry {
namespace {

Vector6d RandomTangent(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Vector6d xi;
  for (int i = 0; i < 6; ++i) xi(i) = u(rng);
  return xi;
}

// The matrix exponential of xi^ (4x4) by its series: the reference for Exp.
Eigen::Matrix4d SeriesExp(const Vector6d& xi) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.topLeftCorner<3, 3>() = Hat(xi.tail<3>());
  X.topRightCorner<3, 1>() = xi.head<3>();
  Eigen::Matrix4d term = Eigen::Matrix4d::Identity(), sum = Eigen::Matrix4d::Identity();
  for (int k = 1; k < 40; ++k) {
    term = term * X / k;
    sum += term;
  }
  return sum;
}

TEST(Se3, ExpMatchesTheMatrixSeries) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Vector6d xi = RandomTangent(rng, i < 100 ? 2.0 : 1e-5);
    EXPECT_LT((Exp(xi).matrix() - SeriesExp(xi)).norm(), 1e-10) << xi.transpose();
  }
}

TEST(Se3, LogInvertsExpIncludingNearPi) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < 200; ++i) {
    Vector6d xi = RandomTangent(rng, 1.5);
    if (i % 4 == 0) xi.tail<3>() = xi.tail<3>().normalized() * (M_PI - 1e-7);
    if (i % 4 == 1) xi.tail<3>() *= 1e-9;
    EXPECT_LT((Log(Exp(xi)) - xi).norm(), 1e-6) << xi.transpose();
  }
  EXPECT_LT(Log(Eigen::Isometry3d::Identity()).norm(), 1e-15);
}

TEST(Se3, AdjointMovesTangentsBetweenFrames) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Isometry3d T = Exp(RandomTangent(rng, 2.0));
    const Vector6d xi = RandomTangent(rng, 0.5);
    const Eigen::Isometry3d lhs = T * Exp(xi) * T.inverse();
    EXPECT_TRUE(testing::PoseNear(lhs, Exp(Adjoint(T) * xi), 1e-10, 1e-10));
  }
}

TEST(Se3, JacobiansMatchFiniteDifferences) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 50; ++i) {
    const Vector6d xi = RandomTangent(rng, 1.5);
    Matrix6d Jl_num, Jr_num;
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      const Vector6d d = Vector6d::Unit(k) * h;
      Jl_num.col(k) = (Log(Exp(xi + d) * Exp(xi).inverse()) - Log(Exp(xi - d) * Exp(xi).inverse())) / (2 * h);
      Jr_num.col(k) = (Log(Exp(xi).inverse() * Exp(xi + d)) - Log(Exp(xi).inverse() * Exp(xi - d))) / (2 * h);
    }
    EXPECT_LT((LeftJacobian(xi) - Jl_num).norm(), 1e-6);
    EXPECT_LT((RightJacobian(xi) - Jr_num).norm(), 1e-6);
    const Eigen::Vector3d phi = xi.tail<3>();
    EXPECT_LT((LeftJacobianSO3(phi) * LeftJacobianInverseSO3(phi) - Eigen::Matrix3d::Identity()).norm(), 1e-10);
    EXPECT_LT((RightJacobianSO3(phi) - LeftJacobianSO3(-phi)).norm(), 1e-12);
  }
}

TEST(Se3, UpperTriangleRoundTrips) {
  double u[21];
  for (int i = 0; i < 21; ++i) u[i] = i + 1;
  const Matrix6d M = FromUpperTriangle(u);
  EXPECT_EQ(M(0, 0), 1);
  EXPECT_EQ(M(0, 5), 6);
  EXPECT_EQ(M(1, 1), 7);
  EXPECT_EQ(M(5, 5), 21);
  EXPECT_EQ(M, M.transpose());
  double back[21];
  ToUpperTriangle(M, back);
  for (int i = 0; i < 21; ++i) EXPECT_EQ(back[i], u[i]);
}

TEST(Se3, DifferenceIsTranslationAndAngle) {
  const Eigen::Isometry3d a = MakePose({1, 2, 3}, Eigen::Quaterniond::Identity());
  const Eigen::Isometry3d b = MakePose({1, 2, 5}, Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY())));
  const PoseError e = Difference(a, b);
  EXPECT_NEAR(e.translation, 2.0, 1e-12);
  EXPECT_NEAR(e.rotation, 0.3, 1e-12);
}

TEST(Se3, PlanarPosesParseAndNameTheBadItem) {
  const auto poses = ParsePlanarPoses("1,2,0.5;-3.5,4,-1");
  ASSERT_TRUE(poses.ok()) << poses.error();
  ASSERT_EQ(poses->size(), 2u);
  EXPECT_EQ((*poses)[1], Eigen::Vector3d(-3.5, 4, -1));
  const Eigen::Isometry3d T = PlanarPose(1, 2, 0.5);
  EXPECT_NEAR((T * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1 + std::cos(0.5), 2 + std::sin(0.5), 0)).norm(), 0, 1e-12);
  for (const char* bad : {"", "1,2", "1,2,3;x,1,2", "1;2;3", "1,2,3,4", "1,2,nan"}) {
    const auto r = ParsePlanarPoses(bad);
    EXPECT_FALSE(r.ok()) << bad;
  }
  EXPECT_NE(ParsePlanarPoses("1,2,3;x,1,2").error().find("pose 2 'x,1,2'"), std::string::npos);
}

}  // namespace
}  // namespace cairn::geometry
