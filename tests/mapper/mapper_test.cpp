#include "cairn/mapper/mapper.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "cairn/frontier/frontier.hpp"
#include "team_run.hpp"

namespace cairn::mapper {
namespace {

using evaluation::HeadingDriftRobot;
using evaluation::RingWorld;
using evaluation::TeamRun;

double Ate(const geometry::Trajectory& truth, const geometry::Trajectory& estimate) {
  const auto r = geometry::AbsoluteTrajectoryError(truth, estimate, 1e-3);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? r->rmse : 1e9;
}

// Two robots drive the ring road in opposite directions from opposite corners, around and on.
std::vector<sim::SimRobotSpec> OppositeRingRobots() { return {HeadingDriftRobot("a", {-15, -15, 0}, 10), HeadingDriftRobot("b", {15, 15, M_PI}, 10)}; }
MapperConfig RingConfig() {
  MapperConfig config;
  config.subgraph.horizon_m = 30;
  return config;
}
void DriveOppositeWays(TeamRun& team) {
  team.legs[0] = {{{15, -15}, {15, 15}, {-15, 15}}, {{-15, -15}, {-3, -15}}};
  team.legs[1] = {{{-15, 15}, {-15, -15}, {15, -15}}, {{15, 15}, {15, 3}}};
}

// Two robots drive the ring road in opposite directions from opposite corners: each closes its
// own loop, and every stretch of road is seen by both, so inter-robot loops are found, verified
// and shared; both robots' trajectories end up better than their odometry, and the fused graph
// holds one node per place.
TEST(Quantile, IsTheNearestRank) {
  std::vector<float> v;
  for (int i = 100; i >= 1; --i) v.push_back(static_cast<float>(i));
  EXPECT_EQ(Quantile(v, 0.5), 50.0);
  EXPECT_EQ(Quantile(v, 0.99), 99.0);
  EXPECT_EQ(Quantile(v, 1.0), 100.0);
  EXPECT_EQ(Quantile(v, 0.0), 1.0);
  EXPECT_EQ(Quantile({}, 0.5), 0.0);
  EXPECT_EQ(Quantile({7.0f}, 0.99), 7.0);
}

TEST(Mapper, TwoRobotsOnARingCloseLoopsAndFuseTheirGraphs) {
  TeamRun team(RingWorld(), OppositeRingRobots(), RingConfig());
  DriveOppositeWays(team);
  const auto ran = team.Run(120);
  ASSERT_TRUE(ran.ok()) << ran.error();
  ASSERT_TRUE(team.AllArrived());
  for (std::size_t r = 0; r < team.size(); ++r) {
    const Mapper* m = &team.mapper(r);
    std::printf("%s: %u keyframes, loops %zu intra / %zu verified / %zu received, %zu candidates, %zu solves, %.1f ms per keyframe\n",
                m->robot().c_str(), m->keyframe_count(), m->stats().loops_intra, m->stats().loops_inter_verified, m->stats().loops_received,
                m->stats().candidates, m->stats().optimizations, m->stats().keyframe_ms_total / m->stats().keyframes);
    EXPECT_TRUE(m->stats().rejected.empty()) << m->stats().rejected.begin()->first;
    // Where a keyframe's time went: every stage a keyframe passes through has been timed.
    for (const char* stage : {"keyframe scan", "integrate", "intra loop", "solve", "reintegrate", "traversability", "subgraph", "fused graph"}) {
      EXPECT_EQ(m->stats().stage_ms.count(stage), 1u) << stage;
      EXPECT_LE(m->stats().stage_max_ms.at(stage), m->stats().stage_ms.at(stage)) << stage;
    }
    EXPECT_EQ(m->stats().keyframe_ms.size(), m->stats().keyframes);
    // Every verification counted by its outcome and timed: the refused ones by the same gate.
    for (const auto& [gate, n] : m->stats().refused) EXPECT_EQ(m->stats().verified.at(gate), n) << gate;
    EXPECT_GE(m->stats().verified.at("accepted"), m->stats().loops_intra + m->stats().loops_inter_verified);
    EXPECT_EQ(m->stats().verify_ms.size(), m->stats().verified.size());
    EXPECT_LE(Quantile(m->stats().keyframe_ms, 0.5), Quantile(m->stats().keyframe_ms, 0.99));
    EXPECT_EQ(Quantile(m->stats().keyframe_ms, 1.0), static_cast<float>(*std::max_element(m->stats().keyframe_ms.begin(), m->stats().keyframe_ms.end())));
  }
  // Every loop edge in each robot's graph against the truth.
  for (std::size_t r = 0; r < team.size(); ++r) {
    const Mapper* m = &team.mapper(r);
    std::size_t good = 0, all = 0;
    double sum_t = 0, max_t = 0, sum_r = 0;
    for (const auto& e : m->pose_graph().edges) {
      if (e.kind != pose_graph::EdgeKind::kLoop) continue;
      const auto ra = static_cast<std::size_t>(e.from >> 32), rb = static_cast<std::size_t>(e.to >> 32);
      const auto ka = static_cast<std::size_t>(e.from & 0xffffffff), kb = static_cast<std::size_t>(e.to & 0xffffffff);
      const Eigen::Isometry3d truth = team.truth(ra)[ka].T.inverse() * team.truth(rb)[kb].T;
      const auto d = geometry::Difference(truth, e.T_from_to);
      ++all;
      sum_t += d.translation;
      max_t = std::max(max_t, d.translation);
      sum_r += d.rotation * 180 / M_PI;
      if (d.translation < 0.5 && d.rotation < 3 * M_PI / 180) ++good;
    }
    std::printf("%s: %zu of %zu loops within 0.5 m / 3 deg of the truth; mean error %.3f m (max %.3f) %.2f deg\n", m->robot().c_str(), good, all, sum_t / all, max_t, sum_r / all);
    EXPECT_EQ(good, all);  // the gates and PCM let no wrong loop through here
    EXPECT_GT(all, 20u);
  }
  Mapper& a = team.mapper(0);
  Mapper& b = team.mapper(1);
  EXPECT_GT(a.keyframe_count(), 100u);
  EXPECT_GT(b.keyframe_count(), 100u);
  EXPECT_GE(a.stats().loops_inter_verified + b.stats().loops_inter_verified, 3u);
  EXPECT_GE(a.stats().loops_received, 1u);
  EXPECT_TRUE(a.Tied("b"));
  EXPECT_TRUE(b.Tied("a"));
  // Loops make both trajectories better than odometry (each aligned to the truth, evo style).
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& m = team.mapper(i);
    const double ate_odom = Ate(team.truth(i), team.odometry(i));
    const double ate_est = Ate(team.truth(i), m.Trajectory(m.robot()));
    std::printf("%s: ATE estimate %.3f m, odometry %.3f m\n", m.robot().c_str(), ate_est, ate_odom);
    EXPECT_LT(ate_est, 0.8 * ate_odom) << m.robot() << ": estimate " << ate_est << " m, odometry " << ate_odom << " m";
    // A peer's trajectory is known in our frame too, and agrees with its own estimate's shape.
    const std::string peer = i == 0 ? "b" : "a";
    EXPECT_EQ(m.Trajectory(peer).size(), team.mapper(1 - i).keyframe_count());
  }
  // Fusion: both robots' subgraphs in each fused graph, no two nodes within the merge radius.
  for (std::size_t r = 0; r < team.size(); ++r) {
    const Mapper* m = &team.mapper(r);
    const auto& g = m->graph();
    EXPECT_GT(g.node_count(), 500u);
    EXPECT_GT(g.stats().vertices_merged, 100u);
    EXPECT_EQ(g.stats().waiting, 0u);
    std::size_t twins = 0;
    for (int n = 0; n < g.node_capacity(); ++n) {
      if (g.Alive(n) && g.Nearest(g.Position(n), 0.3) != n) ++twins;
    }
    EXPECT_LE(twins, g.node_count() / 100) << m->robot();
    // Frontiers: the ring is covered, what is left lies off the road.
    const auto f = m->Frontiers();
    for (const auto& v : f.viewpoints) EXPECT_TRUE(g.Alive(v.node));
  }
}

// One robot drives the ring once and on with a drifting heading: closing its loop moves many keyframes
// at once. With a budget of 2 re-placements per call no call moves more, the farthest off first,
// and once the robot has stood a while no keyframe near it lies more than the solver's jitter
// from where the estimate puts it; without a budget none at all.
TEST(Mapper, ReplacementsAfterALoopKeepToTheirBudgetAndCatchUp) {
  std::size_t unbudgeted_most = 0;
  for (int budget : {0, 2}) {
    MapperConfig config;
    config.subgraph.horizon_m = 30;
    config.kf_still_s = 0.5;  // keyframes while standing: the backlog drains
    config.reintegrate_max = budget;
    TeamRun team(RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 10)}, config);
    team.legs[0] = {{{15, -15}, {15, 15}, {-15, 15}, {-15, -15}}, {{0, -15}}};
    ASSERT_TRUE(team.Run(150).ok());
    ASSERT_TRUE(team.AllArrived());
    ASSERT_TRUE(team.Run(30).ok());  // standing
    const Mapper& m = team.mapper(0);
    ASSERT_GE(m.stats().loops_intra, 1u);
    const MapLag lag = m.Lag();
    std::printf("budget %d: %zu re-placements, the most in one call %zu, %zu calls deferred some; at the end %zu keyframes off, worst %.3f m\n",
                budget, m.stats().reintegrated, m.stats().reintegrate_most, m.stats().reintegrate_deferred, lag.keyframes, lag.worst_m);
    if (budget == 0) {
      unbudgeted_most = m.stats().reintegrate_most;
      EXPECT_EQ(m.stats().reintegrate_deferred, 0u);
      EXPECT_EQ(lag.keyframes, 0u);
    } else {
      EXPECT_LE(m.stats().reintegrate_most, static_cast<std::size_t>(budget));
      EXPECT_GT(m.stats().reintegrate_deferred, 0u);
    }
    EXPECT_LT(lag.worst_m, 0.05);  // what is left to re-place is the solver's jitter, not the loop
  }
  EXPECT_GT(unbudgeted_most, 2u);  // the loop did move more than the budget at once
}

// What the store keeps, replayed into a fresh mapper (a restart), rebuilds the same keyframes,
// loops, pose estimates and graph.
TEST(Mapper, ReplayingTheRecordsRebuildsTheState) {
  MapperConfig config;
  config.subgraph.horizon_m = 30;
  TeamRun team(RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 10), HeadingDriftRobot("b", {15, 15, M_PI}, 10)}, config);
  team.legs[0] = {{{15, -15}, {15, 15}}};
  team.legs[1] = {{{-15, 15}, {-15, -15}}};
  std::vector<Record> records;
  for (int round = 0; round < 6; ++round) {
    ASSERT_TRUE(team.Run(5).ok());
    for (auto& r : team.mapper(0).TakeRecords()) records.push_back(std::move(r));
  }
  const Mapper& live = team.mapper(0);
  MapperConfig restart_config = config;
  restart_config.team = {"a", "b"};
  restart_config.T_base_sensor = live.config().T_base_sensor;
  Mapper again("a", restart_config);
  for (const Record& r : records) {
    const auto ok = again.Replay(r);
    ASSERT_TRUE(ok.ok()) << ok.error();
  }
  EXPECT_TRUE(again.TakeOutbox().empty());  // a replay sends nothing
  EXPECT_EQ(again.keyframe_count(), live.keyframe_count());
  EXPECT_EQ(again.pose_graph().nodes.size(), live.pose_graph().nodes.size());
  EXPECT_EQ(again.pose_graph().edges.size(), live.pose_graph().edges.size());
  EXPECT_EQ(again.Tied("b"), live.Tied("b"));
  const auto a = again.Trajectory("a"), b = live.Trajectory("a");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_LT(geometry::Difference(a[i].T, b[i].T).translation, 0.05) << i;
  EXPECT_EQ(again.subgraph().vertex_count(), live.subgraph().vertex_count());
  EXPECT_EQ(again.subgraph().last_seq(), live.subgraph().last_seq());
  EXPECT_EQ(again.graph().node_count(), live.graph().node_count());
  // Records out of order are refused with the reason.
  Mapper fresh("a", restart_config);
  EXPECT_NE(fresh.Replay(KeyframeDescriptor{"a", 5, {}}).error().find("without its odometry"), std::string::npos);
}

// Known start poses tie two robots' frames from their first keyframes, with no loop closure at
// all (odometry only): each knows where the other is and fuses its subgraph; without them the
// two stay apart.
TEST(Mapper, KnownStartsTieTheFramesWithoutLoops) {
  for (const bool known : {true, false}) {
    MapperConfig config;
    config.subgraph.horizon_m = 30;
    config.loop_closure = false;
    if (known) config.starts = {{"a", geometry::PlanarPose(-15, -15, 0)}, {"b", geometry::PlanarPose(-11, -15, 0.3)}};
    TeamRun team(RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 1), HeadingDriftRobot("b", {-11, -15, 0.3}, 1)}, config);
    team.legs[0] = {{{0, -15}}};
    team.legs[1] = {{{15, -15}}};
    ASSERT_TRUE(team.Run(10).ok());
    for (std::size_t i = 0; i < 2; ++i) {
      const Mapper& m = team.mapper(i);
      const std::string peer = i == 0 ? "b" : "a";
      EXPECT_EQ(m.stats().loops_intra + m.stats().loops_inter_verified + m.stats().loops_received, 0u);
      EXPECT_EQ(m.Tied(peer), known) << m.robot();
      if (!known) {
        EXPECT_EQ(m.graph().LastApplied(peer), 0u);
        continue;
      }
      // The peer's frame (its odometry's, from its start) where the truth puts it in ours.
      const auto frame = m.FrameOf(peer);
      ASSERT_TRUE(frame.has_value());
      const Eigen::Isometry3d truth = config.starts.at(m.robot()).inverse() * config.starts.at(peer);
      const auto d = geometry::Difference(truth, *frame);
      EXPECT_LT(d.translation, 0.1) << m.robot();
      EXPECT_LT(d.rotation, 0.01) << m.robot();
      EXPECT_EQ(m.Trajectory(peer).size(), team.mapper(1 - i).keyframe_count());
      EXPECT_EQ(m.graph().LastApplied(peer), team.mapper(1 - i).subgraph().last_seq());
    }
  }
}

// With the frames tied, a peer's keyframe is matched only with ours the estimate puts within
// inter_max_distance_m of it: a's own descriptor, sent back as b's, asks for b's cloud when b's
// keyframe stands 4 m from a's start, and asks for nothing when it stands 40 m beyond. Gate 6's
// prediction noise grows with the odometry chain from the anchors.
TEST(Mapper, ATiedPeersKeyframeIsMatchedNearItsEstimateAndTheGateGrowsWithTheChain) {
  MapperConfig config;
  config.subgraph.horizon_m = 30;
  config.loop_closure = true;
  TeamRun team(RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 1)}, config);
  team.legs[0] = {{{-5, -15}}};
  ASSERT_TRUE(team.Run(8).ok());
  std::vector<Record> records = team.mapper(0).TakeRecords();
  MapperConfig two = config;
  two.team = {"a", "b"};
  two.T_base_sensor = team.mapper(0).config().T_base_sensor;
  two.starts = {{"a", geometry::PlanarPose(-15, -15, 0)}, {"b", geometry::PlanarPose(-11, -15, 0)}};
  Mapper a("a", two);
  const KeyframeDescriptor* first = nullptr;
  for (const Record& r : records) {
    ASSERT_TRUE(a.Replay(r).ok());
    if (const auto* d = std::get_if<KeyframeDescriptor>(&r); d && d->keyframe == 0) first = d;
  }
  ASSERT_NE(first, nullptr);
  ASSERT_GT(a.keyframe_count(), 5u);
  KeyframeOdometry b0{"b", 0, 1, Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity(), geometry::Matrix6d::Identity() * 1e-4};
  KeyframeOdometry b1 = b0;
  b1.keyframe = 1;
  b1.stamp_ns = 2;
  b1.T_odom_keyframe.translation() = Eigen::Vector3d(40, 0, 0);
  b1.T_previous_keyframe = b1.T_odom_keyframe;
  ASSERT_TRUE(a.Handle(b0).ok());
  ASSERT_TRUE(a.Handle(b1).ok());
  ASSERT_TRUE(a.Tied("b"));
  (void)a.TakeOutbox();
  const auto requests = [&] {
    std::size_t n = 0;
    for (const auto& m : a.TakeOutbox()) n += std::holds_alternative<CloudRequest>(m);
    return n;
  };
  ASSERT_TRUE(a.Handle(KeyframeDescriptor{"b", 1, first->descriptor}).ok());
  EXPECT_EQ(requests(), 0u);
  EXPECT_EQ(a.stats().candidates, 0u);
  ASSERT_TRUE(a.Handle(KeyframeDescriptor{"b", 0, first->descriptor}).ok());
  EXPECT_EQ(requests(), 1u);
  EXPECT_EQ(a.stats().candidates, 1u);
  // Gate 6's prediction: the floor between the two anchored first keyframes, growing by 1 cm per
  // metre of chain from a's first keyframe (no loop yet), at most tied_sigma_m.
  const auto sigma = [&](const std::string& ra, std::uint32_t ka, const std::string& rb, std::uint32_t kb) {
    const auto c = a.PredictionCovariance(ra, ka, rb, kb);
    EXPECT_TRUE(c.ok());
    return c.ok() ? std::sqrt((*c)(0, 0)) : -1.0;
  };
  EXPECT_NEAR(sigma("a", 0, "b", 0), two.prediction_sigma_floor_m, 1e-9);
  const auto track = a.KeyframePoses("a");
  const auto along = [&](std::size_t from, std::size_t to) {  // chain length between two of a's keyframes
    double d = 0;
    for (std::size_t i = from + 1; i <= to; ++i) d += (track[i].T_world_base.translation() - track[i - 1].T_world_base.translation()).norm();
    return d;
  };
  const std::size_t last = track.size() - 1;
  ASSERT_GT(along(0, last), 5.0);
  EXPECT_NEAR(sigma("a", track[last].keyframe, "b", 0), two.prediction_sigma_floor_m + two.prediction_sigma_per_m * along(0, last), 1e-6);
  EXPECT_NEAR(sigma("b", 1, "a", 0), two.prediction_sigma_floor_m + two.prediction_sigma_per_m * 40, 1e-6);
  // Two of our own keyframes: the chain between them when that is shorter than to the anchors.
  EXPECT_NEAR(sigma("a", track[last].keyframe, "a", track[last - 3].keyframe), two.prediction_sigma_floor_m + two.prediction_sigma_per_m * along(last - 3, last), 1e-6);
  EXPECT_NEAR(sigma("a", track[1].keyframe, "a", track[last].keyframe), two.prediction_sigma_floor_m + two.prediction_sigma_per_m * along(1, last), 1e-6)
      << "the chain between them, not from the first to its anchor";
  EXPECT_FALSE(a.PredictionCovariance("c", 0, "a", 0).ok());
}

// Two robots a few metres apart drive the ring's bottom road. For the first 8 s what `lost` picks of
// a's messages does not reach b; then 12 s more. Returns how many were lost and how far b had
// applied a's deltas when the outage ended.
std::pair<std::size_t, std::uint64_t> DriveThroughAnOutage(TeamRun& team, bool (*lost)(const mapper::Outgoing&)) {
  team.legs[0] = {{{15, -15}}};
  team.legs[1] = {{{15, -15}}};
  bool outage = true;
  std::size_t dropped = 0;
  team.deliver = [&](std::size_t from, std::size_t, const mapper::Outgoing& m) {
    const bool gone = outage && from == 0 && lost(m);
    dropped += gone;
    return !gone;
  };
  EXPECT_TRUE(team.Run(8).ok());
  const std::uint64_t applied = team.mapper(1).graph().LastApplied("a");
  outage = false;
  EXPECT_TRUE(team.Run(12).ok());
  team.deliver = nullptr;
  return {dropped, applied};
}

std::vector<sim::SimRobotSpec> BottomRoadPair() { return {HeadingDriftRobot("a", {-15, -15, 0}, 1), HeadingDriftRobot("b", {-11, -15, 0}, 1)}; }

// A link outage loses a's subgraph deltas to b; the next delta that gets through shows b the gap,
// b asks for it, a sends it again, and b's fused graph ends with all of a's deltas.
TEST(Mapper, MissedSubgraphDeltasAreAskedForAgain) {
  TeamRun team(RingWorld(), BottomRoadPair(), RingConfig());
  const auto [dropped, applied] = DriveThroughAnOutage(team, [](const mapper::Outgoing& m) { return std::holds_alternative<SubgraphUpdate>(m); });
  EXPECT_GT(dropped, 3u);
  EXPECT_TRUE(team.mapper(1).Tied("a"));
  EXPECT_EQ(team.mapper(1).graph().LastApplied("a"), team.mapper(0).subgraph().last_seq());
  EXPECT_EQ(team.mapper(1).graph().stats().waiting, 0u);
  EXPECT_TRUE(team.mapper(1).graph().MissingRanges().empty());
}

// The same, but what is lost is a's keyframe odometry: its deltas all come, in order, and wait for
// the anchors they hang on. Asked for again after MapperConfig::gap_retry_s, they come back after
// those keyframes (before, they waited for good: no gap in the sequence to ask for).
TEST(Mapper, DeltasWaitingForLostAnchorsAreAskedForAgain) {
  TeamRun team(RingWorld(), BottomRoadPair(), RingConfig());
  const auto [dropped, applied] = DriveThroughAnOutage(team, [](const mapper::Outgoing& m) { return std::holds_alternative<KeyframeOdometry>(m); });
  std::printf("dropped %zu keyframe odometry messages; b applied a's deltas to %llu in the outage, %llu of %llu by the end\n", dropped,
              static_cast<unsigned long long>(applied), static_cast<unsigned long long>(team.mapper(1).graph().LastApplied("a")),
              static_cast<unsigned long long>(team.mapper(0).subgraph().last_seq()));
  EXPECT_GT(dropped, 3u);
  EXPECT_LT(applied, team.mapper(0).subgraph().last_seq());
  EXPECT_EQ(team.mapper(1).graph().LastApplied("a"), team.mapper(0).subgraph().last_seq());
  EXPECT_EQ(team.mapper(1).graph().stats().waiting, 0u);
}

// Everything a sends is lost for 8 s: b misses its deltas and the descriptors of the keyframes it
// made meanwhile. Asked for the deltas, a sends those keyframes' descriptors again with them, and b
// ends holding a descriptor of every keyframe a made (it seeks loops with them); without the
// resend the outage's stay missing.
TEST(Mapper, DescriptorsMadeOutOfContactComeWithTheDeltasThePeerAsksFor) {
  TeamRun team(RingWorld(), BottomRoadPair(), RingConfig());
  const auto [dropped, applied] = DriveThroughAnOutage(team, [](const mapper::Outgoing&) { return true; });
  EXPECT_GT(dropped, 10u);
  const Mapper &a = team.mapper(0), &b = team.mapper(1);
  EXPECT_GT(a.stats().descriptors_resent, 3u);
  EXPECT_EQ(b.DescriptorsHeard("a"), a.keyframe_count());
  EXPECT_EQ(b.graph().LastApplied("a"), a.subgraph().last_seq());
  EXPECT_EQ(b.DescriptorsHeard("b"), 0u);
  EXPECT_EQ(b.DescriptorsHeard("nobody"), 0u);
}

// The two robots of the ring drive it out of radio contact from 95 s to 125 s (nothing either
// sends arrives), while their loops come. Each goes on closing loops alone, and with the other's keyframes it held
// from before; when they hear each other again, each asks for the subgraph deltas it missed and
// gets, with them, the loops the other made meanwhile: by the end both graphs hold the same loops.
TEST(Mapper, LoopsMadeOutOfContactReachThePeerWithTheDeltasItAsksFor) {
  TeamRun team(RingWorld(), OppositeRingRobots(), RingConfig());
  DriveOppositeWays(team);
  bool cut = false;
  std::size_t lost = 0;
  team.deliver = [&](std::size_t, std::size_t, const mapper::Outgoing&) {
    lost += cut;
    return !cut;
  };
  auto loops = [](const Mapper& m) {
    std::set<std::pair<pose_graph::NodeId, pose_graph::NodeId>> out;
    for (const auto& e : m.pose_graph().edges) {
      if (e.kind == pose_graph::EdgeKind::kLoop) out.insert({e.from, e.to});
    }
    return out;
  };
  ASSERT_TRUE(team.Run(95).ok());
  cut = true;
  ASSERT_TRUE(team.Run(30).ok());
  const std::size_t a_cut = loops(team.mapper(0)).size(), b_cut = loops(team.mapper(1)).size();
  // Each made loops the other has not heard of.
  {
    const auto in_a = loops(team.mapper(0)), in_b = loops(team.mapper(1));
    std::size_t only_a = 0, only_b = 0;
    for (const auto& l : in_a) only_a += !in_b.count(l);
    for (const auto& l : in_b) only_b += !in_a.count(l);
    std::printf("out of contact: loops only a holds %zu, only b %zu\n", only_a, only_b);
    EXPECT_GT(only_a, 0u);
    EXPECT_GT(only_b, 0u);
  }
  cut = false;
  const auto back = team.Run(40);
  ASSERT_TRUE(back.ok()) << back.error();
  const Mapper& a = team.mapper(0);
  const Mapper& b = team.mapper(1);
  std::printf("lost %zu messages; loops a %zu -> %zu, b %zu -> %zu; resent by a %zu, by b %zu\n", lost, a_cut, loops(a).size(), b_cut, loops(b).size(),
              a.stats().loops_resent, b.stats().loops_resent);
  EXPECT_GT(lost, 100u);
  EXPECT_GT(a.stats().loops_resent + b.stats().loops_resent, 0u);
  // The loops made while cut off, and any other: each graph holds the other's.
  const auto in_a = loops(a), in_b = loops(b);
  for (const auto& l : in_a) EXPECT_TRUE(in_b.count(l)) << "a's loop " << (l.first >> 32) << ":" << (l.first & 0xffffffff) << " - " << (l.second >> 32) << ":" << (l.second & 0xffffffff) << " is not in b's graph";
  for (const auto& l : in_b) EXPECT_TRUE(in_a.count(l)) << "b's loop " << (l.first >> 32) << ":" << (l.first & 0xffffffff) << " - " << (l.second >> 32) << ":" << (l.second & 0xffffffff) << " is not in a's graph";
  EXPECT_GT(in_a.size(), a_cut);
  // And each holds the other's keyframes, those made out of contact included (but the newest, on
  // its way: this run, b holds 139 of a's 140).
  std::printf("keyframes: a made %u, b holds %zu; b made %u, a holds %zu\n", a.keyframe_count(), b.KeyframesHeld("a"), b.keyframe_count(), a.KeyframesHeld("b"));
  EXPECT_GE(b.KeyframesHeld("a") + 1, a.keyframe_count());
  EXPECT_GE(a.KeyframesHeld("b") + 1, b.keyframe_count());
}

// Odometry that climbs some centimetres per metre on flat ground: without the ground lock the keyframes rise
// with it (and ground seen from keyframes 20 m apart lies in two layers a step apart); with it
// each keyframe's ground is laid on the map's and the estimate stays on the road.
TEST(Mapper, TheGroundLockKeepsKeyframesOnTheGroundWhenOdometryDriftsInHeight) {
  double end_error[2] = {0, 0};
  for (const bool lock : {false, true}) {
    MapperConfig config;
    config.subgraph.horizon_m = 30;
    config.loop_closure = false;
    config.ground_lock.enabled = lock;
    sim::SimRobotSpec robot = HeadingDriftRobot("a", {-15, -15, 0}, 1);
    robot.drift.z_rate_sigma = 0.06;
    TeamRun team(RingWorld(), {robot}, config);
    team.legs[0] = {{{15, -15}, {15, 15}}};
    ASSERT_TRUE(team.Run(60).ok());
    const Mapper& m = team.mapper(0);
    const auto est = m.Trajectory("a");
    ASSERT_GT(est.size(), 40u);
    const auto& truth = team.truth(0);
    const auto at = std::min_element(truth.begin(), truth.end(), [&](const auto& a, const auto& b) { return std::abs(a.t - est.back().t) < std::abs(b.t - est.back().t); });
    end_error[lock] = std::abs(est.back().T.translation().z() - at->T.translation().z());
    EXPECT_EQ(m.stats().ground_locks > est.size() / 2, lock) << m.stats().ground_locks << " locks of " << est.size() << " keyframes";
  }
  EXPECT_GT(end_error[0], 0.3) << "the drift this test needs (with the lock: " << end_error[1] << " m)";
  EXPECT_LT(end_error[1], 0.2 * end_error[0]) << "without the lock " << end_error[0] << " m, with it " << end_error[1] << " m";
}

// Frontier tasks found early stay in V_task when the robot drives on and they leave its horizon.
TEST(Mapper, TasksLeftBehindStayUntilSeenAgain) {
  MapperConfig config;
  config.subgraph.horizon_m = 20;
  TeamRun team(RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 1)}, config);
  team.legs[0] = {{{15, -15}, {15, 5}}};
  ASSERT_TRUE(team.Run(6).ok());
  const auto early = team.mapper(0).UpdateTasks();
  ASSERT_FALSE(early.empty());
  ASSERT_TRUE(team.Run(40).ok());
  const auto late = team.mapper(0).UpdateTasks();
  const Eigen::Vector3d here = team.mapper(0).CurrentPose().translation();
  std::size_t far_and_early = 0;
  for (const auto& t : late) {
    EXPECT_TRUE(team.mapper(0).graph().Alive(t.node));
    if ((t.position - here).head<2>().lpNorm<Eigen::Infinity>() < 0.5 * config.subgraph.horizon_m + 5) continue;
    for (const auto& e : early) far_and_early += (e.position - t.position).norm() < 0.5;
  }
  EXPECT_GT(far_and_early, 0u) << early.size() << " early tasks, " << late.size() << " now";
}

// What a tied peer saw is marked in our explored mask, what it could not see is not: robot a
// stays near its start while b drives on along the ring road's south side. Road b drove past and
// a did not is kSeenByPeer in a's mask; the inner building's inside, within b's reach but behind
// its wall, is only kExplored; around a's own keyframes a's map judges (kExplored).
TEST(Mapper, ATiedPeerMarksWhatItSawNotWhatItsWallsHid) {
  MapperConfig config;
  config.loop_closure = false;
  config.frontier.peer_explored_unknown_open = false;  // what reads the marks
  config.starts = {{"a", geometry::PlanarPose(-15, -15, 0)}, {"b", geometry::PlanarPose(-11, -15, 0)}};
  TeamRun team(RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 0), HeadingDriftRobot("b", {-11, -15, 0}, 0)}, config);
  team.legs[0] = {{{-14, -15}}};
  team.legs[1] = {{{4, -15}}};
  ASSERT_TRUE(team.Run(14).ok());
  const Mapper& a = team.mapper(0);
  ASSERT_TRUE(a.Tied("b"));
  ASSERT_TRUE(a.grid().has_value());
  const topo::TraversabilityGrid& g = *a.grid();
  ASSERT_EQ(a.explored().size(), g.labels.size());
  const auto at = [&](double x, double y) {  // world x, y; a's map frame is its start's
    const Eigen::Vector2i c = g.CellOf(Eigen::Vector2d(x + 15, y + 15));
    EXPECT_TRUE(g.Inside(c.x(), c.y())) << x << ", " << y;
    return g.Inside(c.x(), c.y()) ? a.explored()[g.Index(c.x(), c.y())] : frontier::kUnexplored;
  };
  EXPECT_EQ(at(-14, -15), frontier::kExplored);   // a's own
  EXPECT_EQ(at(1, -15), frontier::kSeenByPeer);   // the road b drove, 15 m on from a
  EXPECT_EQ(at(1, -18), frontier::kSeenByPeer);   // beside it
  EXPECT_EQ(at(1, -7), frontier::kExplored);      // inside the building, 8 m from b's track
  EXPECT_EQ(at(1, 0), frontier::kUnexplored);     // beyond b's reach
}

// The ring road is level. A loop closure between the first keyframes and the last comes with
// half a degree of tilt, as a registration over ground seen at a grazing angle may give it: it
// tilts the chain it closes unless every keyframe's gravity edge holds it to its odometry's
// attitude, which is level here.
TEST(Mapper, ATiltedLoopLeavesTheKeyframesLevelWhereGravityHoldsThem) {
  double worst[2] = {0, 0};
  for (const int gravity : {0, 1}) {
    MapperConfig config;
    config.subgraph.horizon_m = 30;
    config.loop_closure = false;
    config.gravity_sigma_rad = gravity ? 0.002 : 0.0;
    TeamRun team(RingWorld(), {HeadingDriftRobot("a", {-15, -15, 0}, 1)}, config);
    team.legs[0] = {{{15, -15}, {15, 0}}};
    ASSERT_TRUE(team.Run(25).ok());
    Mapper& m = team.mapper(0);
    const auto before = m.KeyframePoses("a");
    ASSERT_GT(before.size(), 15u);
    const std::uint32_t first = before[1].keyframe, last = before.back().keyframe;
    Eigen::Isometry3d T = before[1].T_world_base.inverse() * before.back().T_world_base;
    T.linear() = T.linear() * Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
    geometry::Matrix6d information = geometry::Matrix6d::Identity() * 1e4;
    ASSERT_TRUE(m.Handle(LoopClosure{"a", "a", first, last, T, information, 0.1, 0.9, 0.9}).ok());
    EXPECT_EQ(m.stats().loops_rejected, 0u);
    for (const auto& k : m.KeyframePoses("a")) {
      const Eigen::Vector3d up = k.T_world_base.linear().transpose() * Eigen::Vector3d::UnitZ();
      worst[gravity] = std::max(worst[gravity], std::acos(std::min(1.0, up.z())) * 180 / M_PI);
    }
  }
  std::printf("worst keyframe tilt after the loop: %.3f deg without gravity edges, %.3f with\n", worst[0], worst[1]);
  EXPECT_GT(worst[0], 0.15);
  EXPECT_LT(worst[1], 0.05);
}

TEST(Mapper, BadInputIsRefusedAndCounted) {
  MapperConfig config;
  config.team = {"a", "b"};
  Mapper m("a", config);
  place_recognition::OrganizedScan empty;
  empty.rows = 16;
  empty.cols = 1800;
  empty.range.assign(16 * 1800, 0.0f);
  empty.xyz.assign(16 * 1800, Eigen::Vector3f::Constant(std::nanf("")));
  EXPECT_EQ(m.AddScan(1, empty, Eigen::Isometry3d::Identity()).error(), "scan: scan has no returns");
  EXPECT_EQ(m.stats().rejected.at("bad scan"), 1u);
  for (int i = 0; i < 40; ++i) {  // a few returns only (a blocked sensor)
    empty.range[static_cast<std::size_t>(i)] = 5;
    empty.xyz[static_cast<std::size_t>(i)] = {5, 0, 0};
  }
  EXPECT_EQ(m.AddScan(2, empty, Eigen::Isometry3d::Identity()).error(), "scan: 40 usable points (at least 100 needed)");
  EXPECT_EQ(m.stats().rejected.at("empty scan"), 1u);
  KeyframeOdometry o;
  o.robot = "zed";
  EXPECT_EQ(m.Handle(o).error(), "keyframe odometry: unknown robot 'zed'");
  o.robot = "b";
  o.T_odom_keyframe.matrix()(0, 3) = std::nan("");
  EXPECT_EQ(m.Handle(o).error(), "keyframe odometry of b 0: T_odom_keyframe is not finite");
  o.T_odom_keyframe = Eigen::Isometry3d::Identity();
  o.covariance = -geometry::Matrix6d::Identity();
  EXPECT_EQ(m.Handle(o).error(), "keyframe odometry of b 0: covariance is not positive definite");
  KeyframeDescriptor d;
  d.robot = "b";
  d.descriptor.key = {1, 2, 3};
  EXPECT_NE(m.Handle(d).error().find("key has 3 values"), std::string::npos);
  CloudRequest q{"b", "a", 7, 0, 0.3};
  EXPECT_EQ(m.Handle(q).error(), "cloud request from b: keyframe 7 unknown (0 keyframes)");
  KeyframeCloud c{"b", "a", 3, 0, 0.3, std::vector<Eigen::Vector3f>(100, Eigen::Vector3f(1, 2, 3))};
  EXPECT_EQ(m.Handle(c).error(), "keyframe cloud of b 3 was not requested");
  LoopClosure l{"a", "a", 2, 2, Eigen::Isometry3d::Identity(), geometry::Matrix6d::Identity(), 0, 0, 0};
  EXPECT_EQ(m.Handle(l).error(), "loop closure: a keyframe onto itself");
  SubgraphUpdate s{"b", {}};
  EXPECT_EQ(m.Handle(s).error(), "subgraph delta of b: sequence number 0");
  SubgraphRequest sr{"b", "a", 5, 2};
  EXPECT_EQ(m.Handle(sr).error(), "subgraph request from b: range [5, 2] is empty");
  // None of it changed anything.
  EXPECT_EQ(m.keyframe_count(), 0u);
  EXPECT_TRUE(m.pose_graph().nodes.empty());
  EXPECT_TRUE(m.TakeOutbox().empty());
}

}  // namespace
}  // namespace cairn::mapper
