#include "cairn/pose_graph/optimizer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cairn/geometry/trajectory.hpp"
#include "cairn/pose_graph/synthetic.hpp"
#include "support/se3_expect.hpp"

namespace cairn::pose_graph {
namespace {

// ATE [m] of `poses` against the truth, all robots' nodes as one trajectory, SE(3)-aligned.
double Ate(const std::map<NodeId, Eigen::Isometry3d>& poses, const std::map<NodeId, Eigen::Isometry3d>& truth) {
  geometry::Trajectory ref, est;
  double t = 0;
  for (const auto& [id, T] : truth) {
    ref.push_back({t, T});
    est.push_back({t, poses.at(id)});
    t += 1;
  }
  const auto r = geometry::AbsoluteTrajectoryError(ref, est);
  EXPECT_TRUE(r.ok());
  return r.ok() ? r->rmse : 1e9;
}

SyntheticOptions Team(int robots, double false_fraction = 0, std::uint64_t seed = 7) {
  SyntheticOptions o;
  o.robots = robots;
  o.keyframes = 150;
  o.loops = 25 * robots;
  o.false_fraction = false_fraction;
  o.seed = seed;
  return o;
}

TEST(Chordal, RecoversANoiseFreeGraphExactly) {
  SyntheticGraph s = MakeSyntheticGraph(Team(3));
  for (Edge& e : s.graph.edges) {
    if (e.kind != EdgeKind::kPrior) e.T_from_to = s.truth.at(e.from).inverse() * s.truth.at(e.to);
  }
  const auto init = ChordalInitialization(s.graph);
  for (const auto& [id, T] : s.truth) EXPECT_TRUE(testing::PoseNear(init.at(id), T, 1e-6, 1e-8)) << id;
}

TEST(Optimize, ReducesDriftAndHoldsThePrior) {
  const SyntheticGraph s = MakeSyntheticGraph(Team(3));
  const auto r = Optimize(s.graph);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(r->converged);
  EXPECT_LT(r->final_cost, r->initial_cost);
  EXPECT_LT(r->final_sesync, r->initial_sesync);
  const NodeId anchor = SyntheticNodeId(0, 0);
  EXPECT_TRUE(testing::PoseNear(r->poses.at(anchor), s.graph.nodes.at(anchor), 0, 0));
  // Robot 0's dead reckoning is in the map frame already: the loops cut its error by over half.
  std::map<NodeId, Eigen::Isometry3d> truth0, guess0, solved0;
  for (int k = 0; k < 150; ++k) {
    const NodeId id = SyntheticNodeId(0, k);
    truth0[id] = s.truth.at(id);
    guess0[id] = s.graph.nodes.at(id);
    solved0[id] = r->poses.at(id);
  }
  EXPECT_LT(Ate(solved0, truth0), 0.5 * Ate(guess0, truth0));
  EXPECT_LT(Ate(r->poses, s.truth), 0.6);  // all robots, in one frame
  EXPECT_EQ(r->solved_nodes, s.graph.nodes.size() - 1);
  // Starting from the dead-reckoned guess instead reaches the same answer on this easy graph.
  OptimizeOptions no_init;
  no_init.chordal_initialization = false;
  const auto plain = Optimize(s.graph, no_init);
  ASSERT_TRUE(plain.ok());
  EXPECT_GE(plain->final_cost, r->final_cost * (1 - 1e-6));
}

TEST(Optimize, RejectsInvalidGraphs) {
  SyntheticGraph s = MakeSyntheticGraph(Team(1));
  s.graph.edges[3].information(2, 2) = std::nan("");
  const auto r = Optimize(s.graph);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("edge 3"), std::string::npos);
  EXPECT_NE(r.error().find("information matrix is not finite"), std::string::npos);
}

// The bar: with 30% false loop closures the ATE stays within 10% of the clean result.
class Outliers : public ::testing::TestWithParam<OutlierRejection> {};

TEST_P(Outliers, AteWithinTenPercentOfCleanWithThirtyPercentFalseLoops) {
  for (std::uint64_t seed : {7u, 8u, 9u}) {
    const SyntheticGraph clean = MakeSyntheticGraph(Team(3, 0.0, seed));
    const SyntheticGraph dirty = MakeSyntheticGraph(Team(3, 0.3, seed));
    ASSERT_GT(dirty.false_loops.size(), 20u);
    const auto base = Optimize(clean.graph);
    ASSERT_TRUE(base.ok());
    const double ate_clean = Ate(base->poses, clean.truth);

    OptimizeOptions gnc;
    gnc.outliers = GetParam();  // "gnc": the robust options under test
    const auto robust = Optimize(dirty.graph, gnc);
    ASSERT_TRUE(robust.ok());
    const double ate_robust = Ate(robust->poses, dirty.truth);
    EXPECT_LE(ate_robust, 1.10 * ate_clean) << "seed " << seed << ": clean " << ate_clean << " m, robust " << ate_robust << " m";
    std::size_t caught = 0;
    for (std::size_t i : dirty.false_loops) caught += std::count(robust->rejected.begin(), robust->rejected.end(), i);
    EXPECT_EQ(caught, dirty.false_loops.size()) << "seed " << seed;
    EXPECT_LE(robust->rejected.size(), caught + 3) << "true loops rejected, seed " << seed;

    // Plain least squares is dragged off by the same false loops (the test can fail).
    const auto naive = Optimize(dirty.graph);
    ASSERT_TRUE(naive.ok());
    EXPECT_GT(Ate(naive->poses, dirty.truth), 3 * ate_clean) << "seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(Rejection, Outliers, ::testing::Values(OutlierRejection::kPcm, OutlierRejection::kGnc, OutlierRejection::kPcmGnc),
                         [](const auto& p) {
                           return std::string(p.param == OutlierRejection::kPcm ? "Pcm" : p.param == OutlierRejection::kGnc ? "Gnc" : "PcmGnc");
                         });

TEST(Optimize, SeSyncObjectiveRefinementNeverIncreasesIt) {
  const SyntheticGraph s = MakeSyntheticGraph(Team(2));
  const auto info = Optimize(s.graph);
  OptimizeOptions o;
  o.objective = Objective::kSeSync;
  const auto sesync = Optimize(s.graph, o);
  ASSERT_TRUE(info.ok() && sesync.ok());
  EXPECT_LE(sesync->final_sesync, info->final_sesync * (1 + 1e-9));
}

// Feeds a team's graph as it would arrive (keyframes of all robots interleaved, loops when both
// ends exist), optimizing every few additions; the end state matches the one-shot solution.
TEST(Incremental, GrowingGraphEndsAtTheOneShotSolution) {
  const SyntheticGraph s = MakeSyntheticGraph(Team(3));
  IncrementalOptimizer inc;
  std::map<NodeId, std::vector<const Edge*>> by_later_node;
  for (const Edge& e : s.graph.edges) by_later_node[std::max(e.from, e.to) & 0xffffffffu].push_back(&e);
  std::map<NodeId, bool> have;
  std::vector<const Edge*> pending;
  for (const Edge& e : s.graph.edges) pending.push_back(&e);
  int since = 0;
  for (int k = 0; k < 150; ++k) {
    for (int r = 0; r < 3; ++r) {
      const NodeId id = SyntheticNodeId(r, k);
      // The guess a mapping service makes: the last estimate composed with the odometry step.
      Eigen::Isometry3d guess = s.graph.nodes.at(id);
      if (k > 0) {
        const NodeId prev = SyntheticNodeId(r, k - 1);
        guess = inc.graph().nodes.at(prev) * (s.graph.nodes.at(prev).inverse() * s.graph.nodes.at(id));
      }
      ASSERT_TRUE(inc.AddNode(id, guess).ok());
      have[id] = true;
    }
    for (auto it = pending.begin(); it != pending.end();) {
      if (have.count((*it)->from) && have.count((*it)->to)) {
        ASSERT_TRUE(inc.AddEdge(**it).ok());
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
    if (++since == 10) {
      const OptimizeResult step = inc.Optimize();
      EXPECT_LE(step.final_cost, step.initial_cost * (1 + 1e-9));
      since = 0;
    }
  }
  ASSERT_TRUE(pending.empty());
  inc.Optimize();
  const auto one_shot = Optimize(s.graph);
  ASSERT_TRUE(one_shot.ok());
  double worst = 0;
  for (const auto& [id, T] : one_shot->poses) worst = std::max(worst, (T.translation() - inc.graph().nodes.at(id).translation()).norm());
  EXPECT_LT(worst, 1e-3);
}

// The mappers' case: a team graph solved to convergence, then one more loop closure and a
// warm-started solve. Levenberg-Marquardt starting at Ceres' default radius (1e4) damps the
// chains' bending modes and needs many iterations, tripling its radius each time; started large it
// is Gauss-Newton from the first step and reaches the same minimum in a few.
TEST(Incremental, ANewLoopOnAWarmTeamGraphConvergesInAFewIterations) {
  SyntheticOptions o = Team(3);
  o.keyframes = 400;
  const SyntheticGraph s = MakeSyntheticGraph(o);
  std::size_t last_loop = s.graph.edges.size();
  for (std::size_t i = 0; i < s.graph.edges.size(); ++i) {
    if (s.graph.edges[i].kind == EdgeKind::kLoop) last_loop = i;
  }
  ASSERT_LT(last_loop, s.graph.edges.size());
  auto solve_with = [&](double radius, double tolerance) {
    OptimizeOptions options;
    options.initial_trust_region_radius = radius;
    options.function_tolerance = tolerance;
    IncrementalOptimizer inc(options);
    for (const auto& [id, T] : s.graph.nodes) EXPECT_TRUE(inc.AddNode(id, T).ok());
    for (std::size_t i = 0; i < s.graph.edges.size(); ++i) {
      if (i != last_loop) EXPECT_TRUE(inc.AddEdge(s.graph.edges[i]).ok());
    }
    EXPECT_TRUE(inc.Optimize().converged);
    EXPECT_TRUE(inc.AddEdge(s.graph.edges[last_loop]).ok());
    OptimizeResult r = inc.Optimize();
    r.poses = inc.graph().nodes;
    return r;
  };
  const double tolerance = OptimizeOptions{}.function_tolerance;
  const OptimizeResult ours = solve_with(OptimizeOptions{}.initial_trust_region_radius, tolerance);
  const OptimizeResult ceres_default = solve_with(1e4, tolerance);
  const OptimizeResult reference = solve_with(1e4, 1e-15);  // run to the end
  auto worst_off = [&](const OptimizeResult& r) {
    double worst = 0;
    for (const auto& [id, T] : r.poses) worst = std::max(worst, (T.translation() - reference.poses.at(id).translation()).norm());
    return worst;
  };
  std::printf("iterations after one loop: %d (radius %g), %d (radius 1e4), %d (to the end); farthest pose off the end %.2g m, %.2g m\n",
              ours.iterations, OptimizeOptions{}.initial_trust_region_radius, ceres_default.iterations, reference.iterations,
              worst_off(ours), worst_off(ceres_default));
  EXPECT_TRUE(ours.converged);
  EXPECT_LE(ours.iterations, 3);
  EXPECT_GT(ceres_default.iterations, ours.iterations);
  EXPECT_LE(ours.final_cost, ceres_default.final_cost);
  EXPECT_LT(worst_off(ours), 1e-4);
}

TEST(Incremental, ResolvesOnlyTouchedComponentsAndAlignsOnMerge) {
  IncrementalOptimizer inc;
  auto step = geometry::MakePose({1, 0, 0}, Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ())));
  // Two robots' chains, each in its own frame: ids 0..4 and 100..104.
  for (NodeId base : {0u, 100u}) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (NodeId i = 0; i < 5; ++i) {
      ASSERT_TRUE(inc.AddNode(base + i, T).ok());
      if (i > 0) {
        Edge e;
        e.from = base + i - 1;
        e.to = base + i;
        e.T_from_to = step;
        ASSERT_TRUE(inc.AddEdge(e).ok());
      }
      T = T * step;
    }
  }
  Edge prior;
  prior.from = prior.to = 100;
  prior.kind = EdgeKind::kPrior;
  ASSERT_TRUE(inc.AddEdge(prior).ok());
  EXPECT_EQ(inc.Optimize().solved_nodes, 4u + 4u);
  EXPECT_EQ(inc.Optimize().solved_nodes, 0u);  // nothing changed

  Edge e;
  e.from = 3;
  e.to = 4;
  e.T_from_to = step;
  e.kind = EdgeKind::kLoop;  // a second constraint inside robot 0's chain only
  ASSERT_TRUE(inc.AddEdge(e).ok());
  EXPECT_EQ(inc.Optimize().solved_nodes, 4u);

  // An inter-robot loop: robot 0 (no prior) is carried onto robot 1's frame (the anchored one).
  const Eigen::Isometry3d T_2_102 = geometry::MakePose({0, 5, 0}, Eigen::Quaterniond::Identity());
  Edge loop;
  loop.from = 2;
  loop.to = 102;
  loop.T_from_to = T_2_102;
  loop.kind = EdgeKind::kLoop;
  const Eigen::Isometry3d before_102 = inc.graph().nodes.at(102);
  ASSERT_TRUE(inc.AddEdge(loop).ok());
  EXPECT_TRUE(testing::PoseNear(inc.graph().nodes.at(102), before_102, 0, 0));
  EXPECT_TRUE(testing::PoseNear(inc.graph().nodes.at(2) * T_2_102, inc.graph().nodes.at(102), 1e-12, 1e-12));
  const OptimizeResult merged = inc.Optimize();
  EXPECT_LT(merged.initial_cost, 1e-12);  // the warm start already satisfies every edge
  EXPECT_EQ(merged.solved_nodes, 9u);     // one component, node 100 fixed
  EXPECT_TRUE(testing::PoseNear(inc.graph().nodes.at(100), Eigen::Isometry3d::Identity(), 0, 0));
}

// A robot drives a level square twice (40 keyframes); one loop closure comes with 1 degree of tilt
// in its rotation, as a registration over ground seen at a grazing angle may give it. The
// odometry's roll and pitch are true (its frame is level) but only between keyframes: the loop
// tilts the chain it closes. Gravity edges on every keyframe hold each one level.
TEST(Gravity, ATiltedLoopTiltsTheChainUnlessGravityHoldsEachKeyframe) {
  const Eigen::Isometry3d step = geometry::MakePose({2, 0, 0}, Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 5, Eigen::Vector3d::UnitZ())));
  PoseGraph g;
  std::vector<Eigen::Isometry3d> truth;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (NodeId i = 0; i < 40; ++i, T = T * step) truth.push_back(T);
  geometry::Vector6d sigma;
  sigma << 0.05, 0.05, 0.05, 0.002, 0.002, 0.01;
  const geometry::Matrix6d odometry = sigma.cwiseAbs2().cwiseInverse().asDiagonal();
  for (NodeId i = 0; i < 40; ++i) {
    g.nodes[i] = truth[i];
    if (i > 0) g.edges.push_back({i - 1, i, step, odometry, EdgeKind::kOdometry});
  }
  g.edges.push_back({0, 0, Eigen::Isometry3d::Identity(), geometry::Matrix6d::Identity() * 1e6, EdgeKind::kPrior});
  Eigen::Isometry3d tilted = truth[5].inverse() * truth[25];
  tilted.linear() = tilted.linear() * Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  g.edges.push_back({5, 25, tilted, geometry::Matrix6d::Identity() * 1e5, EdgeKind::kLoop});
  const auto worst_tilt = [&](const std::map<NodeId, Eigen::Isometry3d>& poses) {
    double worst = 0;
    const Edge level{0, 0, Eigen::Isometry3d::Identity(), geometry::Matrix6d::Identity(), EdgeKind::kGravity};
    for (const auto& [id, P] : poses) worst = std::max(worst, GravityError(level, P));
    return worst * 180 / M_PI;
  };
  const auto without = Optimize(g);
  ASSERT_TRUE(without.ok()) << without.error();
  EXPECT_GT(worst_tilt(without->poses), 0.4);

  for (NodeId i = 0; i < 40; ++i) {
    // The node's attitude as a level odometry has it, with a yaw the edge must not care about.
    Eigen::Isometry3d attitude = Eigen::Isometry3d::Identity();
    attitude.linear() = Eigen::AngleAxisd(0.3 * static_cast<double>(i), Eigen::Vector3d::UnitZ()).toRotationMatrix() * truth[i].linear();
    geometry::Matrix6d w = geometry::Matrix6d::Identity();
    w(3, 3) = 1.0 / (0.002 * 0.002);
    g.edges.push_back({i, i, attitude, w, EdgeKind::kGravity});
  }
  ASSERT_TRUE(Validate(g).ok());
  const auto with = Optimize(g);
  ASSERT_TRUE(with.ok()) << with.error();
  EXPECT_LT(worst_tilt(with->poses), 0.2);
  EXPECT_GT(worst_tilt(without->poses), 3 * worst_tilt(with->poses)) << worst_tilt(without->poses);
  // The gravity edges leave the positions where the loop and the odometry put them.
  double moved = 0;
  for (NodeId i = 0; i < 40; ++i) moved = std::max(moved, (with->poses.at(i).translation() - without->poses.at(i).translation()).norm());
  EXPECT_LT(moved, 0.15);
  // The same end when the graph grows.
  IncrementalOptimizer inc;
  for (const auto& [id, P] : g.nodes) ASSERT_TRUE(inc.AddNode(id, P).ok());
  for (const Edge& e : g.edges) ASSERT_TRUE(inc.AddEdge(e).ok());
  inc.Optimize();
  EXPECT_LT(worst_tilt(inc.graph().nodes), 0.2);
}

TEST(Gravity, AnEdgeSeesTheTiltAndNeitherTheYawNorThePosition) {
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.01, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix();
  Edge e{3, 3, Eigen::Isometry3d::Identity(), geometry::Matrix6d::Identity(), EdgeKind::kGravity};
  e.T_from_to.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitZ()).toRotationMatrix() * tilt;
  Eigen::Isometry3d node = geometry::MakePose({5, -3, 1}, Eigen::Quaterniond(Eigen::AngleAxisd(-1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix() * tilt));
  EXPECT_NEAR(GravityError(e, node), 0, 1e-12);
  node.linear() = node.linear() * Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_NEAR(GravityError(e, node), 0.02, 1e-6);
  EXPECT_EQ(CheckEdge(e), "");
  e.to = 4;
  EXPECT_EQ(CheckEdge(e), "a gravity edge names one node (from == to)");
  // A gravity edge joins no nodes: two nodes with one each stay two components.
  PoseGraph g;
  g.nodes[1] = g.nodes[2] = Eigen::Isometry3d::Identity();
  g.edges.push_back({1, 1, Eigen::Isometry3d::Identity(), geometry::Matrix6d::Identity(), EdgeKind::kGravity});
  g.edges.push_back({2, 2, Eigen::Isometry3d::Identity(), geometry::Matrix6d::Identity(), EdgeKind::kGravity});
  EXPECT_EQ(g.Components().size(), 2u);
}

TEST(Incremental, BadInputIsRefusedAndChangesNothing) {
  IncrementalOptimizer inc;
  ASSERT_TRUE(inc.AddNode(1, Eigen::Isometry3d::Identity()).ok());
  EXPECT_EQ(inc.AddNode(1, Eigen::Isometry3d::Identity()).error(), "node 1 already exists");
  Eigen::Isometry3d nan = Eigen::Isometry3d::Identity();
  nan.translation().z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(inc.AddNode(2, nan).error(), "node 2: pose is not finite");
  Edge e;
  e.from = 1;
  e.to = 9;
  EXPECT_EQ(inc.AddEdge(e).error(), "edge 1-9: unknown node 9");
  ASSERT_TRUE(inc.AddNode(2, Eigen::Isometry3d::Identity()).ok());
  e.to = 2;
  e.information = geometry::Matrix6d::Zero();
  EXPECT_EQ(inc.AddEdge(e).error(), "edge 1-2: information matrix is not positive definite");
  EXPECT_EQ(inc.graph().edges.size(), 0u);
  EXPECT_EQ(inc.graph().nodes.size(), 2u);
  EXPECT_EQ(inc.Optimize().solved_nodes, 0u);
}

}  // namespace
}  // namespace cairn::pose_graph
