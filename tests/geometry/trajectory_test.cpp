#include "cairn/geometry/trajectory.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "cairn/geometry/se3.hpp"

namespace cairn::geometry {
namespace {

Trajectory FromPoints(const std::vector<Eigen::Vector3d>& pts, double t0 = 0, double dt = 1) {
  Trajectory t;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = pts[i];
    t.push_back({t0 + dt * static_cast<double>(i), T});
  }
  return t;
}

std::string TempFile(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("cairn_traj_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path.string();
}

TEST(Umeyama, RecoversARigidAndAScaledTransform) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10, 10);
  std::vector<Eigen::Vector3d> src, dst, dst_scaled;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(4, -5, 6);
  for (int i = 0; i < 50; ++i) {
    src.emplace_back(u(rng), u(rng), u(rng));
    dst.push_back(R * src.back() + t);
    dst_scaled.push_back(2.5 * R * src.back() + t);
  }
  const Alignment a = Umeyama(src, dst);
  ASSERT_TRUE(a.valid);
  EXPECT_LT((a.R - R).norm(), 1e-10);
  EXPECT_LT((a.t - t).norm(), 1e-9);
  EXPECT_EQ(a.scale, 1.0);
  const Alignment s = Umeyama(src, dst_scaled, true);
  EXPECT_NEAR(s.scale, 2.5, 1e-10);
  EXPECT_LT((s.R - R).norm(), 1e-10);
  EXPECT_FALSE(Umeyama({src[0], src[1]}, {dst[0], dst[1]}).valid);
}

TEST(Ate, RigidlyMovedCopyHasZeroErrorOnlyWhenAligned) {
  std::vector<Eigen::Vector3d> gt;
  for (int i = 0; i < 40; ++i) gt.emplace_back(std::cos(i * 0.2) * 10, std::sin(i * 0.3) * 5, 0.1 * i);
  const Eigen::Isometry3d T = Exp((Vector6d() << 3, -2, 1, 0.1, -0.2, 0.5).finished());
  std::vector<Eigen::Vector3d> est;
  for (const auto& p : gt) est.push_back(T * p);
  const auto aligned = AbsoluteTrajectoryError(FromPoints(gt), FromPoints(est));
  ASSERT_TRUE(aligned.ok()) << aligned.error();
  EXPECT_EQ(aligned->pairs, 40u);
  EXPECT_LT(aligned->rmse, 1e-9);
  const auto raw = AbsoluteTrajectoryError(FromPoints(gt), FromPoints(est), 0.01, false);
  ASSERT_TRUE(raw.ok());
  EXPECT_GT(raw->rmse, 1.0);
}

// Square corners, each lifted +-d out of the plane in a pattern that leaves the centroid and the
// cross-covariance unchanged: the alignment is the identity and every error is d.
TEST(Ate, HandComputedSymmetricCase) {
  const double d = 0.3;
  const std::vector<Eigen::Vector3d> gt = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const std::vector<Eigen::Vector3d> est = {{0, 0, d}, {1, 0, -d}, {1, 1, d}, {0, 1, -d}};
  const auto r = AbsoluteTrajectoryError(FromPoints(gt), FromPoints(est));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_NEAR(r->rmse, d, 1e-12);
  EXPECT_NEAR(r->mean, d, 1e-12);
  EXPECT_NEAR(r->median, d, 1e-12);
  EXPECT_NEAR(r->max, d, 1e-12);
  EXPECT_NEAR(r->std, 0.0, 1e-9);
  EXPECT_LT((r->alignment.R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

// Without alignment the statistics are those of the raw errors {0, 3, 4, 0}.
TEST(Ate, HandComputedStatisticsWithoutAlignment) {
  const std::vector<Eigen::Vector3d> gt = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  const std::vector<Eigen::Vector3d> est = {{0, 0, 0}, {1, 3, 0}, {2, 0, 4}, {3, 0, 0}};
  const auto r = AbsoluteTrajectoryError(FromPoints(gt), FromPoints(est), 0.01, false);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->sse, 25.0, 1e-12);
  EXPECT_NEAR(r->rmse, 2.5, 1e-12);
  EXPECT_NEAR(r->mean, 1.75, 1e-12);
  EXPECT_NEAR(r->median, 1.5, 1e-12);
  EXPECT_NEAR(r->max, 4.0, 1e-12);
  EXPECT_NEAR(r->min, 0.0, 1e-12);
  EXPECT_NEAR(r->std, std::sqrt(25.0 / 4 - 1.75 * 1.75), 1e-12);
}

// evo pairs each stamp of the shorter trajectory with the nearest of the longer, within max_diff.
TEST(Ate, AssociatesByNearestTimestampWithinMaxDiff) {
  std::vector<Eigen::Vector3d> gt, est;
  for (int i = 0; i < 20; ++i) gt.emplace_back(i, (i % 3) * 0.5, 0);
  for (int i = 0; i < 10; ++i) est.emplace_back(2 * i, ((2 * i) % 3) * 0.5, 0);
  // gt every 0.1 s, est every 0.2 s offset by 5 ms: each est stamp finds gt[2i].
  const auto r = AbsoluteTrajectoryError(FromPoints(gt, 0, 0.1), FromPoints(est, 0.005, 0.2), 0.01);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->pairs, 10u);
  EXPECT_LT(r->rmse, 1e-9);
  // 20 ms apart: nothing associates within 10 ms.
  const auto none = AbsoluteTrajectoryError(FromPoints(gt, 0, 0.1), FromPoints(est, 0.02, 0.2), 0.01);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().find("only 0 poses associate"), std::string::npos);
}

// KITTI poses: 3x4 [R|t] rows, blank lines skipped; a short, long or non-finite line named.
TEST(KittiPoses, ReadsTheRowsAndNamesABadLine) {
  const auto good = ReadKittiPoses(TempFile("k.txt", "1 0 0 1.5 0 1 0 -2 0 0 1 0.25\n\n0 -1 0 3 1 0 0 4 0 0 1 5\n"));
  ASSERT_TRUE(good.ok()) << good.error();
  ASSERT_EQ(good->size(), 2u);
  EXPECT_EQ((*good)[0].translation(), Eigen::Vector3d(1.5, -2, 0.25));
  EXPECT_EQ((*good)[1].linear()(0, 1), -1);
  EXPECT_EQ((*good)[1].translation(), Eigen::Vector3d(3, 4, 5));
  const std::pair<const char*, const char*> bad[] = {
      {"1 0 0 1 0 1 0 2 0 0 1\n", ":1: expected 12 numbers (a 3x4 pose)"},
      {"1 0 0 1 0 1 0 2 0 0 1 3\n1 0 0 1 0 1 0 2 0 0 1 3 7\n", ":2: expected 12 numbers (a 3x4 pose), found more"},
      {"1 0 0 nan 0 1 0 2 0 0 1 3\n", ":1: expected 12 numbers"},
      {"\n", ": no pose"},
      {"2 0 0 1 0 1 0 2 0 0 1 3\n", ":1: the 3x3 part is not a rotation"},
      {"-1 0 0 1 0 1 0 2 0 0 1 3\n", ":1: the 3x3 part is not a rotation"},
  };
  for (const auto& [text, why] : bad) {
    const auto r = ReadKittiPoses(TempFile("kb.txt", text));
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.error().find(why), std::string::npos) << r.error();
  }
  EXPECT_NE(ReadKittiPoses("/nonexistent.txt").error().find("cannot open"), std::string::npos);
}

TEST(Tum, RoundTripsAndRejectsBadFiles) {
  Trajectory t;
  for (int i = 0; i < 5; ++i) {
    t.push_back({100.0 + i * 0.1, Exp((Vector6d() << i, 2 * i, 0.5, 0.01 * i, 0.02, 0.3 * i).finished())});
  }
  const auto path = TempFile("ok.tum", "");
  ASSERT_TRUE(WriteTum(path, t).ok());
  const auto back = ReadTum(path);
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back->size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR((*back)[i].t, t[i].t, 1e-9);
    EXPECT_LT(((*back)[i].T.matrix() - t[i].T.matrix()).norm(), 1e-8);
  }
  EXPECT_EQ(ReadTum("/nonexistent/x.tum").error(), "/nonexistent/x.tum: cannot open the trajectory");
  const auto short_line = TempFile("short.tum", "# header\n1 2 3\n");
  EXPECT_EQ(ReadTum(short_line).error(), short_line + ":2: expected 8 numbers (t x y z qx qy qz qw)");
  const auto nan_line = TempFile("nan.tum", "1 nan 0 0 0 0 0 1\n");
  EXPECT_EQ(ReadTum(nan_line).error(), nan_line + ":1: a value is not finite");
  const auto bad_q = TempFile("q.tum", "1 0 0 0 0 0 0 2\n");
  EXPECT_EQ(ReadTum(bad_q).error(), bad_q + ":1: quaternion is not unit length");
  const auto back_in_time = TempFile("time.tum", "2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n");
  EXPECT_NE(ReadTum(back_in_time).error().find(":2: timestamps must increase"), std::string::npos);
  for (const auto& p : {path, short_line, nan_line, bad_q, back_in_time}) std::filesystem::remove(p);
}

TEST(Transform, ReadsAFourByFourMatrixAndRejectsWhatIsNotRigid) {
  const auto ok = TempFile("T.txt", " 0 -1 0 1.5\n 1 0 0 -2\n 0 0 1 0.25\n 0 0 0 1\n");
  const auto T = ReadTransform(ok);
  ASSERT_TRUE(T.ok()) << T.error();
  EXPECT_NEAR(T->translation().x(), 1.5, 1e-12);
  EXPECT_NEAR((T->linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_EQ(ReadTransform("/nonexistent/T.txt").error(), "/nonexistent/T.txt: cannot open the transform");
  const auto short_file = TempFile("short.txt", "1 0 0 0\n0 1 0 0\n");
  EXPECT_EQ(ReadTransform(short_file).error(), short_file + ": expected 16 numbers (a 4 x 4 matrix), value 9 is missing or not a number");
  const auto scaled = TempFile("scaled.txt", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n");
  EXPECT_EQ(ReadTransform(scaled).error(), scaled + ": the rotation part is not a rotation");
  const auto projective = TempFile("proj.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n");
  EXPECT_EQ(ReadTransform(projective).error(), projective + ": the last row is not 0 0 0 1");
  const auto nan_file = TempFile("nan.txt", "1 0 0 nan\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  EXPECT_EQ(ReadTransform(nan_file).error(), nan_file + ": a value is not finite");
  for (const auto& p : {ok, short_file, scaled, projective, nan_file}) std::filesystem::remove(p);
}

}  // namespace
}  // namespace cairn::geometry
