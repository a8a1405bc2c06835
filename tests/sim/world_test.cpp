#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/worldgen.hpp"
#include "support/repo_data.hpp"

namespace cairn::sim {
namespace {

class Generators : public ::testing::TestWithParam<const char*> {};

TEST_P(Generators, SameSeedSameWorldAndTheDeploymentAreaIsExplorable) {
  const auto a = MakeWorld({GetParam(), 'S', 3, ""});
  const auto b = MakeWorld({GetParam(), 'S', 3, ""});
  const auto c = MakeWorld({GetParam(), 'S', 4, ""});
  ASSERT_TRUE(a.ok()) << a.error();
  ASSERT_EQ(a->boxes.size(), b->boxes.size());
  for (std::size_t i = 0; i < a->boxes.size(); ++i) {
    EXPECT_EQ(a->boxes[i].center, b->boxes[i].center);
    EXPECT_EQ(a->boxes[i].size, b->boxes[i].size);
  }
  EXPECT_EQ(a->cylinders.size(), b->cylinders.size());
  bool differs = a->boxes.size() != c->boxes.size() || a->cylinders.size() != c->cylinders.size();
  for (std::size_t i = 0; !differs && i < a->boxes.size(); ++i) differs = a->boxes[i].center != c->boxes[i].center;
  EXPECT_TRUE(differs) << "another seed, another world";

  EXPECT_NEAR(a->max.x() - a->min.x(), 60.0, 1e-9);
  Scene scene(*a);
  NavGrid nav(*a, scene, NavParams{});
  ASSERT_GE(a->spawns.size(), 6u);
  for (const Pose2& s : a->spawns) EXPECT_TRUE(nav.Explorable(s.x, s.y)) << GetParam() << " spawn (" << s.x << ", " << s.y << ")";
  const double area = (a->max.x() - a->min.x()) * (a->max.y() - a->min.y());
  EXPECT_GT(nav.ExplorableArea(), 0.25 * area) << GetParam();
  EXPECT_LT(nav.ExplorableArea(), 0.99 * area) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(All, Generators, ::testing::Values("urban", "campus", "industrial", "suburban", "open"));

TEST(WorldGen, SizesScale) {
  for (char size : {'S', 'M', 'L'}) {
    const auto w = MakeWorld({"industrial", size, 1, ""});
    ASSERT_TRUE(w.ok());
    EXPECT_NEAR(w->max.x() - w->min.x(), SizeMetres(size), 1e-9);
  }
  EXPECT_GT(MakeWorld({"urban", 'M', 1, ""})->boxes.size(), 3 * MakeWorld({"urban", 'S', 1, ""})->boxes.size());
}

TEST(WorldGen, IndustrialContainersAreIdentical) {
  // Aliasing is the point: many containers of exactly the same footprint in rows.
  const auto w = MakeWorld({"industrial", 'M', 1, ""});
  int containers = 0;
  for (const Box& b : w->boxes) containers += b.material == Material::kContainer && std::abs(b.size.x() - 12.19) < 1e-9;
  EXPECT_GT(containers, 30);
}

TEST(WorldGen, BadSpecsNameTheProblem) {
  EXPECT_EQ(MakeWorld({"moon", 'S', 1, ""}).error(),
            "unknown world 'moon' (urban, campus, industrial, suburban, open, kitti, file)");
  EXPECT_EQ(MakeWorld({"urban", 'X', 1, ""}).error(), "world size 'X': expected S, M or L");
  EXPECT_NE(MakeWorld({"kitti", 'S', 1, ""}).error().find("needs the poses file"), std::string::npos);
  EXPECT_EQ(MakeWorld({"kitti", 'S', 1, "/nonexistent/00.txt"}).error(), "/nonexistent/00.txt: cannot open the KITTI poses file");
}

TEST(WorldGen, KittiRouteBecomesADrivableRoad) {
  CAIRN_REQUIRE_DATA(poses, "kitti_poses/00.txt");
  const auto route = LoadKittiRoute(poses);
  ASSERT_TRUE(route.ok()) << route.error();
  EXPECT_EQ(route->size(), 4541u);
  double length = 0;
  for (std::size_t i = 1; i < route->size(); ++i) length += std::hypot((*route)[i].x - (*route)[i - 1].x, (*route)[i].y - (*route)[i - 1].y);
  EXPECT_NEAR(length, 3724, 40);  // KITTI 00 is about 3.7 km
  // The first pose looks along +x (the frame of camera 0), the start is the origin.
  EXPECT_NEAR((*route)[0].x, 0, 1e-6);
  EXPECT_NEAR((*route)[0].yaw, 0, 1e-3);
  const auto w = MakeWorld({"kitti", 'S', 1, poses});
  ASSERT_TRUE(w.ok()) << w.error();
  Scene scene(*w);
  NavParams p;
  p.cell_m = 0.25;
  NavGrid nav(*w, scene, p);
  int drivable = 0;
  for (const Pose2& q : *route) drivable += nav.Drivable(q.x, q.y);
  EXPECT_GT(drivable, 0.97 * route->size());
  EXPECT_GT(w->boxes.size(), 200u);
}

}  // namespace
}  // namespace cairn::sim
