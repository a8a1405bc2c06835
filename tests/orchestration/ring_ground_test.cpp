#include "ring_ground.hpp"

#include <gtest/gtest.h>

namespace cairn::evaluation {
namespace {

// The bench of the ground laid between rings: on S worlds of two types the laid points lie on
// the ground (the default walk), a looser walk (5 cm and 3 degrees, no face test: the walk before
// 413bd52) lays more of them off it, and bad options are refused by name.
TEST(RingGroundBench, TheDefaultWalkLaysGroundOnTheGroundAndALooserOneOffIt) {
  RingGroundOptions o;
  o.worlds = {"industrial", "suburban"};
  o.size = 'S';
  o.world_seed = 1;
  o.scans = 6;
  o.config.max_gap_m = 8;
  const auto tight = RunRingGround(o);
  ASSERT_TRUE(tight.ok()) << tight.error();
  o.config.max_dz_m = 0.05;
  o.config.slope_change_deg = 3;
  o.config.face_window_m = 0;
  const auto loose = RunRingGround(o);
  ASSERT_TRUE(loose.ok()) << loose.error();
  ASSERT_EQ(tight->rows.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(tight->rows[i].world);
    EXPECT_EQ(tight->rows[i].scans, 6);
    EXPECT_GT(tight->rows[i].laid, 10000u);
    EXPECT_LT(tight->rows[i].off_10cm, 0.002);
    EXPECT_LT(tight->rows[i].mean_abs_m, 0.01);
    EXPECT_GT(loose->rows[i].off_10cm, 3 * tight->rows[i].off_10cm + 0.002);
  }
  EXPECT_NE(tight->markdown.find("| industrial-S 1 | 6 |"), std::string::npos) << tight->markdown;
  const auto refused = [&](const RingGroundOptions& b, const std::string& word) {
    const auto r = RunRingGround(b);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find(word), std::string::npos) << r.error();
  };
  RingGroundOptions bad = o;
  bad.config.max_gap_m = 0;
  refused(bad, "max_gap_m");
  bad = o;
  bad.worlds = {"moon"};
  refused(bad, "moon");
  bad = o;
  bad.scans = 0;
  refused(bad, "scans");
}

}  // namespace
}  // namespace cairn::evaluation
