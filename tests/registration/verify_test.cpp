#include "cairn/registration/verify.hpp"

#include <gtest/gtest.h>

#include "cairn/sim/lidar.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/worldgen.hpp"
#include "fixtures.hpp"
#include "support/se3_expect.hpp"
#include "support/repo_data.hpp"

namespace cairn::registration {
namespace {

using testing::RepoData;

// VLP-16 scans in the small urban world, 0.75 m above the ground.
class Urban {
 public:
  Urban() : world_(*sim::MakeWorld({"urban", 'S', 4, ""})), scene_(world_), model_(*sim::LidarPreset("vlp16")) {}
  Eigen::Isometry3d Pose(double x, double y, double yaw) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, world_.terrain.Height(x, y) + 0.75);
    return T;
  }
  Points Scan(const Eigen::Isometry3d& T, std::uint64_t key) const {
    const sim::Scan s = sim::CastScan(scene_, model_, T, -1, key);
    Points p;
    for (std::size_t i = 0; i < s.range.size(); ++i) {
      if (s.range[i] > 0) p.push_back(s.xyz[i].cast<double>());
    }
    return p;
  }

 private:
  sim::World world_;
  sim::Scene scene_;
  sim::LidarModel model_;
};

class VerifyUrban : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    urban = new Urban;
    a = urban->Pose(0, 0, 0.0);
    b = urban->Pose(2.0, 1.0, 0.5);
    far = urban->Pose(-24, 20, 0.0);
    const GicpOptions g;
    scan_a = new PreparedScan(urban->Scan(a, 1), g);
    scan_b = new PreparedScan(urban->Scan(b, 2), g);
    scan_far = new PreparedScan(urban->Scan(far, 3), g);
  }
  static void TearDownTestSuite() {
    delete scan_a;
    delete scan_b;
    delete scan_far;
    delete urban;
  }
  // T_a_b: the truth of the loop with target a, source b.
  static Eigen::Isometry3d Truth() { return a.inverse() * b; }

  static inline Urban* urban = nullptr;
  static inline Eigen::Isometry3d a, b, far;
  static inline PreparedScan *scan_a = nullptr, *scan_b = nullptr, *scan_far = nullptr;
};

TEST_F(VerifyUrban, ATrueLoopPassesEveryGate) {
  LoopCandidate c;
  c.descriptor_distance = 0.1;
  c.T_guess = Truth() * Perturbation(0.3, -0.3, 0, 0, 0, 5);
  c.prediction = LoopPrediction{Truth() * Perturbation(0.2, 0.1, 0, 0, 0, 1), geometry::Matrix6d::Identity() * 0.05};
  const LoopVerdict v = VerifyLoop(*scan_a, *scan_b, c);
  EXPECT_TRUE(v.accepted) << v.reason;
  EXPECT_EQ(v.failed, Gate::kNone);
  EXPECT_TRUE(v.reason.empty());
  ASSERT_TRUE(v.backward.has_value());
  EXPECT_LT(v.disagreement_m, 0.05);
  EXPECT_LT(v.disagreement_deg, 0.5);
  EXPECT_TRUE(testing::PoseNear(v.forward.T_target_source, Truth(), 0.1, 1.0 * M_PI / 180));
  EXPECT_GT(v.forward.inlier_ratio, 0.5);
  EXPECT_GT(v.odometry_chi2, 0.0);
  EXPECT_LT(v.odometry_chi2, 16.81);
}

TEST_F(VerifyUrban, DescriptorGateRefusesBeforeAnyRegistration) {
  LoopCandidate c;
  c.descriptor_distance = 0.5;
  LoopVerdict v = VerifyLoop(*scan_a, *scan_b, c);
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.failed, Gate::kDescriptor);
  EXPECT_EQ(v.reason, "descriptor distance 0.500 > 0.350");
  EXPECT_EQ(v.forward.iterations, 0);
  c.descriptor_distance = std::nan("");
  v = VerifyLoop(*scan_a, *scan_b, c);
  EXPECT_EQ(v.failed, Gate::kDescriptor);
}

TEST_F(VerifyUrban, PlacesFarApartAreRefused) {
  // A "loop" between scans 31 m apart, guessed at identity: GICP finds some local fit, which the
  // overlap, fitness or the backward registration refuse.
  LoopCandidate c;
  c.descriptor_distance = 0.2;
  const LoopVerdict v = VerifyLoop(*scan_a, *scan_far, c);
  EXPECT_FALSE(v.accepted);
  EXPECT_NE(v.failed, Gate::kNone);
  EXPECT_NE(v.failed, Gate::kDescriptor);
  EXPECT_FALSE(v.reason.empty());
  EXPECT_STRNE(GateName(v.failed), "none");
}

TEST_F(VerifyUrban, ALoopThatContradictsTheOdometryIsRefused) {
  LoopCandidate c;
  c.descriptor_distance = 0.1;
  c.T_guess = Truth();
  // Odometry says the scans are 3 m further apart, with 10 cm / 1 deg standard deviations.
  geometry::Matrix6d cov = geometry::Matrix6d::Zero();
  cov.diagonal() << 0.01, 0.01, 0.01, 3e-4, 3e-4, 3e-4;
  c.prediction = LoopPrediction{Truth() * Perturbation(3, 0, 0, 0, 0, 0), cov};
  const LoopVerdict v = VerifyLoop(*scan_a, *scan_b, c);
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.failed, Gate::kOdometry);
  EXPECT_GT(v.odometry_chi2, 100.0);
  EXPECT_NE(v.reason.find("predicted relative pose"), std::string::npos) << v.reason;
  // The same loop without a prediction passes (gate 6 only runs with one).
  c.prediction.reset();
  EXPECT_TRUE(VerifyLoop(*scan_a, *scan_b, c).accepted);
}

TEST_F(VerifyUrban, EmptyScansAreRefusedByName) {
  const PreparedScan empty(Points{}, GicpOptions{});
  LoopCandidate c;
  c.descriptor_distance = 0.1;
  LoopVerdict v = VerifyLoop(*scan_a, empty, c);
  EXPECT_EQ(v.failed, Gate::kConverged);
  EXPECT_EQ(v.reason, "source scan has too few points to register");
  v = VerifyLoop(empty, *scan_a, c);
  EXPECT_EQ(v.reason, "target scan has too few points to register");
}

// The real pair: accepted near the truth; a guess 5.8 m / 40 deg off converges to a wrong
// basin (33 % inliers) and is refused.
TEST(VerifyRealPair, TrueAcceptedWrongBasinRefused) {
  CAIRN_REQUIRE_DATA(source_path, "scan_pairs/source.ply");
  const GicpOptions g;
  const PreparedScan source(Load(source_path), g), target(Load(RepoData("scan_pairs/target.ply")), g);
  const Eigen::Isometry3d truth = ReadMatrix(RepoData("scan_pairs/T_target_source.txt"));
  LoopCandidate c;
  c.descriptor_distance = 0.1;
  c.T_guess = truth * Perturbation(0.4, -0.3, 0, 0, 0, 8);
  LoopVerdict v = VerifyLoop(target, source, c);
  EXPECT_TRUE(v.accepted) << v.reason;
  EXPECT_LT(v.disagreement_m, 0.05);
  c.T_guess = Perturbation(5, 3, 0, 0, 0, 40);
  v = VerifyLoop(target, source, c);
  EXPECT_FALSE(v.accepted);
  EXPECT_FALSE(v.reason.empty());
}

}  // namespace
}  // namespace cairn::registration
