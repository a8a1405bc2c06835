#include "sim_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cairn/mesh/names.hpp"
#include "cairn/sim/render.hpp"
#include "cairn/wire/sample.hpp"

namespace cairn::sim {
namespace {

constexpr std::uint8_t kFloat32 = 7;  // sensor_msgs/PointField FLOAT32
constexpr std::uint8_t kUint16 = 4;   // sensor_msgs/PointField UINT16

void SetStamp(builtin_interfaces_msg_dds__Time_& t, std::int64_t ns) {
  t.sec = static_cast<std::int32_t>(ns / 1'000'000'000);
  t.nanosec = static_cast<std::uint32_t>(ns % 1'000'000'000);
}

void SetPose(geometry_msgs_msg_dds__Pose_& p, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  p.position.x = T.translation().x();
  p.position.y = T.translation().y();
  p.position.z = T.translation().z();
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
}

Eigen::Isometry3d FromTransform(const geometry_msgs_msg_dds__Transform_& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond q(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z);
  if (std::abs(q.norm() - 1.0) < 1e-3) T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(t.translation.x, t.translation.y, t.translation.z);
  return T;
}

cairn_sim_DriveMode ToMessage(DriveMode m) {
  switch (m) {
    case DriveMode::kIdle: return cairn_sim_IDLE;
    case DriveMode::kMoving: return cairn_sim_MOVING;
    case DriveMode::kBlocked: return cairn_sim_BLOCKED;
    case DriveMode::kArrived: return cairn_sim_ARRIVED;
  }
  return cairn_sim_IDLE;
}

}  // namespace

void ToPointCloud2(const Scan& scan, const std::string& frame, std::int64_t stamp_ns, sensor_msgs_msg_dds__PointCloud2_& out) {
  SetStamp(out.header.stamp, stamp_ns);
  wire::SetString(out.header.frame_id, frame);
  out.height = static_cast<std::uint32_t>(scan.rows);
  out.width = static_cast<std::uint32_t>(scan.cols);
  struct Field {
    const char* name;
    std::uint32_t offset;
    std::uint8_t type;
  };
  const Field fields[] = {{"x", 0, kFloat32}, {"y", 4, kFloat32}, {"z", 8, kFloat32}, {"intensity", 12, kFloat32},
                          {"time", 16, kFloat32}, {"ring", 20, kUint16}};
  auto f = wire::Resize(out.fields, 6);
  for (int i = 0; i < 6; ++i) {
    wire::SetString(f[i].name, fields[i].name);
    f[i].offset = fields[i].offset;
    f[i].datatype = fields[i].type;
    f[i].count = 1;
  }
  out.is_bigendian = false;
  out.point_step = 24;
  out.row_step = out.point_step * out.width;
  out.is_dense = false;
  auto data = wire::Resize(out.data, out.row_step * out.height);
  unsigned char* p = data.data();
  for (int r = 0; r < scan.rows; ++r) {
    for (int c = 0; c < scan.cols; ++c, p += 24) {
      const std::size_t i = scan.Index(r, c);
      const float rec[5] = {scan.xyz[i].x(), scan.xyz[i].y(), scan.xyz[i].z(), scan.intensity[i], scan.column_time[c]};
      std::memcpy(p, rec, 20);
      const std::uint16_t ring = static_cast<std::uint16_t>(r);
      std::memcpy(p + 20, &ring, 2);
      p[22] = p[23] = 0;
    }
  }
}

SimNode::SimNode(mesh::ServiceHost& host, Simulator& sim, SimNodeOptions options)
    : host_(host),
      sim_(sim),
      options_(options),
      clock_(host.participant(), host.identity().instance(), mesh::stage::kSimulator, options.lockstep) {
  mesh::Participant& p = host.participant();
  for (std::size_t i = 0; i < sim.robot_count(); ++i) {
    const std::string& id = sim.robot_id(i);
    RobotIo io;
    io.odom = std::make_unique<mesh::Writer<nav_msgs_msg_dds__Odometry_>>(p, mesh::RosTopic(id, "odom"), mesh::QosProfile::kSensorStream);
    io.truth = std::make_unique<mesh::Writer<nav_msgs_msg_dds__Odometry_>>(p, mesh::EvalTopic(id, "ground_truth"),
                                                                          mesh::QosProfile::kSensorStream);
    io.points = std::make_unique<mesh::Writer<sensor_msgs_msg_dds__PointCloud2_>>(p, mesh::RosTopic(id, "points"),
                                                                                 mesh::QosProfile::kSensorStream);
    io.status = std::make_unique<mesh::Writer<cairn_sim_VehicleStatus>>(p, "cairn/sim/" + id + "/status", mesh::QosProfile::kReliableState);
    io.plan = std::make_unique<mesh::Reader<nav_msgs_msg_dds__Path_>>(p, mesh::RosTopic(id, "plan"), mesh::QosProfile::kReliableState);
    if (options_.await_commands) {
      io.commands = std::make_unique<mesh::Reader<cairn_sim_CommandsSent>>(p, "cairn/sim/" + id + "/commands", mesh::QosProfile::kReliableState);
    }
    robots_.push_back(std::move(io));
  }
  tf_ = std::make_unique<mesh::Writer<tf2_msgs_msg_dds__TFMessage_>>(p, "rt/tf", mesh::QosProfile::kSensorStream);
  // Each robot's map -> odom correction comes on the same rt/tf topic, from its mapping service.
  tf_in_ = std::make_unique<mesh::Reader<tf2_msgs_msg_dds__TFMessage_>>(p, "rt/tf", mesh::QosProfile::kSensorStream);
  coverage_ = std::make_unique<mesh::Writer<cairn_sim_Coverage>>(p, "cairn/eval/coverage", mesh::QosProfile::kReliableState);
  host.executor().Watch(clock_.reader(), [this] {
    while (auto tick = clock_.Next()) {
      if (pending_.empty()) waiting_since_ = std::chrono::steady_clock::now();
      pending_.push_back(*tick);
    }
    Pump();
  });
  if (options_.await_commands) {
    // Plans and markers are taken as they come, tick or no tick: a sample left in the reader keeps
    // its condition triggered and the executor's wait returns at once (a busy loop until the
    // tick). A plan taken before its tick is applied before the tick's step all the same.
    for (std::size_t i = 0; i < robots_.size(); ++i) {
      host.executor().Watch(*robots_[i].plan, [this, i] {
        TakeCommands(i, robots_[i]);
        Pump();
      });
      host.executor().Watch(*robots_[i].commands, [this, i] {
        TakeMarkers(robots_[i]);
        Pump();
      });
    }
    host.executor().Every(std::chrono::milliseconds(100), [this] { Pump(); });
  }
  host.rpc().Add<cairn_sim_InfoRequest, cairn_sim_InfoReply>(
      "Info", [this](const cairn_sim_InfoRequest&, cairn_sim_InfoReply& r) { return Info(r); });
  host.rpc().Add<cairn_sim_RenderRequest, cairn_sim_RenderReply>(
      "Render", [this](const cairn_sim_RenderRequest& q, cairn_sim_RenderReply& r) { return Render(q, r); });
  // Initial state, so that consumers have a pose before the first tick.
  for (std::size_t i = 0; i < robots_.size(); ++i) Publish(i, robots_[i], 0, false);
}

void SimNode::Pump() {
  // A marker that never comes (a robot's mapping service died or joined late) must not stop the
  // mission: after a while the tick goes on without that robot, until its markers come again.
  constexpr std::chrono::seconds kMarkerTimeout(5);
  while (!pending_.empty()) {
    const cairn_clock_Tick& tick = pending_.front();
    if (options_.await_commands && tick.lockstep) {
      std::vector<std::size_t> missing;
      for (std::size_t i = 0; i < robots_.size(); ++i) {
        if (!CommandsIn(i, tick.number)) missing.push_back(i);
      }
      if (!missing.empty()) {
        if (std::chrono::steady_clock::now() - waiting_since_ < kMarkerTimeout) return;
        for (std::size_t i : missing) robots_[i].awaited = false;
        spdlog::warn("tick {}: no commands marker from {} ({} robot(s)) within {} s: going on without", tick.number, sim_.robot_id(missing.front()), missing.size(),
                     kMarkerTimeout.count());
      }
    }
    const cairn_clock_Tick t = tick;
    pending_.pop_front();
    waiting_since_ = std::chrono::steady_clock::now();
    OnTick(t);
  }
}

bool SimNode::CommandsIn(std::size_t i, std::uint64_t tick) {
  RobotIo& io = robots_[i];
  TakeCommands(i, io);
  TakeMarkers(io);
  if (!io.awaited || tick <= 1) return true;
  return io.marker_tick + 1 >= tick && io.plan_stamp >= io.marker_plan;
}

void SimNode::TakeMarkers(RobotIo& io) {
  io.commands->Take([&](const cairn_sim_CommandsSent& m, const dds_sample_info_t&) {
    if (m.tick <= io.marker_tick) return;
    io.marker_tick = m.tick;
    io.marker_plan = m.plan_id;
    io.awaited = true;
  });
}

void SimNode::TakeCommands(std::size_t i, RobotIo& io) {
  io.plan->Take([&](const nav_msgs_msg_dds__Path_& path, const dds_sample_info_t&) {
    io.plan_stamp = std::max<std::uint64_t>(io.plan_stamp, static_cast<std::uint64_t>(path.header.stamp.sec) * 1'000'000'000ull + path.header.stamp.nanosec);
    const std::string frame(wire::View(path.header.frame_id));
    const std::string& id = sim_.robot_id(i);
    auto reject = [&](const std::string& why) {
      io.rejection = "plan rejected: " + why;
      io.last_status_ns = -1;  // say it at once
      spdlog::warn("{}: {}", id, io.rejection);
    };
    if (frame != "world" && frame != "map" && frame != id + "/odom") {
      reject("frame '" + frame + "' (use world, map or " + id + "/odom)");
      return;
    }
    std::vector<Eigen::Vector3d> pts;
    for (const auto& ps : wire::Elements(path.poses)) {
      const auto& q = ps.pose.position;
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) {
        reject("waypoint " + std::to_string(pts.size()) + " is not finite");
        return;
      }
      pts.emplace_back(q.x, q.y, q.z);
    }
    if (pts.size() > 100000) {
      reject(std::to_string(pts.size()) + " waypoints (at most 100000)");
      return;
    }
    io.rejection.clear();
    io.plan_points = std::move(pts);
    io.plan_frame = frame;
    io.plan_id = static_cast<std::uint64_t>(path.header.stamp.sec) * 1'000'000'000ull + path.header.stamp.nanosec;
    ApplyPlan(i, io);
  });
}

void SimNode::ApplyPlan(std::size_t i, RobotIo& io) {
  if (io.plan_frame == "world") {
    std::vector<Eigen::Vector2d> waypoints;
    for (const auto& p : io.plan_points) waypoints.emplace_back(p.x(), p.y());
    sim_.SetPath(i, std::move(waypoints), io.plan_id);
    return;
  }
  // The map frame is the robot's odometry frame corrected by its mapping service (TF map -> odom).
  std::vector<Eigen::Vector3d> odom = io.plan_points;
  if (io.plan_frame == "map") {
    for (auto& p : odom) p = io.T_map_odom.inverse() * p;
  }
  sim_.FollowInOdometryFrame(i, odom, io.plan_id);
}

void SimNode::OnTick(const cairn_clock_Tick& tick) {
  const auto begin = std::chrono::steady_clock::now();
  const double dt = static_cast<double>(tick.time_ns - now_ns_) * 1e-9;
  now_ns_ = tick.time_ns;
  // TF from the robots' mapping services: map -> <robot>/odom.
  {
    tf_in_->Take([&](const tf2_msgs_msg_dds__TFMessage_& m, const dds_sample_info_t&) {
      for (const auto& t : wire::Elements(m.transforms)) {
        if (wire::View(t.header.frame_id) != "map") continue;
        const std::string child(wire::View(t.child_frame_id));
        for (std::size_t i = 0; i < robots_.size(); ++i) {
          if (child == sim_.robot_id(i) + "/odom") robots_[i].T_map_odom = FromTransform(t.transform);
        }
      }
    });
  }
  for (std::size_t i = 0; i < robots_.size(); ++i) TakeCommands(i, robots_[i]);
  if (dt > 0) {
    // Plans in a believed frame are re-anchored every tick: the belief drifts.
    for (std::size_t i = 0; i < robots_.size(); ++i) {
      if (!robots_[i].plan_points.empty() && robots_[i].plan_frame != "world") ApplyPlan(i, robots_[i]);
    }
    sim_.Step(dt);
  }
  const double t = static_cast<double>(now_ns_) * 1e-9;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const bool scan = t + 1e-9 >= robots_[i].next_scan_s;
    if (scan) robots_[i].next_scan_s = t + 1.0 / options_.scan_hz;
    Publish(i, robots_[i], now_ns_, scan);
  }
  if (now_ns_ >= next_coverage_ns_) {
    PublishCoverage(now_ns_);
    next_coverage_ns_ = (now_ns_ / 1'000'000'000 + 1) * 1'000'000'000;  // on whole seconds, which the orchestrator expects
  }
  if (options_.lockstep && tick.lockstep) {
    clock_.Ack(tick.number, std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - begin).count());
  }
}

void SimNode::Publish(std::size_t i, RobotIo& io, std::int64_t stamp_ns, bool scan) {
  const std::string& id = sim_.robot_id(i);
  const Vehicle& v = sim_.vehicle(i);
  const VehicleState& s = v.state();
  // Ground truth (evaluation only): world frame.
  wire::Owned<nav_msgs_msg_dds__Odometry_> truth;
  SetStamp(truth->header.stamp, stamp_ns);
  wire::SetString(truth->header.frame_id, "world");
  wire::SetString(truth->child_frame_id, id);
  SetPose(truth->pose.pose, v.T_world_base());
  truth->twist.twist.linear.x = s.v;
  truth->twist.twist.angular.z = s.w;
  (void)io.truth->Write(*truth);
  // Odometry: the robot's odometry frame, with its covariance.
  const OdometrySim& o = sim_.odometry(i);
  wire::Owned<nav_msgs_msg_dds__Odometry_> odom;
  SetStamp(odom->header.stamp, stamp_ns);
  wire::SetString(odom->header.frame_id, id + "/odom");
  wire::SetString(odom->child_frame_id, id + "/base_link");
  SetPose(odom->pose.pose, o.T_odom_base());
  const Eigen::Matrix<double, 6, 6> cov = o.Covariance();
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) odom->pose.covariance[r * 6 + c] = cov(r, c);
  }
  odom->twist.twist.linear.x = s.v;
  odom->twist.twist.angular.z = s.w;
  (void)io.odom->Write(*odom);
  // TF: <robot>/odom -> <robot>/base_link (what the odometry says).
  wire::Owned<tf2_msgs_msg_dds__TFMessage_> tf;
  auto t = wire::Resize(tf->transforms, 1);
  SetStamp(t[0].header.stamp, stamp_ns);
  wire::SetString(t[0].header.frame_id, id + "/odom");
  wire::SetString(t[0].child_frame_id, id + "/base_link");
  const Eigen::Isometry3d& T = o.T_odom_base();
  const Eigen::Quaterniond q(T.linear());
  t[0].transform.translation = {T.translation().x(), T.translation().y(), T.translation().z()};
  t[0].transform.rotation = {q.x(), q.y(), q.z(), q.w()};
  (void)tf_->Write(*tf);
  if (scan) {
    const Scan sc = sim_.TakeScan(i);
    wire::Owned<sensor_msgs_msg_dds__PointCloud2_> cloud;
    ToPointCloud2(sc, id + "/lidar", stamp_ns, *cloud);
    (void)io.points->Write(*cloud);
  }
  // Status when it changes, and once a second; every tick in lockstep (a robot's planner then
  // waits for the tick's status, so that a refusal is seen at the same tick in every run).
  if (options_.lockstep || s.mode != io.last_mode || io.last_status_ns < 0 || stamp_ns - io.last_status_ns >= 1'000'000'000) {
    io.last_mode = s.mode;
    io.last_status_ns = stamp_ns;
    wire::Owned<cairn_sim_VehicleStatus> st;
    (void)wire::SetString(st->robot, id);
    st->stamp_ns = stamp_ns;
    st->mode = ToMessage(s.mode);
    wire::SetString(st->reason, io.rejection.empty() ? s.reason : io.rejection);
    st->path_id = s.path_id;
    st->odometer_m = s.odometer_m;
    st->speed_mps = s.v;
    (void)io.status->Write(*st);
    if (s.mode == DriveMode::kBlocked) spdlog::info("{} blocked: {}", id, s.reason);
  }
}

void SimNode::PublishCoverage(std::int64_t stamp_ns) {
  wire::Owned<cairn_sim_Coverage> c;
  c->stamp_ns = stamp_ns;
  c->explorable_m2 = sim_.nav().ExplorableArea();
  c->covered_m2 = sim_.CoveredArea();
  c->fraction = sim_.Coverage();
  auto robots = wire::Resize(c->robots, static_cast<std::uint32_t>(sim_.robot_count()));
  for (std::size_t i = 0; i < sim_.robot_count(); ++i) {
    (void)wire::SetString(robots[i].robot, sim_.robot_id(i));
    robots[i].covered_m2 = sim_.CoveredAreaOf(i);
    robots[i].odometer_m = sim_.vehicle(i).state().odometer_m;
  }
  (void)coverage_->Write(*c);
}

mesh::Status SimNode::Info(cairn_sim_InfoReply& r) {
  const World& w = sim_.world();
  wire::SetString(r.world, w.name);
  r.min_x = w.min.x();
  r.min_y = w.min.y();
  r.max_x = w.max.x();
  r.max_y = w.max.y();
  r.explorable_m2 = sim_.nav().ExplorableArea();
  r.triangles = sim_.scene().triangle_count();
  auto robots = wire::Resize(r.robots, static_cast<std::uint32_t>(sim_.robot_count()));
  for (std::size_t i = 0; i < sim_.robot_count(); ++i) {
    (void)wire::SetString(robots[i].robot, sim_.robot_id(i));
    const VehicleState& s = sim_.vehicle(i).state();
    robots[i].start_x = s.x;
    robots[i].start_y = s.y;
    robots[i].start_yaw = s.yaw;
    wire::SetString(robots[i].lidar, sim_.lidar(i).name);
    robots[i].rows = static_cast<std::uint32_t>(sim_.lidar(i).rows());
    robots[i].columns = static_cast<std::uint32_t>(sim_.lidar(i).columns);
    robots[i].sensor_height_m = sim_.vehicle(i).params().sensor_height_m;
  }
  return mesh::Status::Ok();
}

mesh::Status SimNode::Render(const cairn_sim_RenderRequest& q, cairn_sim_RenderReply& r) {
  const std::string path(wire::View(q.path));
  if (path.empty()) return mesh::Status::InvalidArgument("path: required");
  if (!(q.metres_per_pixel == 0 || (q.metres_per_pixel >= 0.02 && q.metres_per_pixel <= 5))) {
    return mesh::Status::InvalidArgument("metres_per_pixel: expected 0 or 0.02 to 5");
  }
  RenderOptions o;
  o.metres_per_pixel = q.metres_per_pixel > 0 ? q.metres_per_pixel : sim_.nav().cell();
  for (const auto& t : wire::Elements(q.trajectories)) {
    Trajectory tr;
    tr.label = wire::View(t.label);
    for (const auto& p : wire::Elements(t.points)) {
      if (std::isfinite(p.x) && std::isfinite(p.y)) tr.points.emplace_back(p.x, p.y);
    }
    o.trajectories.push_back(std::move(tr));
  }
  for (const auto& m : wire::Elements(q.marks)) o.marks.emplace_back(m.x, m.y);
  const Image img = RenderTopDown(sim_.world(), sim_.nav(), o);
  if (auto w = WritePng(path, img); !w) return mesh::Status::Internal(w.error());
  r.width = static_cast<std::uint32_t>(img.width);
  r.height = static_cast<std::uint32_t>(img.height);
  return mesh::Status::Ok();
}

}  // namespace cairn::sim
