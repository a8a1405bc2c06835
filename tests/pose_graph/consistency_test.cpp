#include "cairn/pose_graph/consistency.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "cairn/pose_graph/synthetic.hpp"

namespace cairn::pose_graph {
namespace {

SyntheticOptions Options(double false_fraction, std::uint64_t seed) {
  SyntheticOptions o;
  o.robots = 3;
  o.keyframes = 150;
  o.loops = 75;
  o.false_fraction = false_fraction;
  o.seed = seed;
  return o;
}

TEST(Consistency, KeepsTrueLoopsAndDropsFalseOnes) {
  for (std::uint64_t seed : {3u, 4u, 5u}) {
    const SyntheticGraph s = MakeSyntheticGraph(Options(0.3, seed));
    const ConsistencyResult r = ConsistentLoops(s.graph);
    for (std::size_t f : s.false_loops) {
      EXPECT_TRUE(std::binary_search(r.rejected.begin(), r.rejected.end(), f)) << "false loop " << f << " kept, seed " << seed;
    }
    const std::size_t true_loops = r.kept.size() + r.rejected.size() - s.false_loops.size();
    EXPECT_GE(r.kept.size(), true_loops * 95 / 100) << "seed " << seed;
    EXPECT_EQ(r.groups, 6u);  // 3 intra + 3 inter robot pairs
  }
}

TEST(Consistency, CleanGraphKeepsNearlyEverything) {
  const SyntheticGraph s = MakeSyntheticGraph(Options(0.0, 6));
  const ConsistencyResult r = ConsistentLoops(s.graph);
  EXPECT_LE(r.rejected.size(), r.kept.size() / 50);
}

// Two straight chains side by side (ids 0.. and 100..) joined by loops.
PoseGraph TwoChains() {
  PoseGraph g;
  for (NodeId base : {0u, 100u}) {
    for (NodeId i = 0; i < 10; ++i) {
      g.nodes[base + i] = geometry::MakePose({1.0 * i, base ? 5.0 : 0.0, 0}, Eigen::Quaterniond::Identity());
      if (i > 0) {
        Edge e;
        e.from = base + i - 1;
        e.to = base + i;
        e.T_from_to = geometry::MakePose({1, 0, 0}, Eigen::Quaterniond::Identity());
        e.information = geometry::Matrix6d::Identity() * 1e4;
        g.edges.push_back(e);
      }
    }
  }
  return g;
}

Edge Loop(NodeId a, NodeId b, double dx, double dy) {
  Edge e;
  e.from = a;
  e.to = b;
  e.T_from_to = geometry::MakePose({dx, dy, 0}, Eigen::Quaterniond::Identity());
  e.information = geometry::Matrix6d::Identity() * 1e4;
  e.kind = EdgeKind::kLoop;
  return e;
}

TEST(Consistency, LoneInterRobotLoopNeedsCorroboration) {
  PoseGraph g = TwoChains();
  g.edges.push_back(Loop(2, 102, 0, 5));
  EXPECT_EQ(ConsistentLoops(g).kept.size(), 0u);
  ConsistencyOptions trusting;
  trusting.min_clique = 1;
  EXPECT_EQ(ConsistentLoops(g, trusting).kept.size(), 1u);
  g.edges.push_back(Loop(5, 105, 0, 5));
  g.edges.push_back(Loop(7, 103, 0, 5));  // node 103 is 4 m behind node 7, not beside it
  const ConsistencyResult r = ConsistentLoops(g);
  EXPECT_EQ(r.kept, (std::vector<std::size_t>{18, 19}));
  EXPECT_EQ(r.rejected, (std::vector<std::size_t>{20}));
}

TEST(Consistency, IntraRobotLoopMustAgreeWithOdometry) {
  PoseGraph g = TwoChains();
  g.edges.push_back(Loop(0, 8, 8, 0));     // what the odometry says
  g.edges.push_back(Loop(1, 9, 3, 0.5));   // 5 m off
  const ConsistencyResult r = ConsistentLoops(g);
  EXPECT_EQ(r.kept, (std::vector<std::size_t>{18}));
  EXPECT_EQ(r.rejected, (std::vector<std::size_t>{19}));
}

}  // namespace
}  // namespace cairn::pose_graph
