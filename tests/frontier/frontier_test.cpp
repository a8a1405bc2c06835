#include "cairn/frontier/frontier.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "cairn/sim/lidar.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/topo/subgraph.hpp"

namespace cairn::frontier {
namespace {

using topo::CellLabel;

topo::TraversabilityGrid Blank(CellLabel label, int n = 100) {
  topo::TraversabilityGrid g;
  g.origin = {-10, -10};
  g.resolution_m = 0.2;
  g.nx = g.ny = n;
  g.labels.assign(static_cast<std::size_t>(n * n), label);
  g.ground_z.assign(static_cast<std::size_t>(n * n), 0.0f);
  return g;
}

// A graph of vertices 1 m apart over [x0, x1] x [y0, y1] (no edges).
topo::FusedGraph Lattice(double x0 = -9, double x1 = 9, double y0 = -9, double y1 = 9) {
  topo::FusedGraph graph;
  topo::SubgraphDelta d;
  d.seq = 1;
  std::uint32_t id = 0;
  for (double y = y0; y <= y1; y += 1) {
    for (double x = x0; x <= x1; x += 1) d.vertices.push_back({id++, 0, Eigen::Vector3d(x, y, 0)});
  }
  graph.Offer("a", d, [](const std::string&, std::uint32_t) -> std::optional<Eigen::Isometry3d> { return Eigen::Isometry3d::Identity(); }, nullptr);
  return graph;
}

TEST(Frontier, VisibleUnknownVolumeIsTheUnoccludedDisc) {
  FrontierConfig c;
  c.sensor_range_m = 5;
  c.gain_rays = 2000;
  c.gain_height_m = 2;
  topo::TraversabilityGrid g = Blank(CellLabel::kUnknown);
  const double disc = M_PI * 25 * 2;  // cells touched: between the disc and one a cell wider
  EXPECT_GE(VisibleUnknownVolume(g, {0, 0}, c), disc);
  EXPECT_LE(VisibleUnknownVolume(g, {0, 0}, c), M_PI * 5.2 * 5.2 * 2);
  // A wall along x = 0.5 hides the half plane beyond it.
  for (int y = 0; y < g.ny; ++y) g.labels[g.Index(g.CellOf({0.5, 0}).x(), y)] = CellLabel::kObstacle;
  EXPECT_NEAR(VisibleUnknownVolume(g, {0, 0}, c), 0.5 * disc + 0.5 * 2 * 5 * 2 * 0.5, 0.05 * disc);
  // Known ground adds nothing.
  EXPECT_EQ(VisibleUnknownVolume(Blank(CellLabel::kTraversable), {0, 0}, c), 0.0);
}

// Unknown the grid encloses and that is small is a shadow: no frontier faces it and it adds no
// gain. The same hole made larger than max_shadow_m2, or the unknown beyond the grid's edge, is
// open space with frontiers.
TEST(Frontier, ShadowsAreNoFrontiersOpenUnknownIs) {
  FrontierConfig c;
  c.max_shadow_m2 = 8.0;
  const topo::FusedGraph graph = Lattice();
  const auto hole = [](topo::TraversabilityGrid& g, double half_m) {
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        if ((g.Centre(x, y) - Eigen::Vector2d(3, 3)).cwiseAbs().maxCoeff() < half_m) g.labels[g.Index(x, y)] = CellLabel::kUnknown;
      }
    }
  };
  topo::TraversabilityGrid g = Blank(CellLabel::kTraversable);
  hole(g, 1.0);  // 4 m^2 behind something: a shadow
  const auto open = OpenUnknown(g, c);
  EXPECT_EQ(std::count(open.begin(), open.end(), 1), 0);
  FrontierResult f = FindFrontiers(g, graph, c);
  EXPECT_EQ(f.frontier_cells, 0u);
  EXPECT_TRUE(f.viewpoints.empty());
  EXPECT_GT(VisibleUnknownVolume(g, {0, 0}, c, nullptr), 0.0);  // counted without the open mask ...
  EXPECT_EQ(VisibleUnknownVolume(g, {0, 0}, c, &open), 0.0);     // ... and not with it
  // The same hole at 16 m^2: open, frontiers around it, a task facing it.
  topo::TraversabilityGrid big = Blank(CellLabel::kTraversable);
  hole(big, 2.0);
  f = FindFrontiers(big, graph, c);
  EXPECT_GT(f.frontier_cells, 60u);
  ASSERT_FALSE(f.viewpoints.empty());
  EXPECT_LT((f.viewpoints.front().position.head<2>() - Eigen::Vector2d(3, 3)).norm(), 5.0);
  // A small unknown patch at the grid's edge is open too: beyond the edge lies the unknown.
  topo::TraversabilityGrid edge = Blank(CellLabel::kTraversable);
  for (int y = 40; y < 45; ++y) {
    for (int x = 0; x < 5; ++x) edge.labels[edge.Index(x, y)] = CellLabel::kUnknown;
  }
  const auto edge_open = OpenUnknown(edge, c);
  EXPECT_EQ(std::count(edge_open.begin(), edge_open.end(), 1), 25);
}

// Ground seen only from afar is not explored: with an explored mask (a disc of 5 m around the
// robot) over a grid of known ground, the frontier is the disc's edge and the viewpoints look out
// of it; the ground beyond counts as gain. Without the mask the same grid has no frontier.
TEST(Frontier, GroundSeenFromAfarIsOpenSpaceWithAnExploredMask) {
  FrontierConfig c;
  const topo::FusedGraph graph = Lattice();
  const topo::TraversabilityGrid g = Blank(CellLabel::kTraversable);
  EXPECT_EQ(FindFrontiers(g, graph, c).frontier_cells, 0u);
  std::vector<char> explored(g.labels.size(), 0);
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) explored[g.Index(x, y)] = g.Centre(x, y).norm() < 5.0 ? kExplored : kUnexplored;
  }
  const FrontierResult f = FindFrontiers(g, graph, c, &explored);
  EXPECT_GT(f.frontier_cells, 100u);  // the disc's rim: 2 pi 5 m / 0.2 m = 157 cells
  ASSERT_FALSE(f.viewpoints.empty());
  for (const auto& v : f.viewpoints) {
    EXPECT_GT(v.gain_m3, 50.0);
    EXPECT_GE(v.position.head<2>().norm(), 2.0) << v.position.transpose();  // 2.5 m in from the rim, on a node
  }
  // Open space: the ground outside the disc, and nothing inside.
  const auto open = OpenSpace(g, c, &explored);
  EXPECT_EQ(open[g.Index(50, 50)], 0);
  EXPECT_EQ(open[g.Index(5, 5)], 1);
  // A mask of the wrong size is ignored.
  const std::vector<char> wrong(7, 1);
  EXPECT_EQ(FindFrontiers(g, graph, c, &wrong).frontier_cells, 0u);
}

// Ground a peer drove along, known here only from afar: rings of ground 1 m apart with unknown
// between them (a LiDAR's rings at 20 m). Where the peer saw it, the peer's map speaks: the
// unknown between the rings faces no frontier and counts for no gain. Where this robot came near
// (or a peer came near but could not see), it is a frontier as before (the same rings, the same
// unknown), and so it is with peer_explored_unknown_open.
TEST(Frontier, UnknownAPeerSawFacesNoFrontier) {
  const topo::FusedGraph graph = Lattice();
  topo::TraversabilityGrid g = Blank(CellLabel::kTraversable);
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      if (y % 5 != 0) g.labels[g.Index(x, y)] = CellLabel::kUnknown;  // a ring every 5 cells
    }
  }
  for (const char who : {kSeenByPeer, kExplored}) {
    const std::vector<char> explored(g.labels.size(), who);
    FrontierConfig c;
    c.peer_explored_unknown_open = false;
    const FrontierResult f = FindFrontiers(g, graph, c, &explored);
    if (who == kSeenByPeer) {
      EXPECT_EQ(f.frontier_cells, 0u);
      EXPECT_TRUE(f.viewpoints.empty());
      const std::vector<char> open = OpenSpace(g, c, &explored);
      EXPECT_EQ(VisibleUnknownVolume(g, {0, 0}, c, &open), 0.0);
      c.peer_explored_unknown_open = true;
      EXPECT_GT(FindFrontiers(g, graph, c, &explored).frontier_cells, 1000u);
    } else {
      EXPECT_GT(f.frontier_cells, 1000u);  // every ring cell but the border's: 19 rings of 98
      EXPECT_FALSE(f.viewpoints.empty());
    }
  }
}

// A robot drives into a yard: the frontier viewpoints sit on graph nodes, look at unknown
// ground, and their number and gain shrink as the robot covers the yard.
// A street seen from its end: ground is known to x = 6, unknown beyond, but the graph (a chain
// of connected vertices along y = 0) ends at x = 0, short of the frontier: the footprint test
// refuses ground seen only from afar. The frontier's task is then the graph's end that sees it;
// a wall between them hides it.
TEST(Frontier, AFrontierBeyondTheGraphsEndIsSeenFromTheNearestNodeInSight) {
  topo::TraversabilityGrid g = Blank(CellLabel::kTraversable);
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      if (g.Centre(x, y).x() > 6) g.labels[g.Index(x, y)] = CellLabel::kUnknown;
    }
  }
  topo::FusedGraph graph;
  topo::SubgraphDelta d;
  d.seq = 1;
  for (std::uint32_t i = 0; i <= 8; ++i) {
    d.vertices.push_back({i, 0, Eigen::Vector3d(-8.0 + i, 0, 0)});
    if (i > 0) d.edges.push_back({i - 1, i, 1.0});
  }
  graph.Offer("a", d, [](const std::string&, std::uint32_t) -> std::optional<Eigen::Isometry3d> { return Eigen::Isometry3d::Identity(); }, nullptr);
  FrontierConfig c;
  c.max_reach_m = 0;
  const FrontierResult none = FindFrontiers(g, graph, c);
  ASSERT_FALSE(none.clusters.empty());
  EXPECT_TRUE(none.viewpoints.empty()) << "no graph node within " << c.max_projection_m << " m of a shell candidate";
  EXPECT_EQ(none.unplaced, none.clusters.size());
  c.max_reach_m = 7.5;
  const FrontierResult reached = FindFrontiers(g, graph, c);
  ASSERT_FALSE(reached.viewpoints.empty());
  EXPECT_EQ(reached.reached_back, reached.viewpoints.size());
  for (const Viewpoint& v : reached.viewpoints) {
    const Eigen::Vector3d centroid = reached.clusters[static_cast<std::size_t>(v.cluster)].centroid;
    EXPECT_LE((v.position - centroid).head<2>().norm(), c.max_reach_m);
    EXPECT_GT(v.gain_m3, c.min_gain_m3);
    // The node nearest the centroid: none of the chain's is nearer.
    for (std::uint32_t i = 0; i <= 8; ++i) EXPECT_GE((Eigen::Vector2d(-8.0 + i, 0) - centroid.head<2>()).norm(), (v.position - centroid).head<2>().norm() - 1e-9);
  }
  // A wall across the street at x = 3 hides the frontier from every node.
  for (int y = 0; y < g.ny; ++y) g.labels[g.Index(g.CellOf({3.1, 0}).x(), y)] = CellLabel::kObstacle;
  const FrontierResult hidden = FindFrontiers(g, graph, c);
  EXPECT_TRUE(hidden.viewpoints.empty());
}

// Open ground explored west of x = 0 and seen only from afar east of it: with one circle of
// candidates a cluster's viewpoint stands at most shell_radius_m past the frontier; with three
// the best lies deeper in the unexplored ground (up to 3 shell_radius_m) and sees more of it.
TEST(Frontier, MoreShellRingsPutTheViewpointDeeperBeyondTheFrontier) {
  topo::TraversabilityGrid g;
  g.origin = {-10, -30};
  g.resolution_m = 0.2;
  g.nx = 200;
  g.ny = 300;
  g.labels.assign(static_cast<std::size_t>(g.nx * g.ny), CellLabel::kTraversable);
  g.ground_z.assign(g.labels.size(), 0.0f);
  std::vector<char> explored(g.labels.size(), kUnexplored);
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      if (g.Centre(x, y).x() < 0) explored[g.Index(x, y)] = kExplored;
    }
  }
  const topo::FusedGraph graph = Lattice(-9, 29, -29, 29);
  FrontierConfig c;
  const FrontierResult one = FindFrontiers(g, graph, c, &explored);
  c.shell_rings = 3;
  const FrontierResult three = FindFrontiers(g, graph, c, &explored);
  ASSERT_FALSE(one.viewpoints.empty());
  ASSERT_EQ(one.clusters.size(), three.clusters.size());
  ASSERT_EQ(one.viewpoints.size(), three.viewpoints.size());
  int deeper = 0;
  for (std::size_t k = 0; k < one.viewpoints.size(); ++k) {
    const Viewpoint &a = one.viewpoints[k], &b = three.viewpoints[k];
    ASSERT_EQ(a.cluster, b.cluster);
    const Eigen::Vector3d centroid = one.clusters[static_cast<std::size_t>(a.cluster)].centroid;
    EXPECT_LE((a.position - centroid).head<2>().norm(), c.shell_radius_m + c.max_projection_m);
    EXPECT_LE((b.position - centroid).head<2>().norm(), 3 * c.shell_radius_m + c.max_projection_m);
    EXPECT_GE(b.gain_m3, a.gain_m3);  // the first circle's candidates are among the three's
    // Away from the grid's ends (where rays leave it), the best candidate is on the third circle.
    if (std::abs(centroid.y()) < 15) {
      EXPECT_GT(b.position.x(), a.position.x() + c.shell_radius_m) << "cluster at y = " << centroid.y();
      EXPECT_GT(b.gain_m3, a.gain_m3);
      ++deeper;
    }
  }
  EXPECT_GE(deeper, 3);
}

TEST(Frontier, ViewpointsAreOnTheGraphAndShrinkAsTheYardIsCovered) {
  sim::World w;
  w.min = {-30, -30};
  w.max = {30, 30};
  w.terrain = sim::FlatTerrain(w.min, w.max, 0.0, 2.0);
  // A closed yard: four walls 24 m apart with a car inside.
  w.boxes.push_back({{0, 12, 1}, {24, 0.4, 2}, 0, sim::Material::kWall});
  w.boxes.push_back({{0, -12, 1}, {24, 0.4, 2}, 0, sim::Material::kWall});
  w.boxes.push_back({{12, 0, 1}, {0.4, 24, 2}, 0, sim::Material::kWall});
  w.boxes.push_back({{-12, 0, 1}, {0.4, 24, 2}, 0, sim::Material::kWall});
  w.boxes.push_back({{3, 5, 0.75}, {4, 2, 1.5}, 0, sim::Material::kCar});
  const sim::Scene scene(w);
  const auto lidar = *sim::LidarPreset("vlp16");
  topo::VoxelMap map;
  topo::SubgraphBuilder builder;
  topo::FusedGraph graph;
  std::vector<Eigen::Isometry3d> poses;
  const auto pose = [&](std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return poses.at(k); };
  const auto anchors = [&](const std::string&, std::uint32_t k) -> std::optional<Eigen::Isometry3d> { return poses.at(k); };
  std::vector<double> total_gain;
  std::vector<std::size_t> cells;
  const std::vector<Eigen::Vector2d> route = {{-9, -9}, {-9, -3}, {-9, 3}, {-9, 9}, {-3, 9}, {3, 9}, {9, 9}, {9, 3}, {9, -3}, {9, -9}, {3, -9}, {-3, -9}, {-3, -3}, {3, -3}, {3, 1}, {-3, 1}, {-3, 5}};
  for (std::size_t i = 0; i < route.size(); ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(route[i].x(), route[i].y(), 0.8);
    poses.push_back(T);
    map.Integrate(sim::CastScan(scene, lidar, T, -1, i + 1, true).xyz, T);
    map.AddFootprint({route[i].x(), route[i].y(), 0}, 0.5);
    const auto grid = topo::ComputeTraversability(map, {-16, -16}, {16, 16}, 0.0, {}, {route[i]});
    const auto delta = builder.Update(static_cast<std::uint32_t>(i), T, map, grid, pose);
    if (!delta.empty()) graph.Offer("a", delta, anchors, nullptr);
    for (const auto& v : delta.vertices) EXPECT_LT(std::abs((T * v.offset).z()), 0.1);  // on the flat ground: no phantom floor
    const FrontierResult f = FindFrontiers(grid, graph);
    double gain = 0;
    for (const auto& v : f.viewpoints) {
      ASSERT_TRUE(graph.Alive(v.node));
      EXPECT_EQ(v.position, graph.Position(v.node));
      EXPECT_EQ(grid.LabelAt(v.position.head<2>()), CellLabel::kTraversable) << "step " << i << " at " << v.position.transpose();
      EXPECT_GE(v.gain_m3, FrontierConfig{}.min_gain_m3);
      EXPECT_LT(std::abs(v.position.x()), 12.0);  // inside the yard
      EXPECT_LT(std::abs(v.position.y()), 12.0);
      gain += v.gain_m3;
    }
    total_gain.push_back(gain);
    cells.push_back(f.frontier_cells);
  }
  EXPECT_GT(total_gain[1], 20.0);
  EXPECT_GT(cells[1], 50u);
  // Covered: a small remainder of the first views' frontier.
  EXPECT_LT(cells.back(), cells[1] / 4) << cells[1] << " -> " << cells.back();
  EXPECT_LT(total_gain.back(), total_gain[1] / 4) << total_gain[1] << " -> " << total_gain.back();
}

}  // namespace
}  // namespace cairn::frontier
