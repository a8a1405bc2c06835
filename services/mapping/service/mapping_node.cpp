#include "mapping_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <mutex>

#include "cairn/mesh/names.hpp"
#include "cairn/wire/sample.hpp"
#include "convert.hpp"
#include "planner_client.hpp"

namespace cairn::mapping_service {
namespace {

std::int64_t Nanoseconds(const builtin_interfaces_msg_dds__Time_& t) { return static_cast<std::int64_t>(t.sec) * 1'000'000'000 + t.nanosec; }

void SetStamp(builtin_interfaces_msg_dds__Time_& t, std::int64_t ns) {
  t.sec = static_cast<std::int32_t>(ns / 1'000'000'000);
  t.nanosec = static_cast<std::uint32_t>(ns % 1'000'000'000);
}

constexpr std::size_t kOdometryKept = 200;  ///< ticks of odometry kept to pair with scans
constexpr std::size_t kScansKept = 20;
constexpr std::chrono::milliseconds kMarkerTimeout{2000};

}  // namespace

Result<std::unique_ptr<MappingNode>> MappingNode::Create(mesh::ServiceHost& host, NodeOptions options, mapper::MapperConfig config) {
  std::unique_ptr<MappingNode> node(new MappingNode(host, std::move(options), std::move(config)));
  if (node->options_.store_path.empty()) {
    node->JoinClock();
    return node;
  }
  auto store = store::RecordStore::Open(node->options_.store_path, node->options_.robot);
  if (!store) return Error{store.error()};
  node->store_ = std::move(*store);
  // Recovery: every record through the Mapper again, in order.
  auto n = node->store_->ForEach([&](std::string_view channel, std::span<const std::uint8_t> bytes) -> Result<void> {
    auto record = Decode(channel, bytes);
    if (!record) return Error{record.error()};
    if (std::holds_alternative<mapper::LoopClosure>(*record)) ++node->recovered_.loops;
    if (std::holds_alternative<mapper::SubgraphUpdate>(*record)) ++node->recovered_.deltas;
    return node->mapper_.Replay(*record);
  });
  if (!n) return Error{node->options_.store_path + ": recovery failed at " + n.error()};
  node->recovered_.records = *n;
  node->recovered_.keyframes = node->mapper_.keyframe_count();
  node->mapper_.TakeOutbox();
  node->mapper_.TakeRecords();
  if (*n > 0) {
    spdlog::info("recovered {} records from {}: {} keyframes, {} loops, {} subgraph deltas", *n, node->options_.store_path,
                 node->recovered_.keyframes, node->recovered_.loops, node->recovered_.deltas);
  }
  node->JoinClock();
  return node;
}

MappingNode::MappingNode(mesh::ServiceHost& host, NodeOptions options, mapper::MapperConfig config)
    : host_(host),
      options_(std::move(options)),
      mapper_(options_.robot, std::move(config)),
      team_(host.participant(), options_.robot, options_.team_mode),
      points_(host.participant(), mesh::RosTopic(options_.robot, "points"), mesh::QosProfile::kSensorStream),
      odom_(host.participant(), mesh::RosTopic(options_.robot, "odom"), mesh::QosProfile::kSensorStream),
      trajectory_(host.participant(), mesh::RosTopic(options_.robot, "trajectory"), mesh::QosProfile::kReliableState),
      explorer_(options_.exploration) {
  host.rpc().SetCounterSource([this] {
    std::lock_guard<std::mutex> lock(counters_mutex_);
    return counters_;
  });
  for (mesh::RawReader* r : team_.readers()) {
    host.executor().Watch(*r, [this] {
      TakeTeam();
      Pump();
    });
  }
  // Sensor data is taken as it comes, tick or no tick: a sample left in the reader keeps its
  // condition triggered and the executor's wait returns at once (a busy loop until the tick).
  const auto take_sensors = [this] {
    DrainSensors();
    Pump();
  };
  host.executor().Watch(odom_, take_sensors);
  host.executor().Watch(points_, take_sensors);
  if (options_.explore) {
    // The base's controller (refusals) and the plans; in lockstep the end-of-tick marker that
    // lets the simulator step the next tick with this tick's plan in hand.
    vehicle_ = std::make_unique<mesh::Reader<cairn_sim_VehicleStatus>>(host.participant(), "cairn/sim/" + options_.robot + "/status",
                                                                       mesh::QosProfile::kReliableState);
    host.executor().Watch(*vehicle_, take_sensors);
    plan_ = std::make_unique<mesh::Writer<nav_msgs_msg_dds__Path_>>(host.participant(), mesh::RosTopic(options_.robot, "plan"), mesh::QosProfile::kReliableState);
    state_ = std::make_unique<mesh::Writer<cairn_team_RobotState>>(host.participant(), mesh::RobotStateTopic(options_.robot), mesh::QosProfile::kReliableState);
    if (options_.lockstep) {
      commands_ = std::make_unique<mesh::Writer<cairn_sim_CommandsSent>>(host.participant(), "cairn/sim/" + options_.robot + "/commands",
                                                                         mesh::QosProfile::kReliableState);
    }
  }
}

void MappingNode::JoinClock() {
  // The radio must reach us before we take part in a tick: a reader that matches late misses
  // the tick's deliveries and its end marker, and the lockstep would wait for us forever.
  if (options_.team_mode == mesh::TeamMode::kRelay) {
    bool up = team_.WaitConnected(std::chrono::seconds(30));
    for (mesh::RawReader* r : team_.readers()) up = up && r->WaitForWriters(1, std::chrono::seconds(30));
    if (!up) spdlog::warn("the radio relay is not reachable yet; joining the clock anyway");
  }
  // Likewise the simulator's reader of our end-of-tick markers (it waits for them).
  if (commands_ && !commands_->WaitForReaders(1, std::chrono::seconds(30))) spdlog::warn("no simulator reads our commands marker yet; joining the clock anyway");
  clock_ = std::make_unique<mesh::ClockFollower>(host_.participant(), host_.identity().instance(), mesh::stage::kRobots, options_.lockstep);
  // A tick is worked once the radio closed its deliveries for it (relay + lockstep: the packets
  // and the tick come from different writers, so either may arrive first).
  host_.executor().Watch(clock_->reader(), [this] {
    while (auto tick = clock_->Next()) {
      if (pending_.empty()) waiting_since_ = std::chrono::steady_clock::now();
      pending_.push_back(*tick);
      Pump();
    }
  });
  host_.executor().Every(std::chrono::milliseconds(100), [this] { Pump(); });
}

void MappingNode::Pump() {
  while (!pending_.empty()) {
    const cairn_clock_Tick& tick = pending_.front();
    const bool wait = options_.team_mode == mesh::TeamMode::kRelay && tick.lockstep;
    DrainSensors();
    const bool radio_done = !wait || team_.delivered_tick() >= tick.number;
    const bool sensors_done = !tick.lockstep || SensorsComplete(tick.time_ns);
    if (!radio_done || !sensors_done) {
      // A marker or a sample that never comes (we joined mid-mission and a writer had not matched
      // our reader yet; a robot without a simulator) must not stop the team: after a while the
      // tick goes on without it.
      if (std::chrono::steady_clock::now() - waiting_since_ < kMarkerTimeout) return;
      spdlog::warn("tick {}: no {} within {} ms: going on without it", tick.number, radio_done ? "sensor data" : "delivery marker from the radio",
                   kMarkerTimeout.count());
    }
    const cairn_clock_Tick t = tick;
    pending_.pop_front();
    waiting_since_ = std::chrono::steady_clock::now();
    OnTick(t);
  }
}

void MappingNode::Count(const std::string& what, const std::string& error) {
  // Bad input is counted and logged (each new reason once, then every 100th), never applied.
  const std::size_t n = ++errors_[what];
  const bool fresh = reasons_.size() < 64 && reasons_.insert(what + ": " + error).second;
  if (fresh || n % 100 == 0) spdlog::warn("{}: refused ({} so far): {}", what, n, error);
}

void MappingNode::DrainSensors() {
  odom_.Take([&](const nav_msgs_msg_dds__Odometry_& o, const dds_sample_info_t&) {
    auto T = FromOdometry(o);
    if (!T) return Count("odometry", T.error());
    odometry_[Nanoseconds(o.header.stamp)] = *T;
    while (odometry_.size() > kOdometryKept) odometry_.erase(odometry_.begin());
  });
  points_.Take([&](const sensor_msgs_msg_dds__PointCloud2_& c, const dds_sample_info_t&) {
    auto scan = FromPointCloud2(c, options_.lidar ? &*options_.lidar : nullptr);
    if (!scan) return Count("scan", scan.error());
    const std::int64_t stamp = Nanoseconds(c.header.stamp);
    if (last_scan_ns_ >= 0 && stamp > last_scan_ns_) scan_period_ns_ = scan_period_ns_ > 0 ? std::min(scan_period_ns_, stamp - last_scan_ns_) : stamp - last_scan_ns_;
    last_scan_ns_ = std::max(last_scan_ns_, stamp);
    scans_.emplace_back(stamp, std::move(*scan));
    while (scans_.size() > kScansKept) scans_.pop_front();
  });
  if (vehicle_) {
    vehicle_->Take([&](const cairn_sim_VehicleStatus& st, const dds_sample_info_t&) {
      if (st.stamp_ns < status_ns_) return;
      status_ns_ = st.stamp_ns;
      blocked_ = st.mode == cairn_sim_BLOCKED && wire::View(st.reason).rfind("obstacle", 0) == 0;
    });
  }
}

bool MappingNode::SensorsComplete(std::int64_t tick_ns) const {
  // In lockstep the simulator published this tick's odometry (and its scan, when one is due)
  // before the tick reached us, but on other topics: they may still be on their way. Waiting for
  // them makes the run repeat exactly.
  if (odometry_.empty() || odometry_.rbegin()->first < tick_ns) return false;
  if (scan_period_ns_ > 0 && last_scan_ns_ + scan_period_ns_ <= tick_ns) return false;
  // The vehicle's status of this tick (the simulator sends it every tick in lockstep).
  if (vehicle_ && status_ns_ >= 0 && status_ns_ < tick_ns) return false;
  return true;
}

void MappingNode::TakeSensors() {
  DrainSensors();
  // A scan goes in with the odometry at its stamp: the sample of that stamp (the simulator stamps
  // both with the tick) or, on a real robot whose sensors do not share stamps, the pose
  // interpolated between the samples either side (at most 0.25 s apart).
  while (!scans_.empty()) {
    const std::int64_t stamp = scans_.front().first;
    std::optional<Eigen::Isometry3d> T;
    const auto after = odometry_.lower_bound(stamp);
    if (after != odometry_.end() && after->first == stamp) {
      T = after->second;
    } else if (after != odometry_.end() && after != odometry_.begin()) {
      const auto before = std::prev(after);
      if (after->first - before->first <= 250'000'000) {
        const double s = static_cast<double>(stamp - before->first) / static_cast<double>(after->first - before->first);
        Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
        I.linear() = Eigen::Quaterniond(before->second.linear()).slerp(s, Eigen::Quaterniond(after->second.linear())).toRotationMatrix();
        I.translation() = (1 - s) * before->second.translation() + s * after->second.translation();
        T = I;
      }
    }
    if (!T) {
      if (!odometry_.empty() && odometry_.rbegin()->first > stamp + 1'000'000'000) {
        Count("scan", "no odometry at its stamp");  // older than a second: it will not come
        scans_.pop_front();
        continue;
      }
      break;
    }
    const auto made = mapper_.AddScan(stamp, scans_.front().second, *T);
    if (!made) Count("scan", made.error());
    scans_.pop_front();
  }
}

void MappingNode::TakeTeam() {
  team_.Receive([&](const mesh::TeamChannel& channel, const void* message) {
    const std::string_view name = channel.name;
    auto handle = [&](auto&& converted) {
      if (!converted) return Count(std::string(name), converted.error());
      if (auto ok = mapper_.Handle(*converted); !ok) Count(std::string(name), ok.error());
    };
    if (name == "keyframe_odom") handle(FromWire(*static_cast<const cairn_team_KeyframeOdometry*>(message)));
    else if (name == "descriptor") handle(FromWire(*static_cast<const cairn_team_Descriptor*>(message)));
    else if (name == "cloud_request") handle(FromWire(*static_cast<const cairn_team_CloudRequest*>(message)));
    else if (name == "cloud_reply") handle(FromWire(*static_cast<const cairn_team_CloudReply*>(message)));
    else if (name == "loop_closure") handle(FromWire(*static_cast<const cairn_team_LoopClosure*>(message)));
    else if (name == "subgraph_delta") handle(FromWire(*static_cast<const cairn_team_SubgraphDelta*>(message)));
    else if (name == "subgraph_request") handle(FromWire(*static_cast<const cairn_team_SubgraphRequest*>(message)));
    else if (name == "task_viewpoints") {
      const auto& m = *static_cast<const cairn_team_TaskViewpoints*>(message);
      const std::string from(wire::View(m.header.source));
      auto report = FromWire(m, from);
      if (!report) return Count("task_viewpoints", report.error());
      peers_[from] = std::move(*report);
      heard_ns_[from] = now_ns_;
    }
  });
}

void MappingNode::Flush() {
  // Persist first: what was said must survive a crash right after saying it.
  if (store_) {
    std::vector<store::StoredRecord> batch;
    for (const auto& r : mapper_.TakeRecords()) {
      auto stored = Encode(r, options_.robot);
      if (!stored) {
        Count("store", stored.error());
        continue;
      }
      batch.push_back(std::move(*stored));
    }
    if (auto ok = store_->Append(batch); !ok) Count("store", ok.error());
  } else {
    mapper_.TakeRecords();
  }
  for (const auto& m : mapper_.TakeOutbox()) {
    std::visit(
        [&](const auto& msg) {
          wire::Owned<typename WireOf<std::decay_t<decltype(msg)>>::type> w;
          Result<void> sent = Convert(msg, *w);
          if (sent) sent = team_.Send(*w);
          if (!sent) Count("send", sent.error());
        },
        m);
  }
}

void MappingNode::PublishTrajectory(std::int64_t stamp_ns) {
  const auto& s = mapper_.stats();
  if (s.keyframes == published_keyframes_ && s.optimizations == published_solves_) return;
  published_keyframes_ = s.keyframes;
  published_solves_ = s.optimizations;
  const geometry::Trajectory t = mapper_.Trajectory(options_.robot);
  wire::Owned<nav_msgs_msg_dds__Path_> path;
  SetStamp(path->header.stamp, stamp_ns);
  wire::SetString(path->header.frame_id, options_.robot + "/odom");
  auto poses = wire::Resize(path->poses, static_cast<std::uint32_t>(t.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    SetStamp(poses[i].header.stamp, static_cast<std::int64_t>(std::llround(t[i].t * 1e9)));
    const Eigen::Quaterniond q(t[i].T.linear());
    poses[i].pose.position = {t[i].T.translation().x(), t[i].T.translation().y(), t[i].T.translation().z()};
    poses[i].pose.orientation = {q.x(), q.y(), q.z(), q.w()};
  }
  if (auto ok = trajectory_.Write(*path); !ok) Count("trajectory", ok.error());
}

void MappingNode::UpdateCounters() {
  const auto& s = mapper_.stats();
  const auto& g = mapper_.graph();
  std::vector<std::pair<std::string, double>> c = {
      {"keyframes", static_cast<double>(s.keyframes)},
      {"loops_intra", static_cast<double>(s.loops_intra)},
      {"loops_inter_verified", static_cast<double>(s.loops_inter_verified)},
      {"loops_received", static_cast<double>(s.loops_received)},
      {"loops_resent", static_cast<double>(s.loops_resent)},
      {"descriptors_resent", static_cast<double>(s.descriptors_resent)},
      {"loop_candidates", static_cast<double>(s.candidates)},
      {"cloud_requests_sent", static_cast<double>(s.requests_sent)},
      {"cloud_requests_answered", static_cast<double>(s.requests_answered)},
      {"optimizations", static_cast<double>(s.optimizations)},
      {"reintegrated_keyframes", static_cast<double>(s.reintegrated)},
      {"ground_locks", static_cast<double>(s.ground_locks)},
      {"ground_lock_mean_m", s.ground_locks ? s.ground_lock_sum_m / static_cast<double>(s.ground_locks) : 0.0},
      {"keyframe_ms_mean", s.keyframes ? s.keyframe_ms_total / static_cast<double>(s.keyframes) : 0.0},
      {"keyframe_ms_p50", mapper::Quantile(s.keyframe_ms, 0.5)},
      {"keyframe_ms_p99", mapper::Quantile(s.keyframe_ms, 0.99)},
      {"graph_nodes", static_cast<double>(g.node_count())},
      {"graph_edges", static_cast<double>(g.edge_count())},
      {"graph_vertices_merged", static_cast<double>(g.stats().vertices_merged)},
      {"graph_deltas_waiting", static_cast<double>(g.stats().waiting)},
      {"subgraph_vertices", static_cast<double>(mapper_.subgraph().vertex_count())},
      {"subgraph_deltas", static_cast<double>(mapper_.subgraph().last_seq())},
      {"task_viewpoints", static_cast<double>(own_tasks_.size())},
      {"plans_sent", static_cast<double>(plans_)},
      {"plans_refined", static_cast<double>(plans_refined_)},
      {"plans_escaped", static_cast<double>(plans_escaped_)},
      {"refusals_learnt", static_cast<double>(refusals_)},
      {"loop_waypoints_planned", static_cast<double>(loop_waypoints_)},
      {"planning_ms_total", planning_ms_total_},
      {"team_tasks", static_cast<double>(last_plan_.team_tasks)},
      {"planned_depots", static_cast<double>(last_plan_.depots.size())},
      {"store_records", store_ ? static_cast<double>(store_->count()) : 0.0},
      {"recovered_records", static_cast<double>(recovered_.records)},
      {"recovered_keyframes", static_cast<double>(recovered_.keyframes)},
  };
  for (const auto& [gate, n] : s.refused) c.emplace_back("loops_refused_" + gate, static_cast<double>(n));
  for (const auto& [why, n] : s.rejected) c.emplace_back("rejected " + why, static_cast<double>(n));
  for (const auto& [stage, ms] : s.stage_ms) c.emplace_back("stage_ms " + stage, ms);
  for (const auto& [what, n] : errors_) c.emplace_back("refused_input_" + what, static_cast<double>(n));
  for (const auto& robot : mapper_.config().team) c.emplace_back("tied_" + robot, mapper_.Tied(robot) ? 1.0 : 0.0);
  // How far each peer's subgraph is held here (its deltas applied in order): after a radio cut,
  // what catching up reached.
  for (const auto& robot : mapper_.config().team) {
    if (robot != options_.robot) c.emplace_back("deltas_applied_" + robot, static_cast<double>(mapper_.graph().LastApplied(robot)));
  }
  // What is held here of each robot's keyframes and of the team's loops (a mission's data_lost).
  for (const auto& robot : mapper_.config().team) c.emplace_back("keyframes_held_" + robot, static_cast<double>(mapper_.KeyframesHeld(robot)));
  for (const auto& robot : mapper_.config().team) {
    if (robot != options_.robot) c.emplace_back("descriptors_heard_" + robot, static_cast<double>(mapper_.DescriptorsHeard(robot)));
  }
  c.emplace_back("loops_held", static_cast<double>(mapper_.loop_count()));
  // Each peer's spells of absence here, the latest one's times (-1: not yet): when its silence
  // passed the timeout, when a tick counted it absent, when our allocation shared its tasks out.
  for (const auto& [robot, spells] : absences_.spells()) {
    const explore::Absence& a = spells.back();
    c.emplace_back("absences_" + robot, static_cast<double>(spells.size()));
    c.emplace_back("absent_timeout_s_" + robot, a.timeout_s);
    c.emplace_back("absent_detected_s_" + robot, a.detected_s);
    c.emplace_back("absent_tasks_" + robot, static_cast<double>(a.tasks));
    c.emplace_back("absent_shared_s_" + robot, a.shared_s.value_or(-1.0));
    c.emplace_back("absent_back_s_" + robot, a.back_s.value_or(-1.0));
  }
  std::lock_guard<std::mutex> lock(counters_mutex_);
  counters_ = std::move(c);
}

void MappingNode::PublishTasks(std::int64_t now_ns) {
  // V_task, the best viewpoint per frontier cluster, to every robot at 1 Hz (paper Sec. IV-A).
  if (now_ns < next_tasks_ns_ || mapper_.keyframe_count() == 0) return;
  next_tasks_ns_ = now_ns + 1'000'000'000;
  own_tasks_ = mapper_.UpdateTasks();
  wire::Owned<cairn_team_TaskViewpoints> msg;
  ToWire(options_.robot, explorer_.Unvisited(own_tasks_), explorer_.goal(), mapper_.graph(), *msg, explorer_.Spent());
  if (auto ok = team_.Send(*msg); !ok) Count("send", ok.error());
}

void MappingNode::PublishState(std::int64_t now_ns) {
  // Every tick, for the operator and the orchestrator (the mission ends once no robot has had
  // anything to explore for a while).
  if (!state_) return;
  wire::Owned<cairn_team_RobotState> st;
  (void)wire::SetString(st->header.source, options_.robot);
  st->header.stamp_ns = now_ns;
  const Eigen::Isometry3d T = mapper_.CurrentPose();
  const Eigen::Quaterniond q(T.linear());
  st->T_world_base.position = {T.translation().x(), T.translation().y(), T.translation().z()};
  st->T_world_base.orientation = {q.x(), q.y(), q.z(), q.w()};
  st->keyframe = mapper_.keyframe_count();
  st->mode = mode_;
  const int node = mapper_.graph().NearestConnected(T.translation(), 2.0);
  st->node = node < 0 ? 0xffffffffu : static_cast<std::uint32_t>(node);
  if (auto ok = state_->Write(*st); !ok) Count("state", ok.error());
}

void MappingNode::TakeRefusals(std::int64_t now_ns) {
  // The vehicle stopped at an obstacle the map does not show (not at another robot): the place
  // becomes an obstacle in the map and the graph, and the robot plans again at once.
  if (!blocked_ || now_ns < next_refusal_ns_) return;
  if (auto ok = mapper_.MarkBlocked(); !ok) return Count("refusal", ok.error());
  ++refusals_;
  next_refusal_ns_ = now_ns + 2'000'000'000;
  next_tasks_ns_ = now_ns;  // plan again at this tick
}

void MappingNode::Explore(std::int64_t now_ns) {
  if (!options_.explore || mapper_.keyframe_count() == 0) return;
  explore::TickInput in;
  in.now_s = static_cast<double>(now_ns) * 1e-9;
  in.own_tasks = own_tasks_;
  in.peers = peers_;
  // Each absent peer with when its silence passed the timeout and its last tasks in our frame (a
  // peer not tied to our frame has none we could take).
  std::map<std::string, explore::AbsentPeer> absent;
  for (const std::string& r : mapper_.config().team) {
    const auto heard = heard_ns_.find(r);
    if (r == options_.robot || heard == heard_ns_.end()) continue;  // never heard: not tied either
    if (static_cast<double>(now_ns - heard->second) * 1e-9 <= options_.absent_after_s) continue;
    in.absent.insert(r);
    explore::AbsentPeer& a = absent[r];
    a.timeout_s = static_cast<double>(heard->second) * 1e-9 + options_.absent_after_s;
    const auto T = mapper_.FrameOf(r);
    if (!T) continue;  // not tied: nothing of it to share
    a.tasks.emplace();
    if (const auto report = peers_.find(r); report != peers_.end()) {
      for (const auto& t : report->second.tasks) a.tasks->push_back(*T * t.position);
    }
  }
  if (!planners_) {
    planners_ = std::make_unique<RpcPlanners>(host_.participant(), options_.robot,
                                              RpcPlanners::Instances{options_.allocator, options_.loop_selector, options_.refiner}, std::chrono::seconds(2));
  }
  auto plan = explorer_.Tick(mapper_, in, *planners_);
  absences_.Tick(in.now_s, absent, plan ? &*plan : nullptr);
  if (!plan) return Count("explore", plan.error());
  mapper_.CutEdges(plan->blocked_edges);  // the next tick allocates around them
  planning_ms_total_ += plan->allocate_ms + plan->select_ms + plan->refine_ms;
  last_plan_ = *plan;
  mode_ = plan->path.size() >= 2 ? cairn_team_EXPLORING : plan->idle_reason == "no task left" ? cairn_team_DONE : cairn_team_IDLE;
  if (plan->path.size() < 2) return;
  const std::vector<Eigen::Vector3d> path = explore::InOdometryFrame(mapper_, plan->path);
  wire::Owned<nav_msgs_msg_dds__Path_> msg;
  SetStamp(msg->header.stamp, now_ns);
  wire::SetString(msg->header.frame_id, options_.robot + "/odom");
  auto poses = wire::Resize(msg->poses, static_cast<std::uint32_t>(path.size()));
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Eigen::Vector3d& p = path[i];
    poses[i].pose.position = {p.x(), p.y(), p.z()};
    poses[i].pose.orientation.w = 1;
  }
  if (auto ok = plan_->Write(*msg); !ok) return Count("explore", ok.error());
  plan_id_ = static_cast<std::uint64_t>(now_ns);
  ++plans_;
  plans_refined_ += plan->refined ? 1 : 0;
  plans_escaped_ += plan->escaped_m > 0 ? 1 : 0;
  loop_waypoints_ += plan->loop_waypoints.size();
}

void MappingNode::OnTick(const cairn_clock_Tick& tick) {
  const auto begin = std::chrono::steady_clock::now();
  team_.SetTime(tick.time_ns);
  now_ns_ = tick.time_ns;
  TakeTeam();
  TakeSensors();
  if (options_.explore) TakeRefusals(tick.time_ns);
  Flush();
  const bool tasks_due = tick.time_ns >= next_tasks_ns_;
  PublishTasks(tick.time_ns);
  if (tasks_due) Explore(tick.time_ns);
  PublishTrajectory(tick.time_ns);
  UpdateCounters();
  if (options_.team_mode == mesh::TeamMode::kRelay && tick.lockstep) {
    if (auto ok = team_.EndTick(tick.number); !ok) Count("send", ok.error());
  }
  PublishState(tick.time_ns);
  if (commands_ && tick.lockstep) {
    wire::Owned<cairn_sim_CommandsSent> marker;
    (void)wire::SetString(marker->robot, options_.robot);
    marker->tick = tick.number;
    marker->plan_id = plan_id_;
    if (auto ok = commands_->Write(*marker); !ok) Count("commands marker", ok.error());
  }
  clock_->Ack(tick.number, std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - begin).count());
}

}  // namespace cairn::mapping_service
