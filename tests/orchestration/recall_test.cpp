// The recall benchmark harness: options checked, deterministic rows, recall that means something.
#include "evaluation/recall.hpp"

#include <gtest/gtest.h>

#include "support/repo_data.hpp"

namespace cairn::recall {
namespace {

TEST(Recall, BadOptionsAreNamed) {
  RecallOptions o;
  o.scenarios = {"moon"};
  EXPECT_EQ(RunRecall(o).error(), "unknown scenario 'moon' (kitti00, kitti05, lateral, reverse, crossing, occlusion)");
  o.scenarios = {"crossing"};
  o.methods = {"netvlad"};
  EXPECT_EQ(RunRecall(o).error(), "unknown descriptor 'netvlad' (sga, sc++, iris; SGA variants sga-range, sga-mixed, sga-single, sga-ringkey)");
  o.methods = {"sga"};
  o.lidars = {"sonar"};
  EXPECT_NE(RunRecall(o).error().find("sonar"), std::string::npos);
  o.lidars = {"vlp16"};
  o.scenarios = {"kitti00"};
  o.kitti_dir = "/nonexistent/kitti";
  EXPECT_NE(RunRecall(o).error().find("/nonexistent/kitti"), std::string::npos);
}

RecallOptions SmallCrossing() {
  RecallOptions o;
  o.scenarios = {"crossing"};
  o.methods = {"sga", "sc++"};
  o.lidars = {"vlp16"};
  o.max_keyframes = 120;
  return o;
}

TEST(Recall, CrossingRowsAreDeterministicAndScored) {
  const auto a = RunRecall(SmallCrossing());
  ASSERT_TRUE(a.ok()) << a.error();
  const auto b = RunRecall(SmallCrossing());
  ASSERT_TRUE(b.ok()) << b.error();
  ASSERT_EQ(a->rows.size(), 2u);
  for (std::size_t i = 0; i < a->rows.size(); ++i) {
    const RecallRow& r = a->rows[i];
    EXPECT_EQ(r.scenario, "crossing");
    EXPECT_EQ(r.database, 120u);
    // Only keyframes near a crossing revisit: some but not all of the queries.
    EXPECT_GT(r.queries, 10u);
    EXPECT_LT(r.queries, 120u);
    EXPECT_LE(r.ar1, r.ar1pct);
    EXPECT_EQ(r.ar1, b->rows[i].ar1);
    EXPECT_EQ(r.ar1pct, b->rows[i].ar1pct);
    EXPECT_EQ(r.queries, b->rows[i].queries);
  }
  // Perpendicular revisits 90 deg apart are found by a rotation-invariant descriptor well above
  // chance (1 in 120).
  EXPECT_GT(a->rows[0].ar1, 0.3);
  EXPECT_EQ(a->rows[0].wire_bytes, 256u);
  EXPECT_EQ(a->rows[1].wire_bytes, 4800u);
  const std::string table = FormatTable(*a);
  EXPECT_NE(table.find("crossing"), std::string::npos);
  EXPECT_NE(table.find("mean"), std::string::npos);
  EXPECT_DOUBLE_EQ(MeanRecall(*a, "sga", true), a->rows[0].ar1);
  EXPECT_NE(RecallChart(*a).find("<svg"), std::string::npos);
}

// Occluded revisits of a KITTI 00 stretch (moved cars, other robots): nearly every query found.
TEST(Recall, OcclusionOnKitti00) {
  CAIRN_REQUIRE_DATA(poses, "kitti_poses/00.txt");
  RecallOptions o;
  o.scenarios = {"occlusion"};
  o.methods = {"sga"};
  o.lidars = {"vlp16"};
  o.kitti_dir = poses.substr(0, poses.rfind('/'));
  o.max_keyframes = 80;
  const auto r = RunRecall(o);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->rows.size(), 1u);
  EXPECT_GT(r->rows[0].queries, 40u);
  EXPECT_GT(r->rows[0].ar1, 0.9);
}

}  // namespace
}  // namespace cairn::recall
