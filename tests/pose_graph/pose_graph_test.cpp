#include "cairn/pose_graph/pose_graph.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "cairn/pose_graph/between.hpp"
#include "cairn/pose_graph/g2o.hpp"
#include "support/se3_expect.hpp"

namespace cairn::pose_graph {
namespace {

std::string TempFile(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("cairn_pg_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path.string();
}

PoseGraph Chain(int n) {
  PoseGraph g;
  for (int i = 0; i < n; ++i) {
    g.nodes[i] = geometry::MakePose({1.0 * i, 0, 0}, Eigen::Quaterniond::Identity());
    if (i > 0) {
      Edge e;
      e.from = i - 1;
      e.to = i;
      e.T_from_to = geometry::MakePose({1, 0, 0}, Eigen::Quaterniond::Identity());
      g.edges.push_back(e);
    }
  }
  return g;
}

TEST(PoseGraph, ComponentsFollowTheEdges) {
  PoseGraph g = Chain(3);
  g.nodes[10] = Eigen::Isometry3d::Identity();
  g.nodes[11] = Eigen::Isometry3d::Identity();
  Edge e;
  e.from = 10;
  e.to = 11;
  g.edges.push_back(e);
  g.nodes[20] = Eigen::Isometry3d::Identity();
  const auto c = g.Components();
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0], (std::vector<NodeId>{0, 1, 2}));
  EXPECT_EQ(c[1], (std::vector<NodeId>{10, 11}));
  EXPECT_EQ(c[2], (std::vector<NodeId>{20}));
}

TEST(PoseGraph, ValidateNamesTheFirstBadNodeOrEdge) {
  EXPECT_TRUE(Validate(Chain(4)).ok());
  PoseGraph nan = Chain(3);
  nan.nodes[1].translation().x() = std::nan("");
  EXPECT_EQ(Validate(nan).error(), "node 1: pose is not finite");
  PoseGraph unknown = Chain(3);
  unknown.edges[1].to = 7;
  EXPECT_EQ(Validate(unknown).error(), "edge 1 (1-7): names an unknown node");
  PoseGraph indefinite = Chain(3);
  indefinite.edges[0].information(3, 3) = -1;
  EXPECT_EQ(Validate(indefinite).error(), "edge 0 (0-1): information matrix is not positive definite");
  PoseGraph asym = Chain(3);
  asym.edges[0].information(0, 1) = 0.5;
  EXPECT_EQ(Validate(asym).error(), "edge 0 (0-1): information matrix is not symmetric");
  PoseGraph self = Chain(3);
  self.edges[0].to = 0;
  EXPECT_EQ(Validate(self).error(), "edge 0 (0-0): edge joins node 0 to itself");
  PoseGraph skew = Chain(2);
  skew.nodes[1].linear() *= 2;
  EXPECT_EQ(Validate(skew).error(), "node 1: pose rotation is not a rotation");
}

// torus3D's edges: Omega_tt = 100 I, Omega_RR = 400 I -> tau 100, kappa 200 (PROVENANCE.md).
TEST(PoseGraph, SeSyncWeightsAndObjectiveByHand) {
  geometry::Matrix6d info = geometry::Matrix6d::Identity() * 100;
  info.bottomRightCorner<3, 3>() *= 4;
  double kappa, tau;
  SeSyncWeights(info, &kappa, &tau);
  EXPECT_NEAR(tau, 100, 1e-9);
  EXPECT_NEAR(kappa, 200, 1e-9);

  PoseGraph g = Chain(2);
  g.edges[0].information = info;
  auto poses = g.nodes;
  EXPECT_NEAR(SeSyncObjective(g, poses), 0, 1e-12);
  // Moving node 1 by 0.1 m costs tau 0.01; rotating it by a about z costs kappa ||R - I||_F^2 =
  // kappa (4 - 4 cos a) with t_ij unchanged.
  poses[1].translation().y() += 0.1;
  EXPECT_NEAR(SeSyncObjective(g, poses), 100 * 0.01, 1e-9);
  poses = g.nodes;
  const double a = 0.2;
  poses[1].linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(SeSyncObjective(g, poses), 200 * (4 - 4 * std::cos(a)), 1e-9);
}

TEST(G2o, RoundTripsPosesEdgesAndInformation) {
  PoseGraph g = Chain(4);
  g.nodes[2] = geometry::MakePose({1, 2, 3}, Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized())));
  g.edges[1].information(0, 3) = g.edges[1].information(3, 0) = 0.25;
  Edge loop;
  loop.from = 0;
  loop.to = 3;
  loop.T_from_to = geometry::MakePose({3, 0.1, 0}, Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ())));
  g.edges.push_back(loop);
  const auto path = TempFile("rt.g2o", "");
  ASSERT_TRUE(WriteG2o(path, g).ok());
  const auto file = ReadG2o(path);
  ASSERT_TRUE(file.ok()) << file.error();
  EXPECT_EQ(file->repaired.information, 0);
  const PoseGraph* back = &file->graph;
  ASSERT_EQ(back->nodes.size(), 4u);
  ASSERT_EQ(back->edges.size(), 4u);
  EXPECT_TRUE(testing::PoseNear(back->nodes.at(2), g.nodes.at(2), 1e-12, 1e-12));
  EXPECT_EQ(back->edges[1].information, g.edges[1].information);
  EXPECT_EQ(back->edges[0].kind, EdgeKind::kOdometry);
  EXPECT_EQ(back->edges[3].kind, EdgeKind::kLoop);
  EXPECT_TRUE(testing::PoseNear(back->edges[3].T_from_to, loop.T_from_to, 1e-12, 1e-12));
  std::filesystem::remove(path);
}

TEST(G2o, BadFilesNameLineAndProblem) {
  EXPECT_EQ(ReadG2o("/nonexistent.g2o").error(), "/nonexistent.g2o: cannot open the g2o file");
  const std::string v = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";
  const std::string info = " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n";
  struct Case {
    std::string text, error;
  } cases[] = {
      {v + "VERTEX_SE2 2 0 0 0\n", ":3: unsupported line 'VERTEX_SE2' (VERTEX_SE3:QUAT and EDGE_SE3:QUAT only)"},
      {v + "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n", ":3: vertex 0 defined twice"},
      {"VERTEX_SE3:QUAT 0 0 0\n", ":1: vertex needs x y z qx qy qz qw"},
      {"VERTEX_SE3:QUAT 0 0 0 0 0 0 0 0\n", ":1: zero quaternion"},
      {v + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 0 0\n", ":3: edge needs the 21 values of its information matrix"},
      {v + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 -1 0 0 0 0 0 -1 0 0 0 0 -1 0 0 0 -1 0 0 -1 0 -1\n",
       ":3: information matrix has no positive eigenvalue"},
      {v + "EDGE_SE3:QUAT 0 5 1 0 0 0 0 0 1" + info, ": edge 0-5 names an unknown vertex"},
      {"# only a comment\n", ": no vertices"},
  };
  for (const auto& c : cases) {
    const auto path = TempFile("bad.g2o", c.text);
    const auto r = ReadG2o(path);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.error(), path + c.error);
    std::filesystem::remove(path);
  }
}

// Not positive definite only through its cross terms (z against roll, as in SE-Sync's
// cubicle.g2o): both diagonal blocks are kept, the cross blocks dropped. Indefinite within a
// diagonal block: the nearest positive-definite matrix. --strict refuses either at its line.
TEST(G2o, RepairsWhatIsNotPositiveDefiniteCountsItAndStrictRefusesIt) {
  const std::string v = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\nVERTEX_SE3:QUAT 2 2 0 0 0 0 0 1\n";
  // Upper triangle row-major: I(2,3) = 50 against I(2,2) = I(3,3) = 10.
  const std::string cross = "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 100 0 0 0 0 0 100 0 0 0 0 10 50 0 0 10 0 0 10 0 10\n";
  const std::string within = "EDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 -2 0 0 1 0 1\n";
  const auto path = TempFile("indefinite.g2o", v + cross + within);
  const auto file = ReadG2o(path);
  ASSERT_TRUE(file.ok()) << file.error();
  EXPECT_EQ(file->repaired.information, 2);
  EXPECT_EQ(file->repaired.cross_terms, 1);
  EXPECT_EQ(file->repaired.first_line, 4);
  const auto& W0 = file->graph.edges[0].information;
  geometry::Matrix6d expected = geometry::Matrix6d::Zero();
  expected.diagonal() << 100, 100, 10, 10, 10, 10;
  EXPECT_EQ(W0, expected);
  const auto& W1 = file->graph.edges[1].information;
  geometry::Matrix6d nearest = geometry::Matrix6d::Identity();
  nearest(3, 3) = 1e-6;  // -2 raised to 1e-6 of the largest eigenvalue, 1
  EXPECT_LT((W1 - nearest).norm(), 1e-12);
  for (const auto& W : {W0, W1}) EXPECT_EQ(W.llt().info(), Eigen::Success);

  G2oOptions nearest_only;
  nearest_only.repair = G2oRepair::kNearest;
  const auto clamped = ReadG2o(path, nearest_only);
  ASSERT_TRUE(clamped.ok()) << clamped.error();
  EXPECT_EQ(clamped->repaired.cross_terms, 0);
  EXPECT_NE(clamped->graph.edges[0].information, expected);

  G2oOptions strict;
  strict.strict = true;
  const auto refused = ReadG2o(path, strict);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error(), path + ":4: information matrix is not positive definite (smallest eigenvalue -40)");
  std::filesystem::remove(path);
}

// Against its definition: the same eigenvectors, the eigenvalues raised to the floor, and no
// symmetric matrix with eigenvalues at the floor or above nearer (random local perturbations).
TEST(PoseGraph, NearestPositiveDefiniteIsTheClampedEigendecomposition) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 20; ++trial) {
    geometry::Matrix6d A;
    for (int i = 0; i < 36; ++i) A(i / 6, i % 6) = n01(rng);
    const geometry::Matrix6d W = 0.5 * (A + A.transpose());
    const double floor_ratio = 1e-3;
    const auto R = NearestPositiveDefinite(W, floor_ratio);
    const Eigen::SelfAdjointEigenSolver<geometry::Matrix6d> eig(W);
    if (eig.eigenvalues().maxCoeff() <= 0) {
      EXPECT_FALSE(R.has_value());
      continue;
    }
    ASSERT_TRUE(R.has_value());
    const double largest = eig.eigenvalues().maxCoeff();
    const Eigen::SelfAdjointEigenSolver<geometry::Matrix6d> got(*R);
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(got.eigenvalues()(i), std::max(eig.eigenvalues()(i), floor_ratio * largest), 1e-9);
    }
    EXPECT_LT((*R * W - W * *R).norm(), 1e-9) << "eigenvectors not kept";
    const double distance = (*R - W).norm();
    for (int k = 0; k < 200; ++k) {
      geometry::Matrix6d P;
      for (int i = 0; i < 36; ++i) P(i / 6, i % 6) = n01(rng);
      const geometry::Matrix6d other = *R + 0.01 * (P + P.transpose());
      if (Eigen::SelfAdjointEigenSolver<geometry::Matrix6d>(other).eigenvalues().minCoeff() < floor_ratio * largest) continue;
      EXPECT_GE((other - W).norm(), distance - 1e-12);
    }
  }
  const geometry::Matrix6d definite = 2 * geometry::Matrix6d::Identity();
  EXPECT_EQ(*NearestPositiveDefinite(definite), definite);
}

}  // namespace
}  // namespace cairn::pose_graph

namespace cairn::pose_graph {
namespace {

// The between factor's closed-form Jacobians against central differences: positions along each
// axis, quaternions along the sphere (q Exp(delta), the manifold's own perturbation), at random
// poses, measurements and information matrices; the residual is zero where T_b = T_a T_ab.
TEST(Between, ClosedFormJacobiansAgreeWithCentralDifferences) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0, 1);
  auto rotation = [&] { return Eigen::Quaterniond(n01(rng), n01(rng), n01(rng), n01(rng)).normalized(); };
  auto vec = [&](double s) { return Eigen::Vector3d(s * n01(rng), s * n01(rng), s * n01(rng)); };
  // q Exp(delta) and its derivative at delta = 0: half of Left(q)'s vector columns.
  auto perturbed = [](const Eigen::Quaterniond& q, const Eigen::Vector3d& delta) {
    const double angle = delta.norm();
    const Eigen::Quaterniond d = angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, delta / angle)) : Eigen::Quaterniond::Identity();
    return Eigen::Quaterniond(q * d);
  };
  auto tangent = [](const Eigen::Quaterniond& q) {
    Eigen::Matrix<double, 4, 3> T;  // d coeffs(q (0.5 delta, 1)) / d delta
    const double x = q.x(), y = q.y(), z = q.z(), w = q.w();
    T << w, -z, y, z, w, -x, -y, x, w, -x, -y, -z;
    return Eigen::Matrix<double, 4, 3>(0.5 * T);
  };
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Isometry3d T_ab = geometry::MakePose(vec(3), rotation());
    Eigen::Matrix<double, 6, 6> A;
    for (int i = 0; i < 36; ++i) A(i / 6, i % 6) = n01(rng);
    const geometry::Matrix6d info = A * A.transpose() + 0.5 * geometry::Matrix6d::Identity();
    const BetweenResidual residual(T_ab, info);
    const Eigen::Vector3d pa = vec(10);
    const Eigen::Quaterniond qa = rotation();
    // b near a T_ab (a loop's error), or anywhere (the Jacobians hold everywhere on the sphere).
    const Eigen::Isometry3d Tb = geometry::MakePose(pa, qa) * T_ab * geometry::MakePose(vec(0.2), perturbed(Eigen::Quaterniond::Identity(), vec(0.1)));
    const Eigen::Vector3d pb = trial % 2 ? Eigen::Vector3d(Tb.translation()) : vec(10);
    const Eigen::Quaterniond qb = trial % 2 ? Eigen::Quaterniond(Tb.linear()) : rotation();

    BetweenJacobians J;
    const Eigen::Matrix<double, 6, 1> r = residual(pa, qa, pb, qb, &J);
    EXPECT_LT((r - residual(pa, qa, pb, qb)).norm(), 1e-12);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
      const Eigen::Matrix<double, 6, 1> d_pa = (residual(pa + e, qa, pb, qb) - residual(pa - e, qa, pb, qb)) / (2 * h);
      const Eigen::Matrix<double, 6, 1> d_pb = (residual(pa, qa, pb + e, qb) - residual(pa, qa, pb - e, qb)) / (2 * h);
      const Eigen::Matrix<double, 6, 1> d_qa = (residual(pa, perturbed(qa, e), pb, qb) - residual(pa, perturbed(qa, -e), pb, qb)) / (2 * h);
      const Eigen::Matrix<double, 6, 1> d_qb = (residual(pa, qa, pb, perturbed(qb, e)) - residual(pa, qa, pb, perturbed(qb, -e))) / (2 * h);
      const double scale = 1 + r.norm();
      EXPECT_LT((J.pa.col(k) - d_pa).norm(), 1e-6 * scale) << "trial " << trial << ", pa axis " << k;
      EXPECT_LT((J.pb.col(k) - d_pb).norm(), 1e-6 * scale) << "trial " << trial << ", pb axis " << k;
      EXPECT_LT((J.qa * tangent(qa).col(k) - d_qa).norm(), 1e-6 * scale) << "trial " << trial << ", qa axis " << k;
      EXPECT_LT((J.qb * tangent(qb).col(k) - d_qb).norm(), 1e-6 * scale) << "trial " << trial << ", qb axis " << k;
    }
    // Where b is exactly a T_ab the residual vanishes.
    const Eigen::Isometry3d T_exact = geometry::MakePose(pa, qa) * T_ab;
    EXPECT_LT(residual(pa, qa, T_exact.translation(), Eigen::Quaterniond(T_exact.linear())).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace cairn::pose_graph
