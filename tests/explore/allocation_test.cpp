#include "cairn/explore/allocation.hpp"
#include "cairn/explore/explorer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace cairn::explore {
namespace {

// A 10 x 10 lattice of 1 m with a wall between x = 4 and x = 5 below y = 8, and an island of
// three vertices at x = 20 that nothing joins.
struct Lattice {
  topo::SubgraphDelta delta;
  std::vector<Eigen::Vector3d> at;
  std::vector<std::vector<double>> floyd;

  Lattice() {
    delta.seq = 1;
    auto add = [&](double x, double y) {
      const auto id = static_cast<std::uint32_t>(at.size());
      delta.vertices.push_back({id, 0, {x, y, 0}});
      at.emplace_back(x, y, 0);
      return id;
    };
    for (int y = 0; y < 10; ++y) {
      for (int x = 0; x < 10; ++x) add(x, y);
    }
    for (int y = 0; y < 10; ++y) {
      for (int x = 0; x < 10; ++x) {
        const auto id = static_cast<std::uint32_t>(y * 10 + x);
        if (x + 1 < 10 && !(x == 4 && y < 8)) delta.edges.push_back({id, id + 1, 1.0});
        if (y + 1 < 10) delta.edges.push_back({id, id + 10, 1.0});
      }
    }
    const auto i0 = add(20, 0), i1 = add(21, 0), i2 = add(22, 0);
    delta.edges.push_back({i0, i1, 1.0});
    delta.edges.push_back({i1, i2, 1.0});
    // Brute force: Floyd-Warshall over the same edges.
    const std::size_t n = at.size();
    floyd.assign(n, std::vector<double>(n, std::numeric_limits<double>::infinity()));
    for (std::size_t i = 0; i < n; ++i) floyd[i][i] = 0;
    for (const auto& e : delta.edges) floyd[e.a][e.b] = floyd[e.b][e.a] = (at[e.a] - at[e.b]).norm();
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = 0; j < n; ++j) floyd[i][j] = std::min(floyd[i][j], floyd[i][k] + floyd[k][j]);
      }
    }
  }
  topo::FusedGraph Fused() const {
    topo::FusedGraph g;
    g.Offer("a", delta, [](const std::string&, std::uint32_t) -> std::optional<Eigen::Isometry3d> { return Eigen::Isometry3d::Identity(); }, nullptr);
    return g;
  }
  std::size_t Id(double x, double y) const {
    for (std::size_t i = 0; i < at.size(); ++i) {
      if ((at[i] - Eigen::Vector3d(x, y, 0)).norm() < 1e-9) return i;
    }
    return 0;
  }
};

TEST(Allocation, CostsAreGraphShortestPathsAndUnreachableTasksAreNamed) {
  const Lattice l;
  const topo::FusedGraph g = l.Fused();
  const std::vector<Eigen::Vector3d> robots = {{0.2, 0.1, 0}, {9, 0, 0}};
  const std::vector<TeamTask> tasks = {{{2, 5, 0}, 10, "a"}, {{7, 2, 0}, 5, "b"}, {{21, 0, 0}, 8, "a"}, {{50, 50, 0}, 3, "b"}};
  const auto a = BuildAllocation(g, robots, tasks);
  ASSERT_TRUE(a.ok()) << a.error();
  EXPECT_EQ(a->unreachable, (std::vector<std::size_t>{2, 3}));  // the island, and off the graph
  ASSERT_EQ(a->task_index, (std::vector<std::size_t>{0, 1}));
  // Against Floyd-Warshall: robot 0 at (0, 0) to the task at (7, 2) goes round the wall.
  const std::vector<std::size_t> ids = {l.Id(0, 0), l.Id(9, 0), l.Id(2, 5), l.Id(7, 2)};
  for (std::size_t i = 0; i < ids.size(); ++i) {
    for (std::size_t j = 0; j < ids.size(); ++j) EXPECT_NEAR(a->problem.costs(i, j), l.floyd[ids[i]][ids[j]], 1e-9) << i << " " << j;
  }
  EXPECT_NEAR(a->problem.costs(0, 3), 7 + 2 + 2 * (8 - 2), 1e-9);  // up to y = 8, across, back down
  // The problem is one the allocator solves: each task to one robot.
  const auto s = mdvrp::Solve(a->problem);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_TRUE(s->unassigned.empty());
  std::size_t assigned = 0;
  for (const auto& r : s->routes) assigned += r.size();
  EXPECT_EQ(assigned, 2u);
  // A robot off the graph (urban-M seed 17, mtsp: one robot backing out of an island failed every
  // robot's plan for the rest of the run) is named and reaches nothing; the other takes the tasks.
  const auto off = BuildAllocation(g, {{0, 0, 0}, {40, 40, 0}}, tasks);
  ASSERT_TRUE(off.ok()) << off.error();
  EXPECT_EQ(off->off_graph, (std::vector<std::size_t>{1}));
  EXPECT_EQ(off->robot_nodes[1], -1);
  EXPECT_EQ(off->task_index, (std::vector<std::size_t>{0, 1}));
  const auto planned = mdvrp::Solve(off->problem);
  ASSERT_TRUE(planned.ok()) << planned.error();
  EXPECT_EQ(planned->routes[0].size(), 2u);
  EXPECT_TRUE(planned->routes[1].empty());
  // Everyone off the graph: every task unreachable, nothing to allocate.
  const auto none = BuildAllocation(g, {{40, 40, 0}}, tasks);
  ASSERT_TRUE(none.ok()) << none.error();
  EXPECT_EQ(none->unreachable.size(), tasks.size());
  EXPECT_TRUE(none->problem.tasks.empty());
  EXPECT_EQ(BuildAllocation(g, {}, tasks).error(), "allocation: no robots");
}

TEST(Allocation, TurningTowardTheFirstTaskCostsItsTimeInMetres) {
  const Lattice l;
  const topo::FusedGraph g = l.Fused();
  // A robot at (2, 2) heading east; one task 2 m behind it, one 2 m ahead.
  const std::vector<TeamTask> tasks = {{{0, 2, 0}, 10, "a"}, {{4, 2, 0}, 10, "a"}};
  AllocationOptions o;
  o.headings = {0.0};
  const auto plain = BuildAllocation(g, {{2, 2, 0}}, tasks, o);
  ASSERT_TRUE(plain.ok()) << plain.error();
  EXPECT_NEAR(plain->problem.costs(0, 1), 2.0, 1e-9);
  EXPECT_NEAR(plain->problem.costs(0, 2), 2.0, 1e-9);
  o.turn_cost_m_per_rad = 1.2;
  const auto turning = BuildAllocation(g, {{2, 2, 0}}, tasks, o);
  ASSERT_TRUE(turning.ok()) << turning.error();
  EXPECT_NEAR(turning->problem.costs(0, 1), 2.0 + 1.2 * M_PI, 1e-9);  // a half turn
  EXPECT_NEAR(turning->problem.costs(1, 0), turning->problem.costs(0, 1), 1e-12);
  EXPECT_NEAR(turning->problem.costs(0, 2), 2.0, 1e-9);
  EXPECT_NEAR(turning->problem.costs(1, 2), 4.0, 1e-9);  // between tasks: the path only
  const auto s = mdvrp::Solve(turning->problem);
  ASSERT_TRUE(s.ok()) << s.error();
  ASSERT_EQ(s->routes[0].size(), 2u);
  EXPECT_EQ(s->routes[0].front(), 2) << "ahead first";
  // No heading (the robot sets out from its goal), or closed tours: no turn cost.
  o.headings = {std::nullopt};
  EXPECT_NEAR(BuildAllocation(g, {{2, 2, 0}}, tasks, o)->problem.costs(0, 1), 2.0, 1e-9);
  o.headings = {0.0};
  o.closed = true;
  EXPECT_NEAR(BuildAllocation(g, {{2, 2, 0}}, tasks, o)->problem.costs(0, 1), 2.0, 1e-9);
}

// A robot on the island at x = 20-22 that came there from the lattice, then turned on the spot
// (a keyframe per 15 degrees, a hand's width apart): the way back is its track through places a
// metre apart at least, to where the lattice (which holds the task) begins; not a jitter in place.
TEST(Allocation, TheWayBackFromAnIslandFollowsTheTrackNotItsJitter) {
  const Lattice l;
  const topo::FusedGraph g = l.Fused();
  std::vector<Eigen::Vector3d> track;
  for (double x = 8; x <= 21; x += 1) track.emplace_back(x, 0, 0);
  for (int k = 0; k < 30; ++k) track.emplace_back(21 + 0.15 * std::cos(k), 0.15 * std::sin(k), 0);
  const std::vector<TeamTask> tasks = {{{2, 5, 0}, 10, "a"}};
  const Eigen::Vector3d here(21.1, 0.1, 0);
  const auto path = BacktrackPath(g, track, tasks, here, 2.0, 60.0);
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path.front(), here);
  for (std::size_t i = 1; i < path.size(); ++i) EXPECT_GE((path[i] - path[i - 1]).head<2>().norm(), 1.0) << "at " << path[i].transpose();
  EXPECT_LE(path.back().x(), 11.0 + 1e-9) << "ends where the lattice is within 2 m";
  EXPECT_GE(path.back().x(), 10.0);
  // The only task off the graph: nowhere to go back to.
  EXPECT_TRUE(BacktrackPath(g, track, {{{50, 50, 0}, 10, "a"}}, here, 2.0, 60.0).empty());
}

TEST(Allocation, TheWayBackFromAnIslandCutsOutTheDeadEndTheRobotDroveIntoAndOutOf) {
  const Lattice l;
  const topo::FusedGraph g = l.Fused();
  // Along y = 0 to the island at x = 21, 6 m south into a dead end, and 4 m back north.
  std::vector<Eigen::Vector3d> track;
  for (double x = 8; x <= 21; x += 1) track.emplace_back(x, 0, 0);
  for (double y = -1; y >= -6; y -= 1) track.emplace_back(21, y, 0);
  for (double y = -5; y <= -2; y += 1) track.emplace_back(21.3, y, 0);
  const std::vector<TeamTask> tasks = {{{2, 5, 0}, 10, "a"}};
  const Eigen::Vector3d here(21.4, -2, 0);
  const auto path = BacktrackPath(g, track, tasks, here, 2.0, 60.0);
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path.front(), here);
  for (const auto& p : path) EXPECT_GE(p.y(), -2.0) << "back into the dead end at " << p.transpose();
  for (std::size_t i = 1; i < path.size(); ++i) EXPECT_GE((path[i] - path[i - 1]).head<2>().norm(), 1.0) << "at " << path[i].transpose();
  EXPECT_LE(path.back().x(), 11.0 + 1e-9) << "ends where the lattice is within 2 m";
  EXPECT_GE(path.back().x(), 10.0);
}

// urban-M 101: the graph node nearest a robot in a curb's corner lay 1 m behind it, and the path
// from there came back past the robot; the vehicle steered for the way back, into the curb.
TEST(Allocation, APathFromANodeBehindTheRobotStartsWhereItPassesTheRobot) {
  const Eigen::Vector3d here(0, 0, 0);
  const std::vector<Eigen::Vector3d> path = {{0.9, -0.4, 0}, {0.2, 0.1, 0}, {-0.8, 0.1, 0}, {-1.8, 0.1, 0}, {-2.8, 0.1, 0}};
  const auto skipped = SkipBehind(path, here, 3.0);
  ASSERT_EQ(skipped.size(), 4u);
  EXPECT_EQ(skipped.front(), path[1]);
  EXPECT_EQ(skipped.back(), path.back());
  // A path that leads away from the robot keeps its start.
  const std::vector<Eigen::Vector3d> away = {{0.3, 0, 0}, {1.3, 0, 0}, {2.3, 0, 0}};
  EXPECT_EQ(SkipBehind(away, here, 3.0), away);
  // Only the first look_m count: a path that comes back later is a route, not a start behind.
  const std::vector<Eigen::Vector3d> later = {{0.5, 0, 0}, {3, 0, 0}, {3, 3, 0}, {0.1, 0.2, 0}};
  EXPECT_EQ(SkipBehind(later, here, 3.0), later);
  EXPECT_TRUE(SkipBehind({}, here, 3.0).empty());
}

// Backing out of a tight place: the robot's own track walked back, the dead end it drove into and
// out of cut out, until the path is as long as asked; a track too short gives none.
TEST(Allocation, BackingOutFollowsTheTrackBackAsFarAsAskedAndNoFarther) {
  std::vector<Eigen::Vector3d> track;
  for (double x = 0; x <= 10; x += 0.5) track.emplace_back(x, 0, 0);
  for (double y = -1; y >= -4; y -= 1) track.emplace_back(10, y, 0);  // into a dead end ...
  for (double y = -3; y <= -1; y += 1) track.emplace_back(10.2, y, 0);  // ... and out again
  const Eigen::Vector3d here(10.3, -0.8, 0);
  const auto path = BackOutPath(track, here, 3.0);
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path.front(), here);
  double length = 0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    EXPECT_GE((path[i] - path[i - 1]).head<2>().norm(), 1.0) << "at " << path[i].transpose();
    EXPECT_GE(path[i].y(), -1.0 - 1e-9) << "back into the dead end at " << path[i].transpose();
    length += (path[i] - path[i - 1]).norm();
  }
  EXPECT_GE(length, 3.0);
  EXPECT_LT(length, 3.0 + 1.5) << "no farther than the next keyframe past the length asked";
  EXPECT_LT(path.back().x(), 8.0);
  EXPECT_TRUE(BackOutPath(track, here, 40.0).empty()) << "the track is shorter than that";
  EXPECT_TRUE(BackOutPath({}, here, 3.0).empty());
}

TEST(Allocation, TheEdgesABlockedStretchCrossesAreNamedAndCutTheNextPathGoesAround) {
  const Lattice l;
  topo::FusedGraph g = l.Fused();
  // Something on the edge (1, 2)-(1, 3) that the graph does not know of.
  const auto free = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d m = 0.5 * (a + b);
    return (m.head<2>() - Eigen::Vector2d(1, 2.5)).norm() > 0.1;
  };
  const Eigen::Vector3d from(1.1, 0.1, 0), to(1, 5, 0);
  const auto edges = BlockedEdges(g, from, to, free, 1.0);
  ASSERT_EQ(edges.size(), 1u);
  const std::set<int> ends = {edges[0].first, edges[0].second};
  EXPECT_EQ(ends, (std::set<int>{g.NodeOf("a", static_cast<std::uint32_t>(l.Id(1, 2))), g.NodeOf("a", static_cast<std::uint32_t>(l.Id(1, 3)))}));
  const int a = g.NearestConnected(from, 1.0), b = g.NearestConnected(to, 1.0);
  ASSERT_NEAR(g.ShortestPath(a, b)->cost, 5.0, 1e-9);
  EXPECT_TRUE(g.Cut(edges[0].first, edges[0].second));
  EXPECT_FALSE(g.Cut(edges[0].first, edges[0].second)) << "cut already";
  EXPECT_EQ(g.stats().edges_cut, 1u);
  EXPECT_NEAR(g.ShortestPath(a, b)->cost, 7.0, 1e-9) << "around the cut edge";
  EXPECT_TRUE(BlockedEdges(g, from, to, free, 1.0).empty()) << "the way around is free";
  // Nothing blocked, an end off the graph, ends not connected: nothing to cut.
  const auto all_free = [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return true; };
  EXPECT_TRUE(BlockedEdges(g, {0, 0, 0}, {9, 9, 0}, all_free, 1.0).empty());
  EXPECT_TRUE(BlockedEdges(g, {0, 0, 0}, {50, 50, 0}, free, 1.0).empty());
  EXPECT_TRUE(BlockedEdges(g, {0, 0, 0}, {21, 0, 0}, free, 1.0).empty());
}

TEST(Allocation, PathsFollowTheGraphAndTasksMerge) {
  const Lattice l;
  const topo::FusedGraph g = l.Fused();
  const auto path = GraphPath(g, {0, 0, 0}, {7, 2, 0});
  ASSERT_TRUE(path.ok()) << path.error();
  EXPECT_EQ(path->front(), Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(path->back(), Eigen::Vector3d(7, 2, 0));
  double length = 0;
  for (std::size_t i = 0; i + 1 < path->size(); ++i) {
    length += ((*path)[i + 1] - (*path)[i]).norm();
    EXPECT_FALSE((*path)[i].y() < 8 && (*path)[i].x() <= 4 && (*path)[i + 1].x() >= 5) << "through the wall";
  }
  EXPECT_NEAR(length, l.floyd[l.Id(0, 0)][l.Id(7, 2)], 1e-9);
  EXPECT_FALSE(GraphPath(g, {0, 0, 0}, {21, 0, 0}).ok());
  const auto merged = MergeTasks({{{0, 0, 0}, 1, "a"}, {{0.5, 0, 0}, 3, "b"}, {{5, 5, 0}, 2, "a"}}, 1.0);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].owner, "b");  // the higher gain stays
  EXPECT_EQ(merged[1].position, Eigen::Vector3d(5, 5, 0));
}

TEST(Allocation, OnTheWayKeepsThePlacesThatLengthenTheDriveLittle) {
  const Lattice l;
  const topo::FusedGraph g = l.Fused();
  // From (0, 0) to (0, 9) on the wall's left: (2, 4) adds 4 m, (3, 3) 6 m, (6, 2) lies behind the
  // wall (adds 24 m), (21, 0) is on the island and (40, 40) off the graph.
  const std::vector<Eigen::Vector3d> places = {{6, 2, 0}, {2, 4, 0}, {21, 0, 0}, {3, 3, 0}, {40, 40, 0}};
  const std::size_t from = l.Id(0, 0), to = l.Id(0, 9);
  for (double cap : {0.0, 4.0, 5.9, 6.0, 23.9, 24.0, 100.0}) {
    std::vector<std::size_t> expected;
    for (std::size_t i = 0; i < places.size(); ++i) {
      const std::size_t n = l.Id(places[i].x(), places[i].y());
      if ((places[i] - l.at[n]).norm() > 1e-9) continue;  // not a lattice vertex
      const double extra = l.floyd[from][n] + l.floyd[n][to] - l.floyd[from][to];
      if (std::isfinite(extra) && extra <= cap) expected.push_back(i);
    }
    EXPECT_EQ(OnTheWay(g, {0, 0, 0}, {0, 9, 0}, places, cap, 10), expected) << "cap " << cap;
  }
  EXPECT_EQ(OnTheWay(g, {0, 0, 0}, {0, 9, 0}, places, 6.0, 10), (std::vector<std::size_t>{1, 3}));
  EXPECT_EQ(OnTheWay(g, {0, 0, 0}, {0, 9, 0}, places, 100.0, 2), (std::vector<std::size_t>{0, 1}));  // the first two, best first
  EXPECT_TRUE(OnTheWay(g, {0, 0, 0}, {21, 0, 0}, places, 100.0, 10).empty());  // the end cannot be reached
}

}  // namespace
}  // namespace cairn::explore
