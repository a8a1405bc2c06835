#include "cairn/refiner/refiner.hpp"

#include <gtest/gtest.h>

#include <random>

namespace cairn::refiner {
namespace {

// A 21 x 21 lattice of vertices 1 m apart on flat ground (z = 0), 4-connected.
LocalGraph Lattice() {
  LocalGraph g;
  for (int y = 0; y <= 20; ++y) {
    for (int x = 0; x <= 20; ++x) g.vertices.emplace_back(x, y, 0);
  }
  for (int y = 0; y <= 20; ++y) {
    for (int x = 0; x <= 20; ++x) {
      const int i = y * 21 + x;
      if (x < 20) g.edges.push_back({i, i + 1, 1.0});
      if (y < 20) g.edges.push_back({i, i + 21, 1.0});
    }
  }
  return g;
}

// 0.2 m voxels over [-1, 21] x [-1, 21] x [-0.2, 1.4]; the floor layer (z < 0) occupied.
Occupancy Site() {
  Occupancy o = Occupancy::Empty({-1, -1, -0.2}, 0.2, 110, 110, 8);
  for (int y = 0; y < o.ny; ++y) {
    for (int x = 0; x < o.nx; ++x) o.Set(x, y, 0);
  }
  return o;
}

// A wall at x in [9.8, 10.2] from y = -1 up to y_end, full height.
void Wall(Occupancy& o, double y_end) {
  for (int z = 1; z < o.nz; ++z) {
    for (int y = 0; y < o.ny; ++y) {
      const double cy = o.origin.y() + (y + 0.5) * o.resolution_m;
      if (cy > y_end) continue;
      for (int x = 0; x < o.nx; ++x) {
        const double cx = o.origin.x() + (x + 0.5) * o.resolution_m;
        if (cx > 9.8 && cx < 10.2) o.Set(x, y, z);
      }
    }
  }
}

// The robot at p overlaps an occupied voxel: brute force over all voxels (circle vs square
// footprint, vertical interval overlap).
bool Collides(const Occupancy& o, const RobotShape& r, const Eigen::Vector3d& p) {
  for (int z = 0; z < o.nz; ++z) {
    const double z0 = o.origin.z() + z * o.resolution_m, z1 = z0 + o.resolution_m;
    if (z1 <= p.z() + r.ground_clearance_m || z0 >= p.z() + r.height_m) continue;
    for (int y = 0; y < o.ny; ++y) {
      for (int x = 0; x < o.nx; ++x) {
        if (!o.Occupied(x, y, z)) continue;
        const double x0 = o.origin.x() + x * o.resolution_m, y0 = o.origin.y() + y * o.resolution_m;
        const double dx = std::max({x0 - p.x(), 0.0, p.x() - (x0 + o.resolution_m)});
        const double dy = std::max({y0 - p.y(), 0.0, p.y() - (y0 + o.resolution_m)});
        if (dx * dx + dy * dy < r.radius_m * r.radius_m - 1e-9) return true;
      }
    }
  }
  return false;
}

void ExpectPathFree(const RefineProblem& p, const RefineResult& r) {
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) {
    const Eigen::Vector3d a = r.path[i], b = r.path[i + 1];
    const int n = std::max(1, static_cast<int>((b - a).norm() / 0.05));
    for (int k = 0; k <= n; ++k) {
      const Eigen::Vector3d q = a + (b - a) * (static_cast<double>(k) / n);
      ASSERT_FALSE(Collides(p.occupancy, p.robot, q)) << "path point " << q.transpose() << " of segment " << i;
    }
  }
}

TEST(Collision, CheckerAgreesWithBruteForce) {
  Occupancy o = Site();
  Wall(o, 12);
  const RobotShape robot;
  const CollisionChecker checker(o, robot);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(8, 12);
  int disagreements = 0, collisions = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), 0);
    const bool brute = Collides(o, robot, p);
    collisions += brute;
    // Points within a millimetre of touching may round either way.
    disagreements += brute != !checker.Free(p) && !(Collides(o, {robot.radius_m + 1e-3, robot.height_m, robot.ground_clearance_m}, p) &&
                                                      !Collides(o, {robot.radius_m - 1e-3, robot.height_m, robot.ground_clearance_m}, p));
  }
  EXPECT_GT(collisions, 50);
  EXPECT_EQ(disagreements, 0);
  EXPECT_TRUE(checker.Free({5, 5, 0}));  // the floor under the robot does not count
  EXPECT_FALSE(checker.SegmentFree({5, 5, 0}, {15, 5, 0}));
  EXPECT_TRUE(checker.SegmentFree({5, 15, 0}, {15, 15, 0}));
}

// The direct sweep (no FCL) gives FCL's answer on random clutter and random segments, ramps and
// steps included; cases within a millimetre of touching may round either way.
TEST(Collision, TheDirectSweepAgreesWithFcl) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  int segments = 0, blocked = 0, disagreements = 0;
  for (int world = 0; world < 20; ++world) {
    const double res = world % 2 ? 0.1 : 0.2;
    Occupancy o = Occupancy::Empty({-0.3 * world, 0.2 * world, -0.4}, res, 40, 30, 14);
    const double density = 0.0005 + 0.004 * u(rng);
    for (int z = 0; z < o.nz; ++z) {
      for (int y = 0; y < o.ny; ++y) {
        for (int x = 0; x < o.nx; ++x) {
          if (u(rng) < density) o.Set(x, y, z);
        }
      }
    }
    const RobotShape robot{0.2 + 0.3 * u(rng), 0.6 + 0.4 * u(rng), 0.1 + 0.1 * u(rng)};
    const CollisionChecker checker(o, robot);
    const Eigen::Vector3d lo = o.origin - Eigen::Vector3d(0.1, 0.1, 0), size(o.nx * res + 0.2, o.ny * res + 0.2, 0.6);
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d a = lo + size.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
      const Eigen::Vector3d b = a + Eigen::Vector3d(2 * u(rng) - 1, 2 * u(rng) - 1, 0.4 * u(rng) - 0.2);
      const bool fcl = checker.SegmentFree(a, b);
      const bool direct = SegmentFree(o, robot, a, b);
      ++segments;
      blocked += !fcl;
      const bool near_touch = SegmentFree(o, {robot.radius_m + 1e-3, robot.height_m, robot.ground_clearance_m}, a, b) !=
                              SegmentFree(o, {robot.radius_m - 1e-3, robot.height_m, robot.ground_clearance_m}, a, b);
      if (fcl != direct && !near_touch) {
        ++disagreements;
        ADD_FAILURE() << "world " << world << ": " << a.transpose() << " -> " << b.transpose() << " fcl " << fcl << " direct " << direct;
      }
    }
    EXPECT_TRUE(SegmentFree(o, robot, o.origin - Eigen::Vector3d(1, 1, 0), o.origin) == checker.SegmentFree(o.origin - Eigen::Vector3d(1, 1, 0), o.origin));
  }
  EXPECT_GT(blocked, segments / 5);
  EXPECT_LT(blocked, segments * 4 / 5);
  EXPECT_EQ(disagreements, 0);
}

RefineProblem Open() {
  RefineProblem p;
  p.start = {0, 0, 0};
  p.intersections = {{20, 0, 0}, {0, 20, 0}};
  p.exit = 0;
  p.frontiers = {{5, 5, 0}, {15, 3, 0}, {3, 16, 0}};
  p.loops = {{10, 12, 0}};
  p.graph = Lattice();
  p.occupancy = Site();
  return p;
}

TEST(Refiner, VisitsEveryWaypointAndEndsAtTheExit) {
  const RefineProblem p = Open();
  const auto r = Refine(p);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->order.size(), 7u);
  EXPECT_EQ(r->order.front().kind, WaypointKind::kStart);
  EXPECT_EQ(r->order.back().kind, WaypointKind::kIntersection);
  EXPECT_EQ(r->order.back().index, 0);
  EXPECT_TRUE(r->blocked.empty());
  EXPECT_TRUE(r->unreachable.empty());
  EXPECT_TRUE((r->path.front() - p.start).norm() < 1e-9);
  EXPECT_TRUE((r->path.back() - p.intersections[0]).norm() < 1e-6);
  // Every waypoint lies on the path (legs keep their ends).
  for (const auto& w : r->order) {
    double best = 1e9;
    for (const auto& q : r->path) best = std::min(best, (q - w.position).norm());
    EXPECT_LT(best, 1e-6) << w.position.transpose();
  }
  ExpectPathFree(p, *r);
  // Shortcutting leaves the path no longer than the graph tour, and no shorter than straight lines.
  double straight = 0;
  for (std::size_t i = 0; i + 1 < r->order.size(); ++i) straight += (r->order[i + 1].position - r->order[i].position).norm();
  EXPECT_LE(r->path_length_m, r->tour_cost + 1e-6);
  EXPECT_GE(r->path_length_m, straight - 1e-6);
  EXPECT_LT(r->path_length_m, r->tour_cost - 1.0);  // the lattice's staircases were cut
}

TEST(Refiner, AStaleGraphThroughAWallIsRepairedOrCutNeverCrossed) {
  RefineProblem p = Open();
  p.start = {5, 5, 0};
  p.intersections = {{15, 5, 0}};
  p.exit = 0;
  p.frontiers.clear();
  p.loops.clear();
  Wall(p.occupancy, 14);  // a gap above y = 14
  const auto r = Refine(p);
  ASSERT_TRUE(r.ok()) << r.error();
  ExpectPathFree(p, *r);
  if (r->blocked.empty()) {
    EXPECT_TRUE((r->path.back() - p.intersections[0]).norm() < 1e-6);  // around the wall, through the gap
    double max_y = 0;
    for (const auto& q : r->path) max_y = std::max(max_y, q.y());
    EXPECT_GT(max_y, 14.0);
  }
  // No gap at all: the leg cannot be made valid; it is reported and the path stops short.
  Wall(p.occupancy, 30);
  const auto closed = Refine(p);
  ASSERT_TRUE(closed.ok()) << closed.error();
  ASSERT_EQ(closed->blocked.size(), 1u);
  EXPECT_NE(closed->blocked[0].reason.find("blocked"), std::string::npos) << closed->blocked[0].reason;
  ExpectPathFree(p, *closed);
  for (const auto& q : closed->path) EXPECT_LT(q.x(), 10.0);
}

TEST(Refiner, AWaypointJoinsTheGraphWhereAnEdgeLeadsOnAndTheWayThereIsFree) {
  // The start's nearest vertex lost its edges (a refusal cut them): it joins at the next one.
  RefineProblem p = Open();
  p.start = {0.2, 0.1, 0};
  std::erase_if(p.graph.edges, [](const GraphEdge& e) { return e.a == 0 || e.b == 0; });
  const auto r = Refine(p);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(r->unreachable.empty()) << r->unreachable.size() << " unreachable from the isolated vertex";
  EXPECT_NE(r->order.front().vertex, 0);
  ExpectPathFree(p, *r);
  // East of a wall, the nearest vertex lies west of it, 1.4 m off; an east one 2 m off joins.
  RefineProblem q;
  q.occupancy = Site();
  Wall(q.occupancy, 30);
  q.graph.vertices = {{9.3, 5, 0}, {9.3, 8, 0}, {10.7, 7, 0}, {14, 7, 0}};
  q.graph.edges = {{0, 1, 3.0}, {2, 3, 3.3}};
  q.start = {10.7, 5, 0};
  q.intersections = {{14, 7, 0}};
  q.exit = 0;
  const auto e = Refine(q);
  ASSERT_TRUE(e.ok()) << e.error();
  EXPECT_TRUE(e->unreachable.empty());
  EXPECT_TRUE(e->blocked.empty());
  EXPECT_EQ(e->order.front().vertex, 2);
  ExpectPathFree(q, *e);
  ASSERT_FALSE(e->path.empty());
  EXPECT_TRUE((e->path.back() - q.intersections[0]).norm() < 1e-6);
}

// A robot stopped within its radius of a wall the map shows (urban-M seed 101, 229 s: at a curb
// the traversability refused, the start "inside an obstacle" cut every leg, and the robot was sent
// the unchecked global path into the curb for 438 s): the path leaves the wall's reach first, by
// the nearest way out, and goes on free. Deep inside a wall there is no way out within reach: the
// leg is cut, as before.
TEST(Refiner, AStartWithinAnObstaclesReachLeavesItFirst) {
  RefineProblem p = Open();
  p.frontiers.clear();
  p.loops.clear();
  Wall(p.occupancy, 30);               // x in [9.8, 10.2]
  p.start = {9.52, 5, 0};              // 0.28 m from the wall, radius 0.35
  p.intersections = {{6, 12, 0}};
  p.exit = 0;
  ASSERT_TRUE(Collides(p.occupancy, p.robot, p.start));
  RefineOptions escape;
  escape.escape_m = 1.0;
  const auto r = Refine(p, escape);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(r->blocked.empty()) << r->blocked.front().reason;
  ASSERT_GE(r->path.size(), 3u);
  EXPECT_TRUE((r->path.front() - p.start).norm() < 1e-9);
  EXPECT_NEAR(r->escaped_m, 0.10, 1e-6);  // the nearest free ring, 5 cm apart: 0.38 m off the wall
  EXPECT_LT(r->path[1].x(), p.start.x());  // away from the wall
  EXPECT_FALSE(Collides(p.occupancy, p.robot, r->path[1]));
  RefineProblem rest = p;
  RefineResult after = *r;
  after.path.erase(after.path.begin());
  ExpectPathFree(rest, after);
  EXPECT_TRUE((r->path.back() - p.intersections[0]).norm() < 1e-6);
  // The same without the way out (the default): the leg from the start is cut where the robot stands.
  const auto stuck = Refine(p);
  ASSERT_TRUE(stuck.ok()) << stuck.error();
  ASSERT_EQ(stuck->blocked.size(), 1u);
  EXPECT_NE(stuck->blocked[0].reason.find("start"), std::string::npos) << stuck->blocked[0].reason;
  // In the wall itself, 1 m deep from both faces: none within 1 m, the leg is cut.
  for (double x = 10.2; x < 12.2; x += 0.2) {
    for (int z = 1; z < p.occupancy.nz; ++z) {
      for (int y = 0; y < p.occupancy.ny; ++y) {
        const int i = static_cast<int>(std::floor((x + 0.1 - p.occupancy.origin.x()) / p.occupancy.resolution_m));
        p.occupancy.Set(i, y, z);
      }
    }
  }
  p.start = {11.0, 5, 0};
  const auto deep = Refine(p, escape);
  ASSERT_TRUE(deep.ok()) << deep.error();
  EXPECT_EQ(deep->escaped_m, 0.0);
  ASSERT_EQ(deep->blocked.size(), 1u);
  EXPECT_NE(deep->blocked[0].reason.find("start"), std::string::npos) << deep->blocked[0].reason;
}

TEST(Refiner, UnreachableWaypointsAreReported) {
  RefineProblem p = Open();
  p.graph.vertices.emplace_back(40, 40, 0);  // an island: no edges
  p.frontiers.push_back({41, 40, 0});
  const auto r = Refine(p);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->unreachable.size(), 1u);
  EXPECT_EQ(r->unreachable[0].kind, WaypointKind::kFrontier);
  EXPECT_EQ(r->unreachable[0].index, 3);
  EXPECT_EQ(r->order.size(), 7u);
}

TEST(Refiner, BadInputIsNamed) {
  RefineProblem p = Open();
  p.graph.edges.push_back({0, 9999, 1});
  EXPECT_EQ(Refine(p).error(), "graph.edges[840] joins an unknown vertex");
  p = Open();
  p.graph.edges[3].cost = -1;
  EXPECT_EQ(Refine(p).error(), "graph.edges[3].cost must be finite and >= 0");
  p = Open();
  p.frontiers[1].x() = std::nan("");
  EXPECT_EQ(Refine(p).error(), "frontier_viewpoints[1] is not finite or beyond 1e6 m");
  p = Open();
  p.start.x() = 2e154;  // would overflow the nearest-vertex search
  EXPECT_EQ(Refine(p).error(), "start is not finite or beyond 1e6 m");
  p = Open();
  p.frontiers.assign(2500, Eigen::Vector3d(1, 1, 0));
  EXPECT_EQ(Refine(p).error(), "2504 waypoints exceed 2000");
  p = Open();
  p.exit = 5;
  EXPECT_EQ(Refine(p).error(), "exit_intersection 5 is not -1 or an index into 2 intersections");
  p = Open();
  p.occupancy.bits.pop_back();
  EXPECT_NE(Refine(p).error().find("occupancy.occupied has"), std::string::npos);
  p = Open();
  p.graph = {};
  EXPECT_EQ(Refine(p).error(), "graph: no vertices");
}

}  // namespace
}  // namespace cairn::refiner
