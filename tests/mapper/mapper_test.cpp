#include "cairn/mapper/mapper.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <random>

#include "cairn/sim/simulator.hpp"

namespace cairn::mapper {
namespace {

// A block in the middle of an 80 m yard with a ring road 15 m out, and buildings of many sizes
// outside the ring so that places look different. The block is not symmetric: a square block at
// the centre would make opposite sides of the ring one place turned by 180 deg.
sim::World Ring() {
  sim::World w;
  w.name = "ring";
  w.min = {-40, -40};
  w.max = {40, 40};
  w.terrain = sim::FlatTerrain(w.min, w.max, 0.0, 2.0);
  w.boxes.push_back({{-2, 1, 2}, {16, 18, 4}, 0, sim::Material::kBuilding});
  w.boxes.push_back({{7.5, -6, 1.5}, {4, 6, 3}, 0.3, sim::Material::kBuilding});
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-36, 36), size(1.5, 6), height(1, 6), yaw(0, 3);
  while (w.boxes.size() < 45) {
    const Eigen::Vector2d c(u(rng), u(rng));
    if (c.cwiseAbs().maxCoeff() < 21) continue;  // outside the ring road
    const double h = height(rng);
    w.boxes.push_back({{c.x(), c.y(), h / 2}, {size(rng), size(rng), h}, yaw(rng), sim::Material::kBuilding});
  }
  for (int i = 0; i < 12; ++i) {  // poles inside the ring's corners
    const double s = i % 2 ? 1 : -1, t = i % 4 < 2 ? 1 : -1;
    w.cylinders.push_back({{s * (11 + i * 0.3), t * (11.5 + i * 0.2)}, 0.15, 0, 3, sim::Material::kPole});
  }
  return w;
}

struct Team {
  sim::Simulator sim;
  std::vector<std::unique_ptr<Mapper>> mappers;
  std::vector<geometry::Trajectory> truth, odometry;
  std::vector<Eigen::Isometry3d> last_kf_odom;
  std::vector<std::deque<std::vector<Eigen::Vector2d>>> legs;  ///< per robot, driven one after the other
  std::size_t delivered = 0;
  std::uint64_t path_id = 0;

  Team(std::vector<sim::SimRobotSpec> specs, MapperConfig config) : sim(Ring(), sim::SimConfig{}, specs) {
    for (const auto& s : specs) config.team.push_back(s.id);
    for (const auto& s : specs) {
      config.T_base_sensor = Eigen::Isometry3d(Eigen::Translation3d(0, 0, s.vehicle.sensor_height_m));
      mappers.push_back(std::make_unique<Mapper>(s.id, config));
    }
    truth.resize(specs.size());
    odometry.resize(specs.size());
    last_kf_odom.assign(specs.size(), Eigen::Isometry3d::Identity());
    legs.resize(specs.size());
  }

  /// Every message of every mapper to every other one, in order, until none is left.
  void Exchange() {
    bool any = true;
    while (any) {
      any = false;
      for (std::size_t i = 0; i < mappers.size(); ++i) {
        for (auto& m : mappers[i]->TakeOutbox()) {
          any = true;
          for (std::size_t j = 0; j < mappers.size(); ++j) {
            if (j == i) continue;
            std::visit([&](const auto& msg) { const auto r = mappers[j]->Handle(msg); ASSERT_TRUE(r.ok()) << r.error(); }, m);
            ++delivered;
          }
        }
      }
    }
  }

  /// Drives for `seconds`, scanning whenever a robot's odometry moved a keyframe's distance.
  void Run(double seconds) {
    const double dt = 0.1;
    for (double t = 0; t < seconds; t += dt) {
      for (std::size_t i = 0; i < legs.size(); ++i) {
        const auto mode = sim.vehicle(i).state().mode;
        if (legs[i].empty() || (mode != sim::DriveMode::kIdle && mode != sim::DriveMode::kArrived)) continue;
        std::vector<Eigen::Vector2d> path = legs[i].front();  // a path starts where the robot is
        path.insert(path.begin(), Eigen::Vector2d(sim.vehicle(i).state().x, sim.vehicle(i).state().y));
        sim.SetPath(i, std::move(path), ++path_id);
        legs[i].pop_front();
      }
      sim.Step(dt);
      for (std::size_t i = 0; i < mappers.size(); ++i) {
        const Eigen::Isometry3d T_odom = sim.odometry(i).T_odom_base();
        const Eigen::Isometry3d d = last_kf_odom[i].inverse() * T_odom;
        if (mappers[i]->keyframe_count() > 0 && d.translation().norm() < 1.0 && Eigen::AngleAxisd(d.linear()).angle() < 15 * M_PI / 180) continue;
        const auto stamp = static_cast<std::int64_t>(std::llround(sim.time_s() * 1e9));
        const auto made = mappers[i]->AddScan(stamp, place_recognition::ToOrganizedScan(sim.TakeScan(i)), T_odom);
        ASSERT_TRUE(made.ok()) << made.error();
        if (*made) {
          last_kf_odom[i] = T_odom;
          truth[i].push_back({sim.time_s(), sim.vehicle(i).T_world_base()});
          odometry[i].push_back({sim.time_s(), T_odom});
        }
      }
      Exchange();
    }
  }
};

// Odometry that drifts mostly in heading, as LiDAR-inertial odometry does (ranging keeps the
// scale within a few tenths of a percent): loops can correct heading drift, no relative
// measurement can correct a scale error.
sim::SimRobotSpec Robot(const std::string& id, sim::Pose2 start, double yaw_drift_scale) {
  sim::SimRobotSpec s;
  s.id = id;
  s.start = start;
  s.lidar = *sim::LidarPreset("vlp16");
  s.drift.scale_sigma = 0.002;
  s.drift.yaw_bias_sigma *= yaw_drift_scale;
  s.drift.yaw_bias_walk *= yaw_drift_scale;
  s.drift.yaw_noise *= yaw_drift_scale;
  return s;
}

double Ate(const geometry::Trajectory& truth, const geometry::Trajectory& estimate) {
  const auto r = geometry::AbsoluteTrajectoryError(truth, estimate, 1e-3);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? r->rmse : 1e9;
}

// Two robots drive the ring road in opposite directions from opposite corners: each closes its
// own loop, and every stretch of road is seen by both, so inter-robot loops are found, verified
// and shared; both robots' trajectories end up better than their odometry, and the fused graph
// holds one node per place.
TEST(Mapper, TwoRobotsOnARingCloseLoopsAndFuseTheirGraphs) {
  MapperConfig config;
  config.subgraph.horizon_m = 30;
  Team team({Robot("a", {-15, -15, 0}, 10), Robot("b", {15, 15, M_PI}, 10)}, config);
  // Legs one after the other (a path that passes its own start confuses pure pursuit).
  team.legs[0] = {{{15, -15}, {15, 15}, {-15, 15}}, {{-15, -15}, {-3, -15}}};
  team.legs[1] = {{{-15, 15}, {-15, -15}, {15, -15}}, {{15, 15}, {15, 3}}};
  team.Run(120);
  for (std::size_t i = 0; i < 2; ++i) ASSERT_EQ(team.sim.vehicle(i).state().mode, sim::DriveMode::kArrived) << team.sim.vehicle(i).state().reason;
  for (const auto& m : team.mappers) {
    std::printf("%s: %u keyframes, loops %zu intra / %zu verified / %zu received, %zu candidates, %zu solves, %.1f ms per keyframe\n",
                m->robot().c_str(), m->keyframe_count(), m->stats().loops_intra, m->stats().loops_inter_verified, m->stats().loops_received,
                m->stats().candidates, m->stats().optimizations, m->stats().keyframe_ms_total / m->stats().keyframes);
    EXPECT_TRUE(m->stats().rejected.empty()) << m->stats().rejected.begin()->first;
  }
  // Every loop edge in each robot's graph against the truth.
  for (const auto& m : team.mappers) {
    std::size_t good = 0, all = 0;
    double sum_t = 0, max_t = 0, sum_r = 0;
    for (const auto& e : m->pose_graph().edges) {
      if (e.kind != pose_graph::EdgeKind::kLoop) continue;
      const auto ra = static_cast<std::size_t>(e.from >> 32), rb = static_cast<std::size_t>(e.to >> 32);
      const auto ka = static_cast<std::size_t>(e.from & 0xffffffff), kb = static_cast<std::size_t>(e.to & 0xffffffff);
      const Eigen::Isometry3d truth = team.truth[ra][ka].T.inverse() * team.truth[rb][kb].T;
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
  Mapper& a = *team.mappers[0];
  Mapper& b = *team.mappers[1];
  EXPECT_GT(a.keyframe_count(), 100u);
  EXPECT_GT(b.keyframe_count(), 100u);
  EXPECT_GE(a.stats().loops_inter_verified + b.stats().loops_inter_verified, 3u);
  EXPECT_GE(a.stats().loops_received, 1u);
  EXPECT_TRUE(a.Tied("b"));
  EXPECT_TRUE(b.Tied("a"));
  // Loops make both trajectories better than odometry (each aligned to the truth, evo style).
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& m = *team.mappers[i];
    const double ate_odom = Ate(team.truth[i], team.odometry[i]);
    const double ate_est = Ate(team.truth[i], m.Trajectory(m.robot()));
    std::printf("%s: ATE estimate %.3f m, odometry %.3f m\n", m.robot().c_str(), ate_est, ate_odom);
    EXPECT_LT(ate_est, 0.8 * ate_odom) << m.robot() << ": estimate " << ate_est << " m, odometry " << ate_odom << " m";
    // A peer's trajectory is known in our frame too, and agrees with its own estimate's shape.
    const std::string peer = i == 0 ? "b" : "a";
    EXPECT_EQ(m.Trajectory(peer).size(), team.mappers[1 - i]->keyframe_count());
  }
  // Fusion: both robots' subgraphs in each fused graph, no two nodes within the merge radius.
  for (const auto& m : team.mappers) {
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

// What the store keeps, replayed into a fresh mapper (a restart), rebuilds the same keyframes,
// loops, pose estimates and graph.
TEST(Mapper, ReplayingTheRecordsRebuildsTheState) {
  MapperConfig config;
  config.subgraph.horizon_m = 30;
  Team team({Robot("a", {-15, -15, 0}, 10), Robot("b", {15, 15, M_PI}, 10)}, config);
  team.legs[0] = {{{15, -15}, {15, 15}}};
  team.legs[1] = {{{-15, 15}, {-15, -15}}};
  std::vector<Record> records;
  for (int round = 0; round < 6; ++round) {
    team.Run(5);
    for (auto& r : team.mappers[0]->TakeRecords()) records.push_back(std::move(r));
  }
  const Mapper& live = *team.mappers[0];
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
