#include "cairn/mapper/loop_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cairn/cloud_io/cloud_io.hpp"
#include "cairn/geometry/se3.hpp"
#include "cairn/geometry/trajectory.hpp"
#include "cairn/place_recognition/scan.hpp"

namespace cairn::mapper {
namespace {

// Five real HDL-64E sweeps of KITTI 00 (frames 0, 5, 10, 15, 19; data/real_scans/kitti00) and
// their ground truth in the LiDAR frame: the car drives 4.3 m between neighbours, straight on.
const std::string kKitti = std::string(CAIRN_SOURCE_DIR) + "/data/real_scans/kitti00/";
const char* const kFrames[] = {"000000", "000005", "000010", "000015", "000019"};

place_recognition::OrganizedScan Kitti(int k, const Eigen::Isometry3d& T = Eigen::Isometry3d::Identity()) {
  auto file = cloud_io::ReadKittiBin(kKitti + "velodyne/" + kFrames[k] + ".bin");
  EXPECT_TRUE(file.ok()) << file.error();
  std::vector<Eigen::Vector3f> points;
  for (const Eigen::Vector3f& p : file->points) points.push_back((T * p.cast<double>()).cast<float>());
  return place_recognition::ProjectToBeams(points, 64, 900, 2.0, -24.8);  // the hdl64 preset
}

std::vector<Eigen::Isometry3d> KittiTruth() {
  const auto poses = geometry::ReadKittiPoses(kKitti + "poses_velodyne.txt");
  EXPECT_TRUE(poses.ok()) << poses.error();
  return poses.ok() ? *poses : std::vector<Eigen::Isometry3d>{};
}

// Each neighbouring pair closes as the mapper would close it between two robots that know nothing
// of each other, and lands within the sweeps' smear of the ground truth: raw KITTI sweeps are not
// de-skewed, and at about 8.6 m/s a 0.1 s sweep smears up to 0.9 m at its seam (measured: 0.75,
// 0.37, 0.14, 0.05 m; PCL's GICP on the same clouds from the same start 0.75, 0.38, 0.14, 0.05 m:
// `cairn-bench-localization kitti`). The car drives straight (0.4-0.6 deg between neighbours); the
// descriptors' yaw is off by up to 10 deg on these sweeps, and GICP takes it from there. Frames 0
// and 19, 16.4 m apart, do not pass every gate.
TEST(LoopCheck, NeighbouringRealKittiSweepsCloseNearTheGroundTruth) {
  const std::vector<Eigen::Isometry3d> truth = KittiTruth();
  ASSERT_EQ(truth.size(), 5u);
  for (int k = 0; k + 1 < 5; ++k) {
    const auto check = CheckLoop(Kitti(k), Kitti(k + 1));
    ASSERT_TRUE(check.ok()) << check.error();
    EXPECT_TRUE(check->verdict.accepted) << kFrames[k] << ": " << check->verdict.reason;
    EXPECT_EQ(check->tries, 1);
    ASSERT_TRUE(check->yaw_rad.has_value());
    EXPECT_LT(std::abs(*check->yaw_rad), 12.0 * M_PI / 180) << kFrames[k];
    const geometry::PoseError e = geometry::Difference(truth[k].inverse() * truth[k + 1], check->verdict.forward.T_target_source);
    EXPECT_LT(e.translation, 0.8) << kFrames[k];
    EXPECT_LT(e.rotation * 180 / M_PI, 1.0) << kFrames[k];
    EXPECT_GT(check->query_points, 10000u);
  }
  const auto far = CheckLoop(Kitti(0), Kitti(4));
  ASSERT_TRUE(far.ok());
  EXPECT_FALSE(far->verdict.accepted);
}

// Reverse revisits with no guess, on real sweeps: frame 10 seen from a frame turned 180 degrees
// 2 m back closes from the descriptors' yaw at once. Seen from 2-3 m ahead instead, the spectral
// alignment takes front for back on this road (the saliency peaks of the two views lie half a turn
// apart: the yaw comes out within a few degrees of 0), and the descriptor distance rises: for
// frame 10 above the gate (0.41-0.49, refused before any registration: the hand-built
// descriptor's gap on real data), for frame 5 against itself just under it (0.34), where the
// registration from that yaw is refused and, with flip_untied_yaw, the second one from it turned by
// 180 degrees closes the loop on the truth. Scan Context++ gives no yaw and does not close it.
TEST(LoopCheck, RealReverseRevisitsCloseFromTheDescriptorsYawOrItsHalfTurn) {
  const std::vector<Eigen::Isometry3d> truth = KittiTruth();
  const auto turned = [](double dx) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(dx, 0, 0);
    return T;
  };
  MapperConfig flip;
  flip.flip_untied_yaw = true;
  // The candidate's points seen from a frame `turn` away: p' = turn^-1 p.
  const Eigen::Isometry3d back = turned(-2);
  const auto direct = CheckLoop(Kitti(1), Kitti(2, back.inverse()), flip);
  ASSERT_TRUE(direct.ok()) << direct.error();
  EXPECT_EQ(direct->tries, 1);
  ASSERT_TRUE(direct->yaw_rad.has_value());
  EXPECT_GT(std::abs(*direct->yaw_rad), 160 * M_PI / 180) << *direct->yaw_rad;
  ASSERT_TRUE(direct->verdict.accepted) << direct->verdict.reason;
  const geometry::PoseError e = geometry::Difference(truth[1].inverse() * truth[2] * back, direct->verdict.forward.T_target_source);
  EXPECT_LT(e.translation, 0.8);
  EXPECT_LT(e.rotation * 180 / M_PI, 1.0);

  const Eigen::Isometry3d ahead = turned(3);
  const auto far = CheckLoop(Kitti(1), Kitti(2, ahead.inverse()), flip);
  ASSERT_TRUE(far.ok()) << far.error();
  EXPECT_EQ(far->verdict.failed, registration::Gate::kDescriptor) << far->descriptor_distance;

  const place_recognition::OrganizedScan query = Kitti(1), reverse = Kitti(1, ahead.inverse());
  const auto once = CheckLoop(query, reverse);
  ASSERT_TRUE(once.ok()) << once.error();
  ASSERT_TRUE(once->yaw_rad.has_value());
  EXPECT_LT(std::abs(*once->yaw_rad), 20 * M_PI / 180) << "front taken for back: " << *once->yaw_rad;
  EXPECT_LE(once->descriptor_distance, flip.verify.max_descriptor_distance);
  EXPECT_EQ(once->tries, 1);
  EXPECT_FALSE(once->verdict.accepted);
  const auto twice = CheckLoop(query, reverse, flip);
  ASSERT_TRUE(twice.ok()) << twice.error();
  EXPECT_EQ(twice->tries, 2);
  ASSERT_TRUE(twice->verdict.accepted) << twice->verdict.reason;
  const geometry::PoseError f = geometry::Difference(ahead, twice->verdict.forward.T_target_source);
  EXPECT_LT(f.translation, 0.2);
  EXPECT_LT(f.rotation * 180 / M_PI, 0.5);

  MapperConfig scpp = flip;
  scpp.descriptor = "sc++";
  const auto blind = CheckLoop(query, reverse, scpp);
  ASSERT_TRUE(blind.ok()) << blind.error();
  EXPECT_FALSE(blind->yaw_rad.has_value());
  EXPECT_EQ(blind->tries, 1);
  EXPECT_FALSE(blind->verdict.accepted && geometry::Difference(ahead, blind->verdict.forward.T_target_source).translation < 0.8);
}

// Turned in place (no shift), the alignment gives the turn itself: a pure rotation of a real
// sweep moves its saliency peak with it, to the column.
TEST(LoopCheck, ARealSweepTurnedInPlaceGivesTheTurnAsTheDescriptorsYaw) {
  for (const double deg : {10.0, 90.0, 180.0, -90.0}) {
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const auto check = CheckLoop(Kitti(1), Kitti(1, turn.inverse()));
    ASSERT_TRUE(check.ok()) << check.error();
    ASSERT_TRUE(check->yaw_rad.has_value());
    EXPECT_LT(std::abs(std::remainder(*check->yaw_rad - deg * M_PI / 180, 2 * M_PI)), 0.5 * M_PI / 180) << deg;
    EXPECT_TRUE(check->verdict.accepted) << deg << ": " << check->verdict.reason;
  }
}

TEST(LoopCheck, AScanWithTooFewReturnsOrAnUnknownMethodIsNamed) {
  place_recognition::OrganizedScan tiny = place_recognition::ProjectToBeams({{5, 0, 0}, {0, 5, 0}}, 16, 64, 15, -15);
  const auto bad = CheckLoop(Kitti(0), tiny);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("candidate scan: 2 returns within"), std::string::npos) << bad.error();
  MapperConfig unknown;
  unknown.descriptor = "nope";
  const auto none = CheckLoop(Kitti(0), Kitti(1), unknown);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error(), "unknown descriptor 'nope'");
}

}  // namespace
}  // namespace cairn::mapper
