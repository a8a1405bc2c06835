#include "team_run.hpp"

#include <cmath>
#include <random>

#include "cairn/place_recognition/scan.hpp"
#include "cairn/wire/cdr.hpp"
#include "cairn/wire/sample.hpp"
#include "convert.hpp"

namespace cairn::evaluation {
namespace {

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

// Who a message is for: a request or a reply goes to one robot, the rest to every other.
std::size_t Recipients(const mapper::Outgoing& m, std::size_t team) {
  if (std::holds_alternative<mapper::CloudRequest>(m) || std::holds_alternative<mapper::SubgraphRequest>(m)) return 1;
  if (const auto* c = std::get_if<mapper::KeyframeCloud>(&m); c && !c->requester.empty()) return 1;
  return team - 1;
}

}  // namespace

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

TeamRun::TeamRun(sim::World world, std::vector<sim::SimRobotSpec> specs, mapper::MapperConfig config)
    : sim_(std::move(world), sim::SimConfig{}, specs), kf_dist_m_(config.kf_dist_m), kf_yaw_deg_(config.kf_yaw_deg) {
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

Result<void> TeamRun::Exchange() {
  for (bool any = true; any;) {
    any = false;
    for (std::size_t i = 0; i < mappers_.size(); ++i) {
      for (auto& m : mappers_[i]->TakeOutbox()) {
        any = true;
        const Sent sent = ThroughTheWire(m, mappers_[i]->robot());
        if (!sent.wire) return Error{mappers_[i]->robot() + "'s " + sent.channel + " does not go on the wire: " + sent.wire.error()};
        ChannelBytes& c = traffic_[sent.channel];
        ++c.messages;
        c.bytes += sent.wire->first;
        c.delivered_bytes += sent.wire->first * Recipients(m, mappers_.size());
        for (std::size_t j = 0; j < mappers_.size(); ++j) {
          if (j == i || (deliver && !deliver(i, j, m))) continue;
          const Result<void> r = std::visit([&](const auto& msg) { return mappers_[j]->Handle(msg); }, sent.wire->second);
          if (!r) return Error{mappers_[j]->robot() + " refused a " + sent.channel + ": " + r.error()};
        }
      }
    }
  }
  return Ok();
}

Result<void> TeamRun::Run(double seconds) {
  const double dt = 0.1;
  for (double t = 0; t < seconds; t += dt) {
    for (std::size_t i = 0; i < legs.size(); ++i) {
      const auto mode = sim_.vehicle(i).state().mode;
      if (legs[i].empty() || (mode != sim::DriveMode::kIdle && mode != sim::DriveMode::kArrived)) continue;
      std::vector<Eigen::Vector2d> path = legs[i].front();  // a path starts where the robot is
      path.insert(path.begin(), Eigen::Vector2d(sim_.vehicle(i).state().x, sim_.vehicle(i).state().y));
      sim_.SetPath(i, std::move(path), ++path_id_);
      legs[i].pop_front();
    }
    sim_.Step(dt);
    for (std::size_t i = 0; i < mappers_.size(); ++i) {
      const Eigen::Isometry3d T_odom = sim_.odometry(i).T_odom_base();
      const Eigen::Isometry3d d = last_kf_odom_[i].inverse() * T_odom;
      if (mappers_[i]->keyframe_count() > 0 && d.translation().norm() < kf_dist_m_ && Eigen::AngleAxisd(d.linear()).angle() < kf_yaw_deg_ * M_PI / 180) {
        continue;  // no keyframe: a scan would change nothing
      }
      const auto stamp = static_cast<std::int64_t>(std::llround(sim_.time_s() * 1e9));
      const auto made = mappers_[i]->AddScan(stamp, place_recognition::ToOrganizedScan(sim_.TakeScan(i)), T_odom);
      if (!made) return Error{mappers_[i]->robot() + ": " + made.error()};
      if (*made) {
        last_kf_odom_[i] = T_odom;
        truth_[i].push_back({sim_.time_s(), sim_.vehicle(i).T_world_base()});
        odometry_[i].push_back({sim_.time_s(), T_odom});
      }
    }
    if (auto ok = Exchange(); !ok) return ok;
  }
  return Ok();
}

}  // namespace cairn::evaluation
