#include "convert.hpp"

#include <cmath>
#include <unordered_map>

#include "cairn/wire/sample.hpp"

namespace cairn::loop_selector_service {
namespace {

std::string N(std::size_t v) { return std::to_string(v); }

Result<Eigen::Isometry3d> ToPose(const geometry_msgs_msg_dds__Pose_& p, const std::string& field) {
  const Eigen::Vector3d t(p.position.x, p.position.y, p.position.z);
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  if (!t.allFinite() || !q.coeffs().allFinite()) return Error{field + ": not finite"};
  if (std::abs(q.norm() - 1.0) > 1e-3) return Error{field + ".orientation: not a unit quaternion"};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

Result<geometry::Matrix6d> ToCovariance(const double (&upper)[21], const std::string& field) {
  for (double v : upper) {
    if (!std::isfinite(v)) return Error{field + ": not finite"};
  }
  return geometry::FromUpperTriangle(upper);
}

geometry_msgs_msg_dds__Point_ ToPoint(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

Result<Call> FromRequest(const cairn_planning_SelectLoopsRequest& q) {
  Call c;
  loop_selector::PredictedPose start;
  auto T0 = ToPose(q.start, "start");
  if (!T0) return Error{T0.error()};
  start.T_world_body = *T0;
  auto S0 = ToCovariance(q.start_covariance, "start_covariance");
  if (!S0) return Error{S0.error()};
  start.covariance = *S0;
  const auto increments = wire::Elements(q.increments);
  if (increments.size() > kMaxIncrements) return Error{"increments: " + N(increments.size()) + " exceed " + N(kMaxIncrements)};
  std::vector<geometry::Vector6d> omega;
  std::vector<geometry::Matrix6d> noise;
  for (std::size_t n = 0; n < increments.size(); ++n) {
    geometry::Vector6d w;
    for (int i = 0; i < 6; ++i) w(i) = increments[n].omega[i];
    if (!w.allFinite()) return Error{"increments[" + N(n) + "].omega: not finite"};
    auto Q = ToCovariance(increments[n].noise, "increments[" + N(n) + "].noise");
    if (!Q) return Error{Q.error()};
    omega.push_back(w);
    noise.push_back(*Q);
  }
  c.predicted = loop_selector::Propagate(start, omega, noise);
  const auto peers = wire::Elements(q.peers);
  if (peers.size() > kMaxPeers) return Error{"peers: " + N(peers.size()) + " exceed " + N(kMaxPeers)};
  std::unordered_map<std::string, std::uint32_t> index_of;
  auto robot_index = [&](const std::string& name) {
    const auto [it, added] = index_of.try_emplace(name, static_cast<std::uint32_t>(c.robot_names.size()));
    if (added) c.robot_names.push_back(name);
    return it->second;
  };
  for (std::size_t i = 0; i < peers.size(); ++i) {
    const std::string field = "peers[" + N(i) + "]";
    loop_selector::PeerKeyframe m;
    const std::string name(wire::View(peers[i].robot));
    if (name.empty()) return Error{field + ".robot: empty"};
    if (name == std::string(wire::View(q.robot))) return Error{field + ".robot: '" + name + "' is the requesting robot itself"};
    m.robot = robot_index(name);
    m.keyframe = peers[i].keyframe;
    auto T = ToPose(peers[i].pose, field + ".pose");
    if (!T) return Error{T.error()};
    m.T_world_body = *T;
    auto C = ToCovariance(peers[i].covariance, field + ".covariance");
    if (!C) return Error{C.error()};
    m.covariance = *C;
    c.peers.push_back(m);
  }
  std::unordered_map<std::uint64_t, Eigen::Vector3d> position_of;  // (robot, keyframe) -> position
  auto key = [](std::uint32_t robot, std::uint64_t keyframe) { return (static_cast<std::uint64_t>(robot) << 40) ^ keyframe; };
  for (const auto& m : c.peers) position_of[key(m.robot, m.keyframe)] = m.T_world_body.translation();
  if (wire::Elements(q.cooldown).size() > kMaxPeers) return Error{"cooldown: more than " + N(kMaxPeers) + " entries"};
  for (const auto& e : wire::Elements(q.cooldown)) {
    loop_selector::RecentLoop r;
    r.robot = robot_index(std::string(wire::View(e.robot)));
    r.keyframe = e.keyframe;
    r.stamp = static_cast<double>(e.closed_ns) * 1e-9;
    r.position = Eigen::Vector3d::Constant(std::nan(""));  // identity gate, and the radius gate when the keyframe is known
    if (const auto it = position_of.find(key(r.robot, r.keyframe)); it != position_of.end()) r.position = it->second;
    c.recent.push_back(r);
  }
  for (const auto& p : wire::Elements(q.global_path)) {
    const Eigen::Vector3d v(p.x, p.y, p.z);
    if (!v.allFinite()) return Error{"global_path: a point is not finite"};
    c.global_path.push_back(v);
  }
  c.region.centre = Eigen::Vector2d(q.region_center.x, q.region_center.y);
  c.region.half_size_m = q.region_half_extent_m;
  auto R = ToCovariance(q.measurement_noise, "measurement_noise");
  if (!R) return Error{R.error()};
  c.options.measurement_noise = *R;
  c.options.gamma_d = q.gamma_d;
  c.options.top_k = q.top_k;
  if (!std::isfinite(q.min_utility) || q.min_utility < 0) return Error{"min_utility: must be finite and >= 0"};
  c.options.min_utility = q.min_utility;
  if (!std::isfinite(q.cooldown_s) || q.cooldown_s < 0) return Error{"cooldown_s: must be finite and >= 0"};
  c.options.cooldown_s = q.cooldown_s;
  c.now_s = static_cast<double>(q.now_ns) * 1e-9;
  return c;
}

Result<void> Serve(const Call& c, cairn_planning_SelectLoopsReply& r) {
  auto s = loop_selector::SelectLoops(c.predicted, c.peers, c.region, c.recent, c.now_s, c.options);
  if (!s) return Error{s.error()};
  auto out = wire::Resize(r.selected, static_cast<std::uint32_t>(s->selected.size()));
  for (std::size_t i = 0; i < s->selected.size(); ++i) {
    const auto& sel = s->selected[i];
    out[i].predicted_index = static_cast<std::uint32_t>(sel.predicted);
    if (!wire::SetString(out[i].robot, c.robot_names[sel.robot])) return Error{"robot name too long: " + c.robot_names[sel.robot]};
    out[i].keyframe = static_cast<std::uint32_t>(sel.keyframe);
    for (const auto& m : c.peers) {
      if (m.robot == sel.robot && m.keyframe == sel.keyframe) out[i].position = ToPoint(m.T_world_body.translation());
    }
    out[i].utility = sel.utility;
    out[i].log_det_s = sel.log_det_s;
    out[i].distance_m = sel.distance_m;
  }
  const auto crossings = loop_selector::BoundaryIntersections(c.global_path, c.region);
  auto b = wire::Resize(r.boundary_intersections, static_cast<std::uint32_t>(crossings.size()));
  for (std::size_t i = 0; i < crossings.size(); ++i) b[i] = ToPoint(crossings[i]);
  r.candidates_considered = static_cast<std::uint32_t>(s->in_region - s->gated);
  return Ok();
}

}  // namespace cairn::loop_selector_service
