#include "team_run.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cairn/place_recognition/scan.hpp"
#include "cairn/wire/cdr.hpp"
#include "cairn/wire/sample.hpp"
#include "convert.hpp"

namespace cairn::evaluation {
namespace {

// f(0) ... f(n - 1) on the cores there are (TBB), in no particular order: each f(k) must touch
// only what is k's.
template <class F>
void EachAtOnce(std::size_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) f(k);
  });
}

// A core message as the mapping service sends it: to team.idl (quantized, compressed), its CDR
// size, and back, as the receiving service would see it.
struct Sent {
  const char* channel;
  Result<std::pair<std::size_t, mapper::Outgoing>> wire;
};

Sent ThroughTheWire(const mapper::Outgoing& m, const std::string& sender) {
  return std::visit(
      [&](const auto& msg) -> Sent {
        using Wire = mapping_service::WireOf<std::decay_t<decltype(msg)>>;
        const char* channel = Wire::channel;
        wire::Owned<typename Wire::type> w;
        if (auto ok = mapping_service::Convert(msg, *w); !ok) return {channel, Error{ok.error()}};
        (void)wire::SetString(w->header.source, sender);  // TeamLink's part
        const auto n = wire::SerializedSize(wire::Reflect<typename Wire::type>::Info(), w.get());
        if (!n) return {channel, Error{n.error()}};
        auto back = mapping_service::FromWire(*w);
        if (!back) return {channel, Error{back.error()}};
        return {channel, std::pair<std::size_t, mapper::Outgoing>{*n, mapper::Outgoing(std::move(*back))}};
      },
      m);
}

// Who a message is for: a request goes to its owner, a reply to its requester, the rest (empty)
// to every other robot.
std::string Destination(const mapper::Outgoing& m) {
  if (const auto* q = std::get_if<mapper::CloudRequest>(&m)) return q->owner;
  if (const auto* q = std::get_if<mapper::SubgraphRequest>(&m)) return q->owner;
  if (const auto* c = std::get_if<mapper::KeyframeCloud>(&m)) return c->requester;
  return {};
}

// What a robot did at a tick (ExplorationStats::states).
std::string TickState(const Result<explore::TickPlan>& plan, const sim::VehicleState& vehicle) {
  if (!plan) return "planning error";
  if (plan->path.size() < 2) return plan->idle_reason.empty() ? "idle" : plan->idle_reason;
  if (vehicle.mode == sim::DriveMode::kBlocked) return vehicle.reason.rfind("robot", 0) == 0 ? "vehicle blocked: robot" : "vehicle blocked: obstacle";
  return plan->backtrack ? "backtracking" : "driving";
}

}  // namespace

std::optional<Eigen::Isometry3d> TeamRun::TruthAt(std::size_t i, double stamp_s) const {
  const auto& samples = truth_[i];
  const auto at = std::lower_bound(samples.begin(), samples.end(), stamp_s - 1e-6, [](const geometry::StampedPose& s, double t) { return s.t < t; });
  if (at == samples.end() || std::abs(at->t - stamp_s) >= 1e-3) return std::nullopt;
  return at->T;
}

bool Productive(const std::string& state) { return state == "driving" || state == "backtracking"; }

std::string ProgressWindow::Judge(double t_s, const Eigen::Vector2d& at, const std::string& state) {
  if (!Productive(state)) {
    stood_.clear();
    return state;
  }
  while (!stood_.empty() && stood_.front().first < t_s - window_s_ - 1e-6) stood_.pop_front();
  const bool full = !stood_.empty() && stood_.front().first <= t_s - window_s_ + 1e-6;
  const bool stuck = full && (at - stood_.front().second).norm() < min_m_;
  stood_.emplace_back(t_s, at);
  return stuck ? "no progress (" + state + ")" : state;
}

sim::World RingWorld() {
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

sim::SimRobotSpec HeadingDriftRobot(const std::string& id, sim::Pose2 start, double yaw_drift_scale) {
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

TeamRun::TeamRun(sim::World world, std::vector<sim::SimRobotSpec> specs, mapper::MapperConfig config, sim::SimConfig sim_config)
    : sim_(std::move(world), sim_config, specs), kf_dist_m_(config.kf_dist_m), kf_yaw_deg_(config.kf_yaw_deg), kf_still_s_(config.kf_still_s) {
  config.team.clear();
  for (const auto& s : specs) config.team.push_back(s.id);
  for (const auto& s : specs) {
    config.T_base_sensor = Eigen::Isometry3d(Eigen::Translation3d(0, 0, s.vehicle.sensor_height_m));
    mappers_.push_back(std::make_unique<mapper::Mapper>(s.id, config));
  }
  truth_.resize(specs.size());
  odometry_.resize(specs.size());
  last_kf_odom_.assign(specs.size(), Eigen::Isometry3d::Identity());
  legs.resize(specs.size());
  tracks_.resize(specs.size());
}

void TeamRun::EnableExploration(explore::ExploreOptions options, double tick_s) {
  explorers_.assign(mappers_.size(), explore::Explorer(options));
  peers_.assign(mappers_.size(), {});
  plans_.assign(mappers_.size(), {});
  plan_ids_.assign(mappers_.size(), 0);
  next_mark_s_.assign(mappers_.size(), 0.0);
  stats_.states.assign(mappers_.size(), {});
  stats_.stretches.assign(mappers_.size(), {});
  last_states_.assign(mappers_.size(), {});
  progress_.assign(mappers_.size(), ProgressWindow());
  tick_s_ = tick_s;
}

void TeamRun::MarkRefusals() {
  // The vehicle stopped at an obstacle (not at another robot): the mapper learns the place, and
  // the robot plans again at once.
  for (std::size_t i = 0; i < mappers_.size(); ++i) {
    const auto& st = sim_.vehicle(i).state();
    if (st.mode != sim::DriveMode::kBlocked || st.reason.rfind("obstacle", 0) != 0 || sim_.time_s() < next_mark_s_[i]) continue;
    if (auto ok = mappers_[i]->MarkBlocked(); !ok) continue;
    ++stats_.refusals;
    next_mark_s_[i] = sim_.time_s() + 2.0;
    next_tick_s_ = sim_.time_s();
  }
}

void TeamRun::ExplorationTick() {
  // V_task to the team, as the service sends it (TaskViewpoints, every robot at once).
  std::vector<std::vector<frontier::Viewpoint>> own(mappers_.size());
  EachAtOnce(mappers_.size(), [&](std::size_t i) {
    if (mappers_[i]->keyframe_count() > 0) own[i] = mappers_[i]->UpdateTasks();
  });
  for (std::size_t i = 0; i < mappers_.size(); ++i) {
    if (mappers_[i]->keyframe_count() == 0) continue;
    wire::Owned<cairn_team_TaskViewpoints> w;
    mapping_service::ToWire(mappers_[i]->robot(), explorers_[i].Unvisited(own[i]), explorers_[i].goal(), mappers_[i]->graph(), *w, explorers_[i].Spent());
    (void)wire::SetString(w->header.source, mappers_[i]->robot());
    const auto n = wire::SerializedSize(wire::Reflect<cairn_team_TaskViewpoints>::Info(), w.get());
    ChannelBytes& c = traffic_["task_viewpoints"];
    ++c.messages;
    c.bytes += n ? *n : 0;
    c.delivered_bytes += (n ? *n : 0) * (mappers_.size() - 1);
    auto report = mapping_service::FromWire(*w, mappers_[i]->robot());
    if (!report) continue;
    if (radio_) {  // through the radio like every other message: delayed, queued behind the clouds
      const std::uint64_t id = ++next_message_;
      const auto now_ns = static_cast<std::int64_t>(std::llround(sim_.time_s() * 1e9));
      const int copies = radio_->Offer({id, mappers_[i]->robot(), "", "task_viewpoints", n ? *n : 0}, now_ns);
      if (copies > 0) reports_in_flight_.emplace(id, ReportInFlight{std::move(*report), copies});
      continue;
    }
    for (std::size_t j = 0; j < mappers_.size(); ++j) {
      if (j != i) peers_[j][mappers_[i]->robot()] = *report;
    }
  }
  bool busy = false;
  TickSnapshot snapshot;
  snapshot.t_s = sim_.time_s();
  std::vector<Result<explore::TickPlan>> plans(mappers_.size(), Error{"no tick"});
  EachAtOnce(mappers_.size(), [&](std::size_t i) {
    explore::TickInput in;
    in.now_s = sim_.time_s();
    in.own_tasks = own[i];
    in.peers = peers_[i];
    plans[i] = explorers_[i].Tick(*mappers_[i], in, planners_);
  });
  for (std::size_t i = 0; i < mappers_.size(); ++i) {
    auto& plan = plans[i];
    const sim::VehicleState& vehicle = sim_.vehicle(i).state();
    const std::string state = progress_[i].Judge(sim_.time_s(), {vehicle.x, vehicle.y}, TickState(plan, vehicle));
    ++stats_.states[i][state];
    last_states_[i] = state;
    auto& runs = stats_.stretches[i];
    if (!Productive(state)) {
      if (!runs.empty() && runs.back().state == state && runs.back().to_s >= sim_.time_s() - tick_s_ - 1e-6) runs.back().to_s = sim_.time_s();
      else runs.push_back({sim_.time_s(), sim_.time_s(), state});
    }
    if (on_tick) {
      snapshot.plans.push_back(plan ? *plan : explore::TickPlan{});
      snapshot.states.push_back(state);
    }
    if (!plan) {
      ++stats_.errors;
      stats_.last_error = mappers_[i]->robot() + ": " + plan.error();
      continue;
    }
    mappers_[i]->CutEdges(plan->blocked_edges);  // the next tick allocates around them
    stats_.replans += plan->replans;
    stats_.spent_found += plan->spent_found.size();
    stats_.spent_heard += plan->spent_heard;
    if (!plan->goal_dropped.empty()) ++stats_.goal_drops[plan->goal_dropped];
    if (!plan->blocked_reason.empty()) ++stats_.blocked_by[plan->blocked_reason + (plan->blocked_edges.empty() ? "" : " (edges cut)")];
    stats_.allocate_ms += plan->allocate_ms;
    stats_.select_ms += plan->select_ms;
    stats_.refine_ms += plan->refine_ms;
    if (plan->path.size() < 2) {
      ++stats_.idle_ticks;
      ++stats_.idle[plan->idle_reason];
      continue;
    }
    busy = true;
    ++stats_.plans;
    stats_.refined += plan->refined ? 1 : 0;
    stats_.kept += plan->kept ? 1 : 0;
    stats_.escaped += plan->escaped_m > 0 ? 1 : 0;
    stats_.loop_waypoints += plan->loop_waypoints.size();
    plans_[i] = explore::InOdometryFrame(*mappers_[i], plan->path);
    plan_ids_[i] = ++path_id_;
  }
  if (on_tick) on_tick(snapshot);
  // Two robots heading for one place (in the first one's frame).
  for (std::size_t i = 0; i < mappers_.size(); ++i) {
    for (std::size_t j = i + 1; j < mappers_.size(); ++j) {
      const auto& gi = explorers_[i].goal();
      const auto& gj = explorers_[j].goal();
      const auto F = mappers_[i]->FrameOf(mappers_[j]->robot());
      if (gi && gj && F && (*gi - *F * *gj).head<2>().norm() < explorers_[i].options().merge_radius_m) ++stats_.shared_goals;
    }
  }
  if (busy || sim_.time_s() < 1.0) last_busy_s_ = sim_.time_s();
}

std::size_t TeamRun::keyframes() const {
  std::size_t n = 0;
  for (const auto& m : mappers_) n += m->keyframe_count();
  return n;
}

bool TeamRun::AllArrived() const {
  for (std::size_t i = 0; i < mappers_.size(); ++i) {
    if (sim_.vehicle(i).state().mode != sim::DriveMode::kArrived || !legs[i].empty()) return false;
  }
  return true;
}

void TeamRun::SetRadio(const radio::LinkConfig& config, std::uint64_t seed) {
  std::vector<std::string> ids;
  for (const auto& m : mappers_) ids.push_back(m->robot());
  radio_ = std::make_unique<radio::RadioModel>(config, ids, seed);
}

Result<void> TeamRun::Deliver(std::size_t from, std::size_t to, const char* channel, const mapper::Outgoing& message) {
  if (deliver && !deliver(from, to, message)) return Ok();
  const Result<void> r = std::visit([&](const auto& msg) { return mappers_[to]->Handle(msg); }, message);
  if (!r) return Error{mappers_[to]->robot() + " refused a " + channel + ": " + r.error()};
  return Ok();
}

Result<void> TeamRun::DeliverToPeers(std::size_t from, const std::vector<std::pair<const char*, mapper::Outgoing>>& messages) {
  if (messages.empty()) return Ok();
  // Each peer takes the messages in the order they were sent, the peers at once (a peer's
  // Handle touches only that peer; the test hook `deliver` may not be safe to call at once). On
  // a refusal, the first in sending order is reported.
  std::vector<std::pair<std::size_t, Result<void>>> refused(mappers_.size(), {messages.size(), Ok()});
  const auto to_peer = [&](std::size_t j) {
    if (j == from) return;
    for (std::size_t k = 0; k < messages.size(); ++k) {
      if (auto ok = Deliver(from, j, messages[k].first, messages[k].second); !ok) {
        refused[j] = {k, std::move(ok)};
        return;
      }
    }
  };
  if (deliver) {
    for (std::size_t j = 0; j < mappers_.size(); ++j) to_peer(j);
  } else {
    EachAtOnce(mappers_.size(), to_peer);
  }
  const auto first = std::min_element(refused.begin(), refused.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return first->first < messages.size() ? std::move(first->second) : Ok();
}

Result<void> TeamRun::Exchange() {
  const auto now_ns = static_cast<std::int64_t>(std::llround(sim_.time_s() * 1e9));
  for (bool any = true; any;) {
    any = false;
    for (std::size_t i = 0; i < mappers_.size(); ++i) {
      std::vector<std::pair<const char*, mapper::Outgoing>> direct;  // without a radio: to every peer at once, below
      for (auto& m : mappers_[i]->TakeOutbox()) {
        any = true;
        Sent sent = ThroughTheWire(m, mappers_[i]->robot());
        if (!sent.wire) return Error{mappers_[i]->robot() + "'s " + sent.channel + " does not go on the wire: " + sent.wire.error()};
        ChannelBytes& c = traffic_[sent.channel];
        ++c.messages;
        c.bytes += sent.wire->first;
        const std::string to = Destination(m);
        c.delivered_bytes += sent.wire->first * (to.empty() ? mappers_.size() - 1 : 1);
        if (!radio_) {
          direct.emplace_back(sent.channel, std::move(sent.wire->second));
          continue;
        }
        const std::uint64_t id = ++next_message_;
        const int copies = radio_->Offer({id, mappers_[i]->robot(), to, sent.channel, sent.wire->first}, now_ns);
        if (copies > 0) in_flight_.emplace(id, InFlight{i, sent.channel, std::move(sent.wire->second), copies});
      }
      if (auto ok = DeliverToPeers(i, direct); !ok) return ok;
    }
    if (!radio_) continue;
    for (std::size_t i = 0; i < mappers_.size(); ++i) {
      const Eigen::Vector3d p = sim_.vehicle(i).T_world_base().translation();
      radio_->SetPosition(mappers_[i]->robot(), {p.x(), p.y(), p.z()});
    }
    for (const radio::Delivery& d : radio_->Advance(now_ns)) {
      const std::size_t to = static_cast<std::size_t>(
          std::find_if(mappers_.begin(), mappers_.end(), [&](const auto& m) { return m->robot() == d.to; }) - mappers_.begin());
      if (auto r = reports_in_flight_.find(d.id); r != reports_in_flight_.end()) {
        if (!d.lost && to < peers_.size()) peers_[to][d.from] = r->second.report;
        if (--r->second.copies <= 0) reports_in_flight_.erase(r);
        continue;
      }
      auto it = in_flight_.find(d.id);
      if (it == in_flight_.end()) continue;
      if (!d.lost && to < mappers_.size()) {
        any = true;  // the receiver may answer at once
        if (auto ok = Deliver(it->second.from, to, it->second.channel, it->second.message); !ok) return ok;
      }
      if (--it->second.copies <= 0) in_flight_.erase(it);
    }
  }
  return Ok();
}

Result<void> TeamRun::Run(double seconds) {
  const double dt = 0.1;
  const bool exploring = !explorers_.empty();
  finished_.clear();
  const double end = sim_.time_s() + seconds;
  while (sim_.time_s() < end - 1e-9) {
    if (exploring && sim_.time_s() + 1e-9 >= next_tick_s_) {
      next_tick_s_ = sim_.time_s() + tick_s_;
      ExplorationTick();
    }
    for (std::size_t i = 0; i < legs.size(); ++i) {
      if (exploring) {
        if (plans_[i].size() >= 2) sim_.FollowInOdometryFrame(i, plans_[i], plan_ids_[i]);  // re-anchored as the odometry drifts
        continue;
      }
      const auto mode = sim_.vehicle(i).state().mode;
      if (legs[i].empty() || (mode != sim::DriveMode::kIdle && mode != sim::DriveMode::kArrived)) continue;
      std::vector<Eigen::Vector2d> path = legs[i].front();  // a path starts where the robot is
      path.insert(path.begin(), Eigen::Vector2d(sim_.vehicle(i).state().x, sim_.vehicle(i).state().y));
      sim_.SetPath(i, std::move(path), ++path_id_);
      legs[i].pop_front();
    }
    sim_.Step(dt);
    if (exploring) MarkRefusals();
    // The robots' scans, then their mappers at once (each mapper is its own: the outcome is
    // the same in any order), then what they made, in robot order.
    struct Keyframing {
      std::size_t robot = 0;
      Eigen::Isometry3d T_odom = Eigen::Isometry3d::Identity();
      place_recognition::OrganizedScan scan;
      Result<bool> made = false;
    };
    std::vector<Keyframing> keyframing;
    for (std::size_t i = 0; i < mappers_.size(); ++i) {
      tracks_[i].push_back({sim_.time_s(), sim_.vehicle(i).T_world_base().translation()});
      const Eigen::Isometry3d T_odom = sim_.odometry(i).T_odom_base();
      const Eigen::Isometry3d d = last_kf_odom_[i].inverse() * T_odom;
      const bool still_long = kf_still_s_ > 0 && !truth_[i].empty() && sim_.time_s() - truth_[i].back().t + 1e-9 >= kf_still_s_;
      if (mappers_[i]->keyframe_count() > 0 && d.translation().norm() < kf_dist_m_ && Eigen::AngleAxisd(d.linear()).angle() < kf_yaw_deg_ * M_PI / 180 && !still_long) {
        continue;  // no keyframe: a scan would change nothing
      }
      keyframing.push_back({i, T_odom, place_recognition::ToOrganizedScan(sim_.TakeScan(i)), false});
    }
    const auto stamp = static_cast<std::int64_t>(std::llround(sim_.time_s() * 1e9));
    EachAtOnce(keyframing.size(), [&](std::size_t k) {
      Keyframing& f = keyframing[k];
      f.made = mappers_[f.robot]->AddScan(stamp, std::move(f.scan), f.T_odom);
    });
    for (const Keyframing& f : keyframing) {
      const std::size_t i = f.robot;
      if (!f.made) return Error{mappers_[i]->robot() + ": " + f.made.error()};
      if (*f.made) {
        last_kf_odom_[i] = f.T_odom;
        truth_[i].push_back({sim_.time_s(), sim_.vehicle(i).T_world_base()});
        odometry_[i].push_back({sim_.time_s(), f.T_odom});
      }
    }
    if (auto ok = Exchange(); !ok) return ok;
    const double t = sim_.time_s();
    if (coverage_.empty() || t + 1e-9 >= coverage_.back().first + 1.0) coverage_.emplace_back(t, sim_.Coverage());
    if (coverage_goal > 0 && sim_.Coverage() >= coverage_goal) {
      if (coverage_.back().first < t) coverage_.emplace_back(t, sim_.Coverage());
      finished_ = "coverage goal";
      break;
    }
    if (exploring && t - last_busy_s_ >= idle_end_s) {
      // The team believes the world explored only when every robot says so: a team that stands
      // for planning errors or unreachable tasks has stalled.
      const std::set<std::string> states(last_states_.begin(), last_states_.end());
      if (states == std::set<std::string>{"no task left"}) {
        finished_ = "no task left";
      } else {
        finished_ = "stalled:";
        for (const auto& s : states) finished_ += (finished_.back() == ':' ? " " : ", ") + s;
      }
      break;
    }
  }
  return Ok();
}

}  // namespace cairn::evaluation
