#include "cairn/registration/gicp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "fixtures.hpp"
#include "support/se3_expect.hpp"
#include "support/repo_data.hpp"

namespace cairn::registration {
namespace {

using testing::RepoData;

// A room-like scene: floor, walls and boxes sampled as points (structure in all directions).
Points Room(std::uint64_t seed, std::size_t per_face = 1500) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Points p;
  auto face = [&](const Eigen::Vector3d& o, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    for (std::size_t i = 0; i < per_face; ++i) p.push_back(o + u(rng) * a + u(rng) * b);
  };
  face({-10, -8, 0}, {20, 0, 0}, {0, 16, 0});   // floor
  face({-10, -8, 0}, {20, 0, 0}, {0, 0, 3});    // walls
  face({-10, 8, 0}, {20, 0, 0}, {0, 0, 3});
  face({-10, -8, 0}, {0, 16, 0}, {0, 0, 3});
  face({3, 1, 0}, {2, 0, 0}, {0, 0, 1.5});      // a box
  face({3, 1, 0}, {0, 1.5, 0}, {0, 0, 1.5});
  face({-4, -3, 0}, {0, 3, 0}, {0, 0, 2});      // a pillar
  return p;
}

TEST(Gicp, RecoversAKnownTransformOfASyntheticScene) {
  const Points target = Room(1);
  const Eigen::Isometry3d T = Perturbation(0.4, -0.3, 0.1, 2, -1, 8);
  // The source sees the same scene from T: source points are T^-1 applied to fresh samples.
  Points source;
  for (const auto& p : Room(2)) source.push_back(T.inverse() * p);
  GicpOptions o;
  o.voxel_m = 0.2;
  const RegistrationResult r = Register(target, source, Eigen::Isometry3d::Identity(), o);
  EXPECT_TRUE(r.converged);
  EXPECT_TRUE(testing::PoseNear(r.T_target_source, T, 0.03, 0.3 * M_PI / 180));
  EXPECT_GT(r.inlier_ratio, 0.95);
  EXPECT_GT(r.fitness, 0.0);
  Eigen::SelfAdjointEigenSolver<geometry::Matrix6d> es(r.information);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
}

TEST(Gicp, SameAnswerForAnyThreadCount) {
  const Points target = Room(3);
  Points source;
  const Eigen::Isometry3d T = Perturbation(0.2, 0.1, 0, 0, 0, 4);
  for (const auto& p : Room(4)) source.push_back(T.inverse() * p);
  GicpOptions one, many;
  one.threads = 1;
  many.threads = 4;
  const RegistrationResult a = Register(target, source, Eigen::Isometry3d::Identity(), one);
  const RegistrationResult b = Register(target, source, Eigen::Isometry3d::Identity(), many);
  EXPECT_EQ(a.T_target_source.matrix(), b.T_target_source.matrix());
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.inliers, b.inliers);
}

TEST(Gicp, EmptyOrTinyCloudsDoNotConverge) {
  const Points target = Room(5);
  const RegistrationResult empty = Register(target, {}, Eigen::Isometry3d::Identity());
  EXPECT_FALSE(empty.converged);
  EXPECT_EQ(empty.inliers, 0u);
  const RegistrationResult tiny = Register(target, {{0, 0, 0}, {1, 0, 0}}, Eigen::Isometry3d::Identity());
  EXPECT_FALSE(tiny.converged);
  // Far apart: no correspondences at all.
  Points away;
  for (const auto& p : target) away.push_back(p + Eigen::Vector3d(500, 0, 0));
  const RegistrationResult none = Register(target, away, Eigen::Isometry3d::Identity());
  EXPECT_FALSE(none.converged);
  EXPECT_EQ(none.inliers, 0u);
}

class RealPair : public ::testing::TestWithParam<double> {};

// The real pair (small_gicp's data): from +-0.5 m / +-10 deg off the truth, within 5 cm / 0.5 deg
// (a second estimate of the truth differs from it by 1.9 cm / 0.22 deg).
TEST_P(RealPair, RecoversTheTruthFromPerturbedGuesses) {
  GicpOptions options;
  options.voxel_m = GetParam();
  CAIRN_REQUIRE_DATA(source_path, "scan_pairs/source.ply");
  const Points source = Load(source_path);
  const Points target = Load(RepoData("scan_pairs/target.ply"));
  const Eigen::Isometry3d truth = ReadMatrix(RepoData("scan_pairs/T_target_source.txt"));
  ASSERT_GT(source.size(), 60000u);
  std::vector<Eigen::Isometry3d> guesses = {Perturbation(0, 0, 0, 0, 0, 0), Perturbation(0.5, 0, 0, 0, 0, 10),
                                            Perturbation(-0.5, 0.5, 0, 0, 0, -10), Perturbation(0, -0.5, 0.5, 3, -3, 10)};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 6; ++i) guesses.push_back(Perturbation(0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng), 10 * u(rng), 10 * u(rng), 10 * u(rng)));
  for (const auto& P : guesses) {
    const RegistrationResult r = Register(target, source, truth * P, options);
    const geometry::PoseError e = geometry::Difference(r.T_target_source, truth);
    EXPECT_TRUE(r.converged);
    EXPECT_TRUE(testing::PoseNear(r.T_target_source, truth, 0.05, 0.5 * M_PI / 180))
        << "from a guess " << P.translation().norm() << " m, " << Eigen::AngleAxisd(P.linear()).angle() * 180 / M_PI << " deg off: "
        << 100 * e.translation << " cm, " << e.rotation * 180 / M_PI << " deg";
    EXPECT_GT(r.inlier_ratio, 0.85);
  }
}

INSTANTIATE_TEST_SUITE_P(Voxel, RealPair, ::testing::Values(0.25, 0.5), [](const auto& p) { return p.param < 0.3 ? "quarter" : "half"; });

}  // namespace
}  // namespace cairn::registration
