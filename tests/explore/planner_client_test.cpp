// The mapping service's planner client: a call through its requests, the services' own request
// and reply conversions and back gives what the cores give when called directly (so the mission
// and the in-process evaluation plan the same), and bad input is refused by name.
#include "planner_client.hpp"

#include <gtest/gtest.h>

#include <random>

#include "cairn/wire/sample.hpp"
// The three services' own conversions (each folder has a convert.hpp: named from the root).
#include "services/allocator/service/convert.hpp"
#include "services/loop_selector/service/convert.hpp"
#include "services/tsp_refiner/service/convert.hpp"

namespace cairn::mapping_service {
namespace {

mdvrp::Problem Allocation(int robots, int tasks, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 50);
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < robots + tasks; ++i) p.emplace_back(u(rng), u(rng));
  const int n = robots + tasks;
  std::vector<double> c(static_cast<std::size_t>(n * n));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) c[static_cast<std::size_t>(i * n + j)] = (p[static_cast<std::size_t>(i)] - p[static_cast<std::size_t>(j)]).norm();
  }
  mdvrp::Problem pr;
  pr.costs = *tsp::CostMatrix::FromFlat(n, c);
  for (int k = 0; k < robots; ++k) pr.vehicles.push_back({k});
  for (int t = 0; t < tasks; ++t) pr.tasks.push_back(robots + t);
  pr.max_weight = 1.0;
  return pr;
}

TEST(PlannerClient, AllocateThroughTheServiceConversionsEqualsTheCore) {
  for (bool mtsp : {false, true}) {
    mdvrp::Problem p = Allocation(3, 25, 5);
    if (mtsp) {
      p.closed = true;
      p.max_weight = 0;
    }
    mdvrp::Options o;
    o.budget_ms = 0;
    o.max_iterations = 200;
    wire::Owned<cairn_planning_AllocateRequest> q;
    ASSERT_TRUE(ToRequest(p, o, {"r1", "r2", "r3"}, *q).ok());
    EXPECT_EQ(q->mode, mtsp ? cairn_planning_MTSP : cairn_planning_MDVRP);
    auto call = allocator::FromRequest(*q);
    ASSERT_TRUE(call.ok()) << call.error();
    auto served = mdvrp::Solve(call->problem, call->options);
    ASSERT_TRUE(served.ok());
    wire::Owned<cairn_planning_AllocateReply> r;
    allocator::ToReply(*call, *served, *r);
    auto back = FromReply(*r, p);
    ASSERT_TRUE(back.ok()) << back.error();
    auto direct = explore::LocalPlanners().Allocate(p, o, {"r1", "r2", "r3"});
    ASSERT_TRUE(direct.ok());
    EXPECT_EQ(back->routes, direct->routes) << (mtsp ? "mtsp" : "mdvrp");
    EXPECT_NEAR(back->objective, direct->objective, 1e-9);
  }
}

TEST(PlannerClient, AllocateRefusesMislaidProblems) {
  mdvrp::Problem p = Allocation(2, 4, 1);
  wire::Owned<cairn_planning_AllocateRequest> q;
  EXPECT_FALSE(ToRequest(p, {}, {"r1"}, *q).ok());  // names for 1 of 2 vehicles
  p.vehicles[1].depot = 0;
  const auto bad = ToRequest(p, {}, {"r1", "r2"}, *q);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("vehicle 1"), std::string::npos) << bad.error();
  // A reply with a task out of range names it.
  wire::Owned<cairn_planning_AllocateReply> r;
  auto routes = wire::Resize(r->routes, 2);
  const std::uint32_t t[] = {0, 9};
  wire::Assign(routes[0].tasks, std::span<const std::uint32_t>(t));
  const auto e = FromReply(*r, Allocation(2, 4, 1));
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().find("task 9"), std::string::npos) << e.error();
}

explore::LoopQuery Query() {
  explore::LoopQuery q;
  q.robot = "r1";
  q.start.covariance = (geometry::Vector6d() << 0.04, 0.04, 0.01, 1e-4, 1e-4, 4e-4).finished().asDiagonal();
  for (int i = 0; i < 12; ++i) {
    q.increments.push_back((geometry::Vector6d() << 1.0, 0, 0, 0, 0, 0.02).finished());
    q.noise.push_back((geometry::Vector6d() << 4e-4, 4e-4, 1e-4, 4e-6, 4e-6, 1e-5).finished().asDiagonal());
    q.global_path.emplace_back(i, 0, 0);
  }
  q.region.centre = {0, 0};
  q.region.half_size_m = 15;
  q.peer_robots = {"r2", "r3"};
  for (int k = 0; k < 10; ++k) {
    loop_selector::PeerKeyframe m;
    m.robot = static_cast<std::uint32_t>(k % 2);
    m.keyframe = static_cast<std::uint64_t>(k);
    m.T_world_body.translation() = Eigen::Vector3d(1.3 * k, 2.0 + 0.5 * (k % 3), 0);
    m.covariance = (0.01 * (k + 1)) * geometry::Matrix6d::Identity();
    q.peers.push_back(m);
  }
  q.recent.push_back({1, 3, 95.0, q.peers[3].T_world_body.translation()});
  q.now_s = 100;
  return q;
}

TEST(PlannerClient, SelectLoopsThroughTheServiceConversionsEqualsTheCore) {
  const explore::LoopQuery in = Query();
  wire::Owned<cairn_planning_SelectLoopsRequest> q;
  ASSERT_TRUE(ToRequest(in, *q).ok());
  auto call = loop_selector_service::FromRequest(*q);
  ASSERT_TRUE(call.ok()) << call.error();
  wire::Owned<cairn_planning_SelectLoopsReply> r;
  ASSERT_TRUE(loop_selector_service::Serve(*call, *r).ok());
  auto back = FromReply(*r, in);
  ASSERT_TRUE(back.ok()) << back.error();
  explore::LocalPlanners local;
  auto direct = local.SelectLoops(in);
  ASSERT_TRUE(direct.ok()) << direct.error();
  ASSERT_FALSE(direct->selected.empty());
  ASSERT_EQ(back->selected.size(), direct->selected.size());
  for (std::size_t i = 0; i < direct->selected.size(); ++i) {
    EXPECT_EQ(in.peer_robots[back->selected[i].robot], in.peer_robots[direct->selected[i].robot]);
    EXPECT_EQ(back->selected[i].keyframe, direct->selected[i].keyframe);
    EXPECT_EQ(back->selected[i].predicted, direct->selected[i].predicted);
    EXPECT_NEAR(back->selected[i].utility, direct->selected[i].utility, 1e-6 * std::abs(direct->selected[i].utility) + 1e-9);
  }
  // The cooldown gate saw the recent loop: r3's keyframe 3 is never selected.
  for (const auto& c : back->selected) EXPECT_FALSE(in.peer_robots[c.robot] == "r3" && c.keyframe == 3);
}

TEST(PlannerClient, SelectLoopsRefusesBadQueriesByName) {
  explore::LoopQuery in = Query();
  in.noise.pop_back();
  wire::Owned<cairn_planning_SelectLoopsRequest> q;
  EXPECT_FALSE(ToRequest(in, *q).ok());
  in = Query();
  in.peers[0].robot = 7;
  const auto e = ToRequest(in, *q);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().find("peer robot"), std::string::npos) << e.error();
  in = Query();
  in.global_path[2].x() = std::nan("");
  const auto f = ToRequest(in, *q);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().find("global_path"), std::string::npos) << f.error();
}

refiner::RefineProblem Local() {
  refiner::RefineProblem p;
  for (int y = 0; y <= 10; ++y) {
    for (int x = 0; x <= 10; ++x) p.graph.vertices.emplace_back(x, y, 0);
  }
  for (int y = 0; y <= 10; ++y) {
    for (int x = 0; x <= 10; ++x) {
      const int i = y * 11 + x;
      if (x < 10) p.graph.edges.push_back({i, i + 1, 1.0});
      if (y < 10) p.graph.edges.push_back({i, i + 11, 1.0});
    }
  }
  p.occupancy = collision::Occupancy::Empty({-1, -1, -0.2}, 0.2, 60, 60, 8);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 60; ++x) p.occupancy.Set(x, y, 0);  // the floor
  }
  for (int z = 2; z < 8; ++z) {
    for (int y = 0; y < 40; ++y) p.occupancy.Set(30, y, z);  // a wall at x = 5, from y = -1 to 7
  }
  p.robot = {0.35, 0.8, 0.3};
  p.start = {0, 0, 0};
  p.intersections = {{10, 0, 0}};
  p.exit = 0;
  p.loops = {{3, 8, 0}};
  return p;
}

TEST(PlannerClient, RefineThroughTheServiceConversionsEqualsTheCore) {
  const refiner::RefineProblem p = Local();
  refiner::RefineOptions o;
  o.repair_ms = 200;
  wire::Owned<cairn_planning_RefineRequest> q;
  ASSERT_TRUE(ToRequest("r1", p, o, *q).ok());
  EXPECT_FLOAT_EQ(q->robot_clearance_m, 0.3f);
  auto call = refiner_service::FromRequest(*q);
  ASSERT_TRUE(call.ok()) << call.error();
  EXPECT_DOUBLE_EQ(call->options.repair_ms, 200);
  EXPECT_EQ(call->options.repair_iterations, o.repair_iterations);
  EXPECT_DOUBLE_EQ(call->problem.robot.ground_clearance_m, 0.3f);
  auto served = refiner::Refine(call->problem, call->options);
  ASSERT_TRUE(served.ok()) << served.error();
  wire::Owned<cairn_planning_RefineReply> r;
  refiner_service::ToReply(*served, *r);
  auto back = FromReply(*r);
  ASSERT_TRUE(back.ok()) << back.error();
  auto direct = explore::LocalPlanners().Refine(p, call->options);
  ASSERT_TRUE(direct.ok());
  ASSERT_EQ(back->order.size(), direct->order.size());
  for (std::size_t i = 0; i < back->order.size(); ++i) {
    EXPECT_EQ(back->order[i].kind, direct->order[i].kind);
    EXPECT_EQ(back->order[i].index, direct->order[i].index);
  }
  EXPECT_NEAR(back->tour_cost, direct->tour_cost, 1e-9);
  ASSERT_GE(back->path.size(), 2u);
  EXPECT_TRUE(back->path.front().isApprox(p.start));
  EXPECT_LT((back->path.back() - p.intersections[0]).norm(), 1e-6);
  EXPECT_TRUE(back->blocked.empty());
  EXPECT_EQ(back->escaped_m, 0.0);
  // A start within the robot's radius of the wall: the way out comes back as it left.
  refiner::RefineProblem near = p;
  near.start = {4.75, 0, 0};
  o.escape_m = 1.0;
  ASSERT_TRUE(ToRequest("r1", near, o, *q).ok());
  call = refiner_service::FromRequest(*q);
  ASSERT_TRUE(call.ok()) << call.error();
  EXPECT_DOUBLE_EQ(call->options.escape_m, 1.0);
  auto escaped = refiner::Refine(call->problem, call->options);
  ASSERT_TRUE(escaped.ok()) << escaped.error();
  ASSERT_GT(escaped->escaped_m, 0.0);
  refiner_service::ToReply(*escaped, *r);
  auto escaped_back = FromReply(*r);
  ASSERT_TRUE(escaped_back.ok()) << escaped_back.error();
  EXPECT_DOUBLE_EQ(escaped_back->escaped_m, escaped->escaped_m);
  r->escaped_m = -1;
  EXPECT_FALSE(FromReply(*r).ok());
  q->escape_m = std::nanf("");
  EXPECT_NE(refiner_service::FromRequest(*q).error().find("escape_m"), std::string::npos);
}

TEST(PlannerClient, RefineRefusesNonFinitePointsByName) {
  refiner::RefineProblem p = Local();
  p.loops[0].y() = std::nan("");
  wire::Owned<cairn_planning_RefineRequest> q;
  const auto e = ToRequest("r1", p, {}, *q);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().find("loop_waypoints"), std::string::npos) << e.error();
  // The service refuses a clearance above the body.
  wire::Owned<cairn_planning_RefineRequest> ok;
  ASSERT_TRUE(ToRequest("r1", Local(), {}, *ok).ok());
  ok->robot_clearance_m = 2.0f;
  const auto f = refiner_service::FromRequest(*ok);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().find("robot_clearance_m"), std::string::npos) << f.error();
}

}  // namespace
}  // namespace cairn::mapping_service
