#include "cairn/mapper/mapper.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "cairn/place_recognition/sga.hpp"
#include "cairn/registration/cloud.hpp"

namespace cairn::mapper {
namespace {

using pose_graph::EdgeKind;
using pose_graph::NodeId;

constexpr std::size_t kPreparedCache = 64;   ///< own keyframes kept ready for GICP
constexpr std::size_t kPeerCloudCache = 256; ///< broadcast peer clouds kept (dense mode)

std::vector<Eigen::Vector3f> AsFloat(const registration::Points& p) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(p.size());
  for (const auto& q : p) out.push_back(q.cast<float>());
  return out;
}

registration::Points AsDouble(const std::vector<Eigen::Vector3f>& p) {
  registration::Points out;
  out.reserve(p.size());
  for (const auto& q : p) out.push_back(q.cast<double>());
  return out;
}

geometry::Matrix6d Diagonal(double sigma_t, double sigma_r) {
  geometry::Vector6d d;
  d << sigma_t, sigma_t, sigma_t, sigma_r, sigma_r, sigma_r;
  return d.cwiseAbs2().asDiagonal();
}

std::string CheckIsometry(const Eigen::Isometry3d& T, const char* name) {
  if (!T.matrix().allFinite()) return std::string(name) + " is not finite";
  if (!(T.linear() * T.linear().transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) return std::string(name) + " is not a rotation";
  return {};
}

/// The nearest rigid transform (inputs pass a 1e-6 check; the pose graph wants rotations exact).
Eigen::Isometry3d Normalized(const Eigen::Isometry3d& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  out.translation() = T.translation();
  return out;
}

int Find(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
  return x;
}

topo::EdgeCheck EdgeCheckerFor(const topo::VoxelMap& map, const collision::RobotShape& robot) {
  return [&map, robot](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    // Only what this robot has seen can refuse an edge: its occupied voxels along the segment.
    const double r = robot.radius_m;
    const Eigen::Vector3d lo = a.cwiseMin(b) - Eigen::Vector3d(r, r, 0), hi = a.cwiseMax(b) + Eigen::Vector3d(r, r, robot.height_m);
    const collision::Occupancy occ = map.Occupied(lo, hi);
    bool any = false;
    for (std::uint8_t byte : occ.bits) any |= byte != 0;
    if (!any) return true;
    return collision::SegmentFree(occ, robot, a, b);
  };
}

}  // namespace

std::vector<Eigen::Vector3f> MapCloud(const registration::Points& returns, const MapperConfig& config) {
  return AsFloat(registration::VoxelDownsample(returns, config.map_cloud_voxel_m));
}

std::vector<Eigen::Vector3f> LoopCloud(const std::vector<Eigen::Vector3f>& map_cloud, const MapperConfig& config) {
  return AsFloat(registration::VoxelDownsample(AsDouble(map_cloud), config.cloud_voxel_m));
}

std::vector<Eigen::Isometry3d> UntiedGuesses(double yaw_rad, const MapperConfig& config) {
  std::vector<Eigen::Isometry3d> guesses(1, Eigen::Isometry3d::Identity());
  if (!std::isfinite(yaw_rad)) return guesses;
  guesses[0].linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (config.flip_untied_yaw) {
    guesses.push_back(Eigen::Isometry3d::Identity());
    guesses[1].linear() = Eigen::AngleAxisd(yaw_rad + M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  return guesses;
}

void SetVehicleLimits(MapperConfig& config, double max_step_m, double max_slope_deg, double radius_m, double height_m) {
  // Ground heights are the means of the hits in 0.2 m cells: a step the vehicle cannot climb
  // shows across the cell that straddles it as two half steps, so the step test takes half the
  // vehicle's step (urban-S, 120 s: 39 refusals instead of 59, coverage 54 % instead of 49 %).
  config.traversability.max_step_m = 0.5 * max_step_m;
  config.traversability.max_slope_deg = max_slope_deg;
  config.traversability.robot_height_m = height_m;
  config.subgraph.robot = {radius_m, height_m, max_step_m + config.map.resolution_m};
}

Mapper::Mapper(std::string robot, MapperConfig config)
    : robot_(std::move(robot)),
      config_(std::move(config)),
      method_(place_recognition::MakeDescriptor(config_.descriptor)),
      optimizer_(config_.pgo),
      map_(config_.map),
      builder_(config_.subgraph),
      fused_(config_.fusion) {
  if (!method_) method_ = place_recognition::MakeDescriptor("sga");
  db_ = std::make_unique<place_recognition::PlaceDatabase>(*method_);
  const auto it = std::find(config_.team.begin(), config_.team.end(), robot_);
  if (it == config_.team.end()) {
    config_.team.push_back(robot_);
    self_ = static_cast<int>(config_.team.size()) - 1;
  } else {
    self_ = static_cast<int>(it - config_.team.begin());
  }
  tied_.assign(config_.team.size(), 0);
  tied_[static_cast<std::size_t>(self_)] = 1;
  start_tied_.assign(config_.team.size(), 0);
}

Mapper::~Mapper() = default;

Result<int> Mapper::Sender(const std::string& robot, const char* what) {
  auto i = Index(robot);
  if (!i.ok()) {
    Reject("unknown robot");
    return Error{std::string(what) + ": " + i.error()};
  }
  return i;
}

Result<int> Mapper::Index(const std::string& robot) const {
  const auto it = std::find(config_.team.begin(), config_.team.end(), robot);
  if (it == config_.team.end()) return Error{"unknown robot '" + robot + "'"};
  return static_cast<int>(it - config_.team.begin());
}

bool Mapper::Tied(const std::string& robot) const {
  const auto i = Index(robot);
  return i.ok() && tied_[static_cast<std::size_t>(*i)];
}

std::optional<Eigen::Isometry3d> Mapper::LatestPose(const std::string& robot) const {
  if (robot == robot_) return CurrentPose();
  const auto i = Index(robot);
  if (!i.ok() || !Tied(robot)) return std::nullopt;
  const auto p = peers_.find(*i);
  if (p == peers_.end() || p->second.odometry.empty()) return std::nullopt;
  return Estimate(*i, p->second.odometry.rbegin()->first);
}

std::optional<Eigen::Isometry3d> Mapper::FrameOf(const std::string& robot) const {
  if (robot == robot_) return Eigen::Isometry3d::Identity();
  const auto i = Index(robot);
  if (!i.ok() || !Tied(robot)) return std::nullopt;
  // Our estimate of its first keyframe, composed with where its odometry put that keyframe.
  const auto p = peers_.find(*i);
  const auto T_world_first = Estimate(*i, 0);
  if (p == peers_.end() || !T_world_first) return std::nullopt;
  const auto first = p->second.odometry.find(0);
  if (first == p->second.odometry.end()) return std::nullopt;
  return Eigen::Isometry3d(*T_world_first * first->second.T_odom_keyframe.inverse());
}

std::optional<Eigen::Isometry3d> Mapper::Estimate(int robot, std::uint32_t keyframe) const {
  const auto& nodes = optimizer_.graph().nodes;
  const auto it = nodes.find(Node(robot, keyframe));
  if (it == nodes.end()) return std::nullopt;
  return it->second;
}

geometry::Matrix6d Mapper::OdometryCovariance(const Eigen::Isometry3d& T_prev_kf) const {
  const double d = T_prev_kf.translation().norm();
  geometry::Vector6d s;
  s << config_.odom_sigma_floor_m + config_.odom_sigma_xy_per_m * d, config_.odom_sigma_floor_m + config_.odom_sigma_xy_per_m * d,
      config_.odom_sigma_floor_m + config_.odom_sigma_z_per_m * d, config_.odom_sigma_roll_pitch, config_.odom_sigma_roll_pitch,
      1e-3 + config_.odom_sigma_yaw_per_m * d;
  return s.cwiseAbs2().asDiagonal();
}

namespace {

// Adds the wall time of its scope to a MapperStats stage.
class StageTimer {
 public:
  StageTimer(MapperStats& stats, const char* stage) : stats_(stats), stage_(stage), t0_(std::chrono::steady_clock::now()) {}
  ~StageTimer() {
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
    stats_.stage_ms[stage_] += ms;
    double& max = stats_.stage_max_ms[stage_];
    max = std::max(max, ms);
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  MapperStats& stats_;
  const char* stage_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace

double Quantile(std::vector<float> values, double q) {
  if (values.empty()) return 0;
  const auto n = static_cast<double>(values.size());
  const auto k = static_cast<std::size_t>(std::clamp(std::ceil(q * n) - 1, 0.0, n - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

template <class T>
void Mapper::Check(const Result<T>& r) {
  if (!r.ok()) Reject("pose graph: " + r.error());  // inputs are checked before: a bug, counted, never a crash
}

void Mapper::Send(Outgoing m) {
  if (!replaying_) outbox_.push_back(std::move(m));
}

std::vector<Outgoing> Mapper::TakeOutbox() { return std::exchange(outbox_, {}); }
std::vector<Record> Mapper::TakeRecords() { return std::exchange(records_, {}); }

Result<bool> Mapper::AddScan(std::int64_t stamp_ns, const place_recognition::OrganizedScan& scan, const Eigen::Isometry3d& T_odom_base) {
  if (auto e = CheckIsometry(T_odom_base, "odometry pose"); !e.empty()) {
    Reject("bad odometry pose");
    return Error{e};
  }
  if (stamp_ns <= last_stamp_ns_) {
    Reject("stamp not increasing");
    return Error{"scan stamp " + std::to_string(stamp_ns) + " ns is not after the previous one (" + std::to_string(last_stamp_ns_) + " ns)"};
  }
  if (auto v = place_recognition::Validate(scan); !v.ok()) {
    Reject("bad scan");
    return Error{"scan: " + v.error()};
  }
  const registration::SanitizeResult clean = registration::Sanitize(scan.xyz, config_.min_range_m, config_.max_range_m);
  if (clean.points.size() < 100) {
    Reject("empty scan");
    return Error{"scan: " + std::to_string(clean.points.size()) + " usable points (at least 100 needed)"};
  }
  ++stats_.scans;
  last_stamp_ns_ = stamp_ns;
  T_odom_now_ = Normalized(T_odom_base);
  if (!own_.empty()) {
    const Eigen::Isometry3d d = T_odom_last_kf_.inverse() * T_odom_now_;
    const double yaw = std::abs(Eigen::AngleAxisd(d.linear()).angle()) * 180.0 / M_PI;
    const bool still_long = config_.kf_still_s > 0 && static_cast<double>(stamp_ns - own_.back().odometry.stamp_ns) * 1e-9 >= config_.kf_still_s;
    if (d.translation().norm() < config_.kf_dist_m && yaw < config_.kf_yaw_deg && !still_long) return false;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<StageTimer> scan_stage(std::in_place, stats_, "keyframe scan");
  OwnKeyframe kf;
  kf.odometry.robot = robot_;
  kf.odometry.keyframe = static_cast<std::uint32_t>(own_.size());
  kf.odometry.stamp_ns = stamp_ns;
  kf.odometry.T_odom_keyframe = T_odom_now_;
  kf.map_cloud = MapCloud(clean.points, config_);
  kf.odometry.T_previous_keyframe = own_.empty() ? Eigen::Isometry3d::Identity() : GroundLocked(Normalized(T_odom_last_kf_.inverse() * T_odom_now_), kf.map_cloud);
  kf.odometry.covariance = OdometryCovariance(kf.odometry.T_previous_keyframe);
  kf.descriptor = method_->Describe(scan);
  kf.cloud = LoopCloud(kf.map_cloud, config_);  // as a replay makes it
  records_.push_back(kf.odometry);
  records_.push_back(KeyframeDescriptor{robot_, kf.odometry.keyframe, kf.descriptor});
  records_.push_back(KeyframeCloud{robot_, "", kf.odometry.keyframe, 0, config_.map_cloud_voxel_m, kf.map_cloud});
  Send(kf.odometry);
  // Dense baseline: the cloud goes ahead of the descriptor, so that a peer's match finds it.
  if (config_.dense_baseline) Send(KeyframeCloud{robot_, "", kf.odometry.keyframe, 0, config_.cloud_voxel_m, kf.cloud});
  if (config_.loop_closure) Send(KeyframeDescriptor{robot_, kf.odometry.keyframe, kf.descriptor});
  scan_stage.reset();
  AddKeyframe(std::move(kf), false);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  stats_.keyframe_ms_total += ms;
  stats_.keyframe_ms_max = std::max(stats_.keyframe_ms_max, ms);
  stats_.keyframe_ms.push_back(static_cast<float>(ms));
  return true;
}

void Mapper::AddKeyframe(OwnKeyframe kf, bool replaying) {
  const std::uint32_t id = kf.odometry.keyframe;
  T_odom_last_kf_ = kf.odometry.T_odom_keyframe;
  T_odom_now_ = kf.odometry.T_odom_keyframe;
  last_stamp_ns_ = std::max(last_stamp_ns_, kf.odometry.stamp_ns);
  ++stats_.keyframes;
  // The replicated pose graph: the first keyframe holds the world frame, our odometry's.
  if (id == 0) {
    Check(optimizer_.AddNode(Node(self_, 0), kf.odometry.T_odom_keyframe));
    Check(optimizer_.AddEdge({Node(self_, 0), Node(self_, 0), Eigen::Isometry3d::Identity(), Diagonal(1e-3, 1e-4).inverse(), EdgeKind::kPrior}));
    for (const auto& [peer, state] : peers_) TieStart(peer);
  } else {
    const Eigen::Isometry3d T_world_prev = *Estimate(self_, id - 1);
    Check(optimizer_.AddNode(Node(self_, id), T_world_prev * kf.odometry.T_previous_keyframe));
    Check(optimizer_.AddEdge({Node(self_, id - 1), Node(self_, id), kf.odometry.T_previous_keyframe, kf.odometry.covariance.inverse(), EdgeKind::kOdometry}));
  }
  AddGravity(self_, kf.odometry);
  (void)db_->Add(kf.descriptor, {static_cast<std::uint32_t>(self_), id, kf.odometry.stamp_ns * 1e-9});
  // Tied peers standing in the scan are not obstacles.
  for (const auto& [peer, state] : peers_) {
    if (state.odometry.empty() || !Tied(config_.team[static_cast<std::size_t>(peer)])) continue;
    if (const auto T = Estimate(peer, state.odometry.rbegin()->first)) {
      kf.exclusions.push_back({T->translation() - Eigen::Vector3d(0, 0, 0.2), config_.peer_exclusion_radius_m, 2.0});
    }
  }
  own_.push_back(std::move(kf));
  OwnKeyframe& k = own_.back();
  {
    StageTimer stage(stats_, "integrate");
    Integrate(k, *Estimate(self_, id) * config_.T_base_sensor, +1);
  }
  if (!replaying) TryIntraLoop(id);
  if (dirty_) {
    Optimize();  // re-places what moved
  } else {
    Reintegrate();  // keyframes corrected earlier that came back into range
  }
  UpdateLocalMap(id, replaying);
  RetryPending();
}

void Mapper::Integrate(OwnKeyframe& kf, const Eigen::Isometry3d& T_world_sensor, int weight) {
  map_.Integrate(kf.map_cloud, T_world_sensor, weight, kf.exclusions);
  // Laid ground is derived from the stored cloud each time (0.9-2.6 ms for a full VLP-16 scan,
  // against 5-9 ms for its rays; kept, it would be 0.25-0.45 MB a keyframe), so a replay and a
  // re-placed keyframe lay the same.
  map_.AddLaidGround(topo::GroundBetweenRings(kf.map_cloud, config_.T_base_sensor, config_.ring_ground), T_world_sensor, weight);
  const Eigen::Isometry3d T_world_base = T_world_sensor * config_.T_base_sensor.inverse();
  map_.AddFootprint(T_world_base.translation(), config_.subgraph.robot.radius_m + 0.15, weight);
  if (weight > 0) kf.T_world_sensor_integrated = T_world_sensor;
}

Eigen::Isometry3d Mapper::GroundLocked(const Eigen::Isometry3d& increment, const std::vector<Eigen::Vector3f>& cloud_sensor) {
  if (!config_.ground_lock.enabled || !grid_ || own_.empty()) return increment;
  const Eigen::Isometry3d T_world_prev = *Estimate(self_, own_.back().odometry.keyframe);
  const Eigen::Isometry3d T_world_base = T_world_prev * increment;
  const Eigen::Isometry3f T_world_sensor = (T_world_base * config_.T_base_sensor).cast<float>();
  std::vector<Eigen::Vector3f> points;
  points.reserve(cloud_sensor.size());
  for (const Eigen::Vector3f& p : cloud_sensor) points.push_back(T_world_sensor * p);
  const auto dz = topo::GroundOffset(*grid_, points, T_world_base.translation(), config_.ground_lock);
  if (!dz) return increment;
  ++stats_.ground_locks;
  stats_.ground_lock_sum_m += std::abs(*dz);
  Eigen::Isometry3d locked = T_world_base;
  locked.translation().z() += *dz;
  return Normalized(T_world_prev.inverse() * locked);
}

void Mapper::UpdateLocalMap(std::uint32_t keyframe, bool replaying) {
  const Eigen::Isometry3d T_world_base = *Estimate(self_, keyframe);
  const double half = 0.5 * config_.subgraph.horizon_m + config_.subgraph.edge_max_m + 1.0;
  const Eigen::Vector2d c = T_world_base.translation().head<2>();
  std::vector<Eigen::Vector2d> seeds;
  for (std::size_t i = own_.size(); i-- > 0 && seeds.size() < 50;) {
    if (const auto T = Estimate(self_, static_cast<std::uint32_t>(i))) seeds.push_back(T->translation().head<2>());
  }
  {
    StageTimer stage(stats_, "traversability");
    grid_ = topo::ComputeTraversability(map_, c - Eigen::Vector2d::Constant(half), c + Eigen::Vector2d::Constant(half),
                                        T_world_base.translation().z(), config_.traversability, seeds);
    UpdateExplored();
  }
  if (replaying) return;  // the stored deltas rebuild the graph
  StageTimer stage(stats_, "subgraph");
  const auto own_pose = [&](std::uint32_t k) { return Estimate(self_, k); };
  topo::SubgraphDelta delta = builder_.Update(keyframe, T_world_base, map_, *grid_, own_pose);
  if (delta.empty()) return;
  fused_.Offer(robot_, delta, Anchors(), EdgeChecker());
  own_deltas_.push_back(delta);
  records_.push_back(SubgraphUpdate{robot_, delta});
  Send(SubgraphUpdate{robot_, std::move(delta)});
}

void Mapper::UpdateExplored() {
  explored_.clear();
  if (!grid_ || config_.explored_radius_m <= 0) return;
  const topo::TraversabilityGrid& g = *grid_;
  explored_.assign(g.labels.size(), 0);
  const double R = config_.explored_radius_m;
  const Eigen::Vector2d lo = g.origin - Eigen::Vector2d::Constant(R), hi = g.origin + Eigen::Vector2d(g.nx, g.ny) * g.resolution_m + Eigen::Vector2d::Constant(R);
  const int r = static_cast<int>(std::ceil(R / g.resolution_m));
  const double r2 = (R / g.resolution_m) * (R / g.resolution_m);
  // Each keyframe's disc, row by row (keyframes a metre apart paint mostly the same cells: a
  // keyframe within a tenth of the radius of the last one painted adds little and is skipped).
  // With the peers' seen unknown closed (FrontierConfig::peer_explored_unknown_open off, the only
  // reader of kSeenByPeer), a peer's keyframe also marks what it saw: the cells of its disc in its
  // line of sight over our grid (rays stopped by an obstacle cell; unknown cells let them through,
  // as between a LiDAR's rings seen from afar). Ours come last: ground we came near ourselves is
  // ours to judge.
  const bool mark_seen = !config_.frontier.peer_explored_unknown_open;
  std::vector<Eigen::Vector2d> ray_steps;  // a cell along each ray, every ~cell at the rim
  if (mark_seen) {
    const int rays = static_cast<int>(std::ceil(2 * M_PI * R / g.resolution_m));
    for (int i = 0; i < rays; ++i) ray_steps.push_back(g.resolution_m * Eigen::Vector2d(std::cos(2 * M_PI * i / rays), std::sin(2 * M_PI * i / rays)));
  }
  const int steps = static_cast<int>(std::floor(R / g.resolution_m));
  const auto paint = [&](const std::string& robot, bool peer) {
    std::optional<Eigen::Vector2d> last;
    for (const KeyframePose& k : KeyframePoses(robot)) {
      const Eigen::Vector2d p = k.T_world_base.translation().head<2>();
      if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
      if (last && (*last - p).norm() < 0.1 * R) continue;
      last = p;
      const Eigen::Vector2i c = g.CellOf(p);
      for (int dy = -r; dy <= r; ++dy) {
        const int y = c.y() + dy;
        if (y < 0 || y >= g.ny) continue;
        const int w = static_cast<int>(std::floor(std::sqrt(std::max(0.0, r2 - dy * dy))));
        const int x0 = std::max(0, c.x() - w), x1 = std::min(g.nx - 1, c.x() + w);
        if (x0 > x1) continue;
        const auto row = explored_.begin() + static_cast<std::ptrdiff_t>(g.Index(x0, y)), end = row + (x1 - x0 + 1);
        if (peer) {
          std::replace(row, end, frontier::kUnexplored, frontier::kExplored);  // what a peer saw stays marked
        } else {
          std::fill(row, end, frontier::kExplored);
        }
      }
      if (!peer || !mark_seen) continue;
      for (const Eigen::Vector2d& step : ray_steps) {
        for (int j = 0; j <= steps; ++j) {
          const Eigen::Vector2i q = g.CellOf(p + j * step);
          if (!g.Inside(q.x(), q.y())) continue;  // a keyframe off the grid's edge looks in
          if (g.Label(q.x(), q.y()) == topo::CellLabel::kObstacle) break;
          char& e = explored_[g.Index(q.x(), q.y())];
          if (e != frontier::kUnexplored) e = frontier::kSeenByPeer;  // in the disc (a ray's last cell may lie past its rim)
        }
      }
    }
  };
  for (std::size_t i = 0; i < config_.team.size(); ++i) {
    if (static_cast<int>(i) != self_ && Tied(config_.team[i])) paint(config_.team[i], true);
  }
  paint(robot_, false);
}

Result<void> Mapper::MarkBlocked() {
  if (own_.empty()) return Error{"blocked: no keyframe yet"};
  constexpr double kDisc = 0.2, kGap = 0.15;
  const double ahead_m = config_.subgraph.robot.radius_m + kGap + kDisc, radius_m = kDisc;
  const Eigen::Isometry3d T = CurrentPose();
  Eigen::Vector3d forward = T.linear().col(0);
  forward.z() = 0;
  if (forward.norm() < 1e-6) return Error{"blocked: the robot faces straight up or down"};
  // The bumper says "ahead", not where across the front: the front quarter is marked (three
  // discs, straight on and 35 degrees either side), so the next plan turns away instead of trying
  // the same obstacle a hand's width off.
  const double res = config_.map.resolution_m;
  for (const double bearing : {0.0, 0.61, -0.61}) {
    const Eigen::Vector3d dir = Eigen::AngleAxisd(bearing, Eigen::Vector3d::UnitZ()) * forward.normalized();
    const Eigen::Vector3d at = T.translation() + ahead_m * dir;
    // Hits from above the body's clearance (what the graph's FCL check sees) to its height (what
    // the traversability's obstacle band sees).
    for (double z = config_.subgraph.robot.ground_clearance_m + 0.5 * res; z < config_.traversability.robot_height_m; z += res) {
      map_.MarkOccupied(at + Eigen::Vector3d(0, 0, z), radius_m);
    }
  }
  ++stats_.blocked_marks;
  UpdateLocalMap(own_.back().odometry.keyframe, false);
  return Ok();
}

std::size_t Mapper::CutEdges(const std::vector<std::pair<int, int>>& edges) {
  std::size_t cut = 0;
  for (const auto& [a, b] : edges) cut += fused_.Cut(a, b) ? 1 : 0;
  return cut;
}

namespace {
constexpr double kLever = 10.0;  // [m]: a keyframe's turn counts as the shift it gives a point this far
}  // namespace

void Mapper::Reintegrate() {
  // Keyframes a correction moved, near the robot: their rays re-placed in the map. Farther ones
  // wait until the robot comes back (their map is not looked at before).
  if (own_.empty()) return;
  StageTimer stage(stats_, "reintegrate");
  std::vector<Moved> moved = Misplaced();
  if (config_.reintegrate_max > 0 && moved.size() > static_cast<std::size_t>(config_.reintegrate_max)) {
    const auto n = static_cast<std::ptrdiff_t>(config_.reintegrate_max);
    std::partial_sort(moved.begin(), moved.begin() + n, moved.end(), [](const Moved& a, const Moved& b) {
      return a.error_m > b.error_m || (a.error_m == b.error_m && a.index < b.index);
    });
    moved.resize(static_cast<std::size_t>(n));
    stats_.reintegrate_deferred += 1;
  }
  for (const Moved& m : moved) {
    OwnKeyframe& kf = own_[m.index];
    Integrate(kf, kf.T_world_sensor_integrated, -1);
    Integrate(kf, m.T_world_sensor, +1);
    ++stats_.reintegrated;
  }
  stats_.reintegrate_most = std::max(stats_.reintegrate_most, moved.size());
}

std::vector<Mapper::Moved> Mapper::Misplaced() const {
  std::vector<Moved> moved;
  if (own_.empty()) return moved;
  const Eigen::Vector3d here = Estimate(self_, own_.back().odometry.keyframe)->translation();
  for (std::size_t i = 0; i < own_.size(); ++i) {
    const OwnKeyframe& kf = own_[i];
    const auto T_base = Estimate(self_, kf.odometry.keyframe);
    if (!T_base || (T_base->translation() - here).norm() > config_.reintegrate_radius_m) continue;
    const Eigen::Isometry3d T = *T_base * config_.T_base_sensor;
    const geometry::PoseError e = geometry::Difference(kf.T_world_sensor_integrated, T);
    if (e.translation < config_.reintegrate_m && e.rotation * 180.0 / M_PI < config_.reintegrate_deg) continue;
    moved.push_back({e.translation + kLever * e.rotation, i, T});
  }
  return moved;
}

MapLag Mapper::Lag() const {
  MapLag lag;
  for (const Moved& m : Misplaced()) {
    ++lag.keyframes;
    lag.worst_m = std::max(lag.worst_m, m.error_m);
  }
  return lag;
}

topo::AnchorPose Mapper::Anchors() const {
  return [this](const std::string& robot, std::uint32_t keyframe) -> std::optional<Eigen::Isometry3d> {
    const auto i = Index(robot);
    if (!i.ok() || !Tied(robot)) return std::nullopt;
    return Estimate(*i, keyframe);
  };
}

topo::EdgeCheck Mapper::EdgeChecker() const { return EdgeCheckerFor(map_, config_.subgraph.robot); }

std::shared_ptr<const registration::PreparedScan> Mapper::Prepared(std::uint32_t keyframe) {
  auto it = prepared_.find(keyframe);
  if (it != prepared_.end()) return it->second;
  if (prepared_.size() >= kPreparedCache) {
    prepared_.erase(prepared_order_.front());
    prepared_order_.pop_front();
  }
  prepared_order_.push_back(keyframe);
  return prepared_.emplace(keyframe, std::make_shared<const registration::PreparedScan>(AsDouble(own_[keyframe].cloud), config_.gicp)).first->second;
}

void Mapper::TryIntraLoop(std::uint32_t keyframe) {
  if (!config_.loop_closure || static_cast<int>(keyframe) <= config_.intra_exclusion) return;
  std::optional<StageTimer> stage(std::in_place, stats_, "intra loop");
  const Eigen::Isometry3d T_world_kf = *Estimate(self_, keyframe);
  const auto accept = [&](const place_recognition::PlaceEntry& e) {
    if (static_cast<int>(e.robot) != self_ || static_cast<int>(e.keyframe) > static_cast<int>(keyframe) - config_.intra_exclusion) return false;
    const auto T = Estimate(self_, static_cast<std::uint32_t>(e.keyframe));
    return T && (T->translation() - T_world_kf.translation()).norm() <= config_.intra_max_distance_m;
  };
  const auto matches = db_->Query(own_[keyframe].descriptor, 1, accept, config_.verify.max_descriptor_distance);
  if (matches.empty()) return;
  ++stats_.candidates;
  const auto target = static_cast<std::uint32_t>(db_->entry(matches[0].entry).keyframe);
  if (NearAcceptedLoop(self_, target, self_, keyframe)) return;
  registration::LoopCandidate c;
  c.descriptor_distance = matches[0].distance;
  // The clouds are in the sensor frames; the loop is between the base frames.
  c.T_guess = config_.T_base_sensor.inverse() * Estimate(self_, target)->inverse() * T_world_kf * config_.T_base_sensor;
  c.prediction = registration::LoopPrediction{c.T_guess, PredictionCovariance(self_, target, self_, keyframe)};
  const auto tp = Prepared(target), sp = Prepared(keyframe);  // held: the second may evict the first from the cache
  const registration::LoopVerdict v = TimedVerify(*tp, *sp, c);
  if (!v.accepted) return;
  const Eigen::Isometry3d T_a_b = config_.T_base_sensor * v.forward.T_target_source * config_.T_base_sensor.inverse();
  LoopClosure loop{robot_, robot_, target, keyframe, T_a_b, Diagonal(config_.loop_sigma_m, config_.loop_sigma_rad).inverse(),
                   v.forward.fitness, v.forward.inlier_ratio, 1.0 - matches[0].distance};
  stage.reset();
  if (AddLoop(loop)) {
    ++stats_.loops_intra;
    records_.push_back(loop);
    KeepOwnLoop(loop);
    Send(loop);
  }
}

Result<void> Mapper::Handle(const KeyframeOdometry& m) {
  const auto peer = Sender(m.robot, "keyframe odometry");
  if (!peer.ok()) return Error{peer.error()};
  if (*peer == self_) return Ok();  // our own, echoed
  for (const auto& [T, name] : {std::pair{&m.T_odom_keyframe, "T_odom_keyframe"}, std::pair{&m.T_previous_keyframe, "T_previous_keyframe"}}) {
    if (auto e = CheckIsometry(*T, name); !e.empty()) {
      Reject("bad odometry");
      return Error{"keyframe odometry of " + m.robot + " " + std::to_string(m.keyframe) + ": " + e};
    }
  }
  const Eigen::LLT<geometry::Matrix6d> llt(m.covariance);
  if (!m.covariance.allFinite() || llt.info() != Eigen::Success) {
    Reject("bad covariance");
    return Error{"keyframe odometry of " + m.robot + " " + std::to_string(m.keyframe) + ": covariance is not positive definite"};
  }
  PeerState& st = peers_[*peer];
  if (st.odometry.count(m.keyframe)) return Ok();  // a repeat
  KeyframeOdometry& kept = st.odometry[m.keyframe] = m;
  kept.T_odom_keyframe = Normalized(m.T_odom_keyframe);
  kept.T_previous_keyframe = Normalized(m.T_previous_keyframe);
  if (!replaying_) records_.push_back(m);
  // Chain it to the nearest keyframes we have either side (a lost message only widens the edge;
  // a late one joins the chain where it belongs).
  const NodeId node = Node(*peer, m.keyframe);
  const auto here = st.odometry.find(m.keyframe);
  const KeyframeOdometry* before = here == st.odometry.begin() ? nullptr : &std::prev(here)->second;
  const KeyframeOdometry* after = std::next(here) == st.odometry.end() ? nullptr : &std::next(here)->second;
  // Between consecutive keyframes the sender's increment (its ground lock included) and its
  // covariance, else the odometry poses' difference with a widened one.
  const auto increment = [](const KeyframeOdometry& a, const KeyframeOdometry& b) {
    return b.keyframe == a.keyframe + 1 ? b.T_previous_keyframe : Eigen::Isometry3d(a.T_odom_keyframe.inverse() * b.T_odom_keyframe);
  };
  const auto increment_cov = [&](const KeyframeOdometry& a, const KeyframeOdometry& b, const Eigen::Isometry3d& T) {
    return b.keyframe == a.keyframe + 1 ? b.covariance : geometry::Matrix6d(OdometryCovariance(T) * 4.0);
  };
  if (before != nullptr) {
    const Eigen::Isometry3d T_prev_kf = increment(*before, kept);
    Check(optimizer_.AddNode(node, *Estimate(*peer, before->keyframe) * T_prev_kf));
    Check(optimizer_.AddEdge({Node(*peer, before->keyframe), node, T_prev_kf, increment_cov(*before, kept, T_prev_kf).inverse(), EdgeKind::kOdometry}));
  } else if (after != nullptr) {
    Check(optimizer_.AddNode(node, *Estimate(*peer, after->keyframe) * increment(kept, *after).inverse()));
  } else {
    // The peer's first keyframe here: where the known starts put it, else in its own frame.
    const auto predicted = StartPrediction(*peer, kept);
    Check(optimizer_.AddNode(node, predicted ? *predicted : kept.T_odom_keyframe));
  }
  if (after != nullptr) {
    const Eigen::Isometry3d T_kf_next = increment(kept, *after);
    const geometry::Matrix6d cov = increment_cov(kept, *after, T_kf_next);
    Check(optimizer_.AddEdge({node, Node(*peer, after->keyframe), T_kf_next, cov.inverse(), EdgeKind::kOdometry}));
  }
  AddGravity(*peer, kept);
  TieStart(*peer);
  RetryPending();
  return Ok();
}

Result<void> Mapper::Handle(const KeyframeDescriptor& m) {
  const auto peer = Sender(m.robot, "descriptor");
  if (!peer.ok()) return Error{peer.error()};
  if (*peer == self_) return Ok();
  if (m.descriptor.key.size() != method_->key_size()) {
    Reject("bad descriptor");
    return Error{"descriptor of " + m.robot + " " + std::to_string(m.keyframe) + ": key has " + std::to_string(m.descriptor.key.size()) +
                 " values, the " + method_->name() + " method uses " + std::to_string(method_->key_size())};
  }
  for (float v : m.descriptor.key) {
    if (!std::isfinite(v)) {
      Reject("bad descriptor");
      return Error{"descriptor of " + m.robot + " " + std::to_string(m.keyframe) + ": key is not finite"};
    }
  }
  if (replaying_ || !config_.loop_closure) return Ok();
  peers_[*peer].heard.insert(m.keyframe);
  // A tied peer's keyframe is matched only with ours that the estimate puts near it, as our own
  // loops are: scans farther apart do not register (urban-S, 90 s: of 332 clouds fetched, the 256
  // for keyframes over 15 m apart gave no loop; the accepted ones lay up to 14.6 m apart).
  std::optional<Eigen::Vector3d> peer_at;
  if (Tied(m.robot)) {
    if (const auto T = Estimate(*peer, m.keyframe)) peer_at = T->translation();
  }
  const auto accept = [&](const place_recognition::PlaceEntry& e) {
    if (static_cast<int>(e.robot) != self_) return false;
    if (!peer_at) return true;
    const auto T = Estimate(self_, static_cast<std::uint32_t>(e.keyframe));
    return T && (T->translation() - *peer_at).norm() <= config_.inter_max_distance_m;
  };
  const auto matches = db_->Query(m.descriptor, 1, accept, config_.verify.max_descriptor_distance);
  if (matches.empty()) return Ok();
  const auto own = static_cast<std::uint32_t>(db_->entry(matches[0].entry).keyframe);
  if (tried_.count({*peer, m.keyframe, own}) || NearAcceptedLoop(self_, own, *peer, m.keyframe)) return Ok();
  // A descriptor heard again (resent with deltas we asked for) while its cloud is on its way: one
  // request is enough. One asked for more than gap_retry_s ago may be lost (the request or the
  // reply) and is asked for again; whichever reply comes second is then ignored. (A request that
  // stays unanswered still holds its slot of max_pending_requests: a reply may come late, over a
  // slow radio, and must find it.)
  const auto stale = [&](const CloudAsked& a) { return static_cast<double>(last_stamp_ns_ - a.asked_ns) >= config_.gap_retry_s * 1e9; };
  if (const auto asked = requested_.find({*peer, m.keyframe}); asked != requested_.end() && !stale(asked->second)) return Ok();
  ++stats_.candidates;
  PeerState& st = peers_[*peer];
  st.descriptors[m.keyframe] = m.descriptor;
  if (const auto c = st.clouds.find(m.keyframe); c != st.clouds.end()) {  // dense mode: the cloud is here already
    Verify(own, *peer, m.keyframe, c->second, &st.descriptors[m.keyframe], matches[0].distance);
    return Ok();
  }
  if (requested_.size() >= config_.max_pending_requests) {
    Reject("too many cloud requests in flight");
    return Ok();
  }
  requested_[{*peer, m.keyframe}] = CloudAsked{own, last_stamp_ns_};
  ++stats_.requests_sent;
  Send(CloudRequest{robot_, m.robot, m.keyframe, own, config_.cloud_voxel_m});
  return Ok();
}

Result<void> Mapper::Handle(const CloudRequest& m) {
  if (m.owner != robot_) return Ok();  // not ours to answer
  if (const auto r = Index(m.requester); !r.ok()) {
    Reject("unknown robot");
    return Error{"cloud request: " + r.error()};
  }
  if (m.keyframe >= own_.size()) {
    Reject("unknown keyframe");
    return Error{"cloud request from " + m.requester + ": keyframe " + std::to_string(m.keyframe) + " unknown (" + std::to_string(own_.size()) + " keyframes)"};
  }
  ++stats_.requests_answered;
  Send(KeyframeCloud{robot_, m.requester, m.keyframe, m.query_keyframe, config_.cloud_voxel_m, own_[m.keyframe].cloud});
  return Ok();
}

Result<void> Mapper::Handle(const KeyframeCloud& m) {
  const auto peer = Sender(m.owner, "keyframe cloud");
  if (!peer.ok()) return Error{peer.error()};
  if (*peer == self_) return Ok();
  std::size_t finite = 0;
  for (const auto& p : m.points) finite += p.allFinite();
  if (finite < 50) {
    Reject("empty cloud");
    return Error{"keyframe cloud of " + m.owner + " " + std::to_string(m.keyframe) + ": " + std::to_string(finite) + " finite points"};
  }
  PeerState& st = peers_[*peer];
  if (m.requester.empty()) {  // a broadcast (dense baseline): keep it for a match to come
    if (st.clouds.size() >= kPeerCloudCache) st.clouds.erase(st.clouds.begin());
    st.clouds[m.keyframe] = m.points;
    return Ok();
  }
  if (m.requester != robot_) return Ok();
  const auto it = requested_.find({*peer, m.keyframe});
  // A reply to a request asked again: the other answer was verified, or is the one awaited now.
  if ((it == requested_.end() && tried_.count({*peer, m.keyframe, m.query_keyframe})) ||
      (it != requested_.end() && it->second.own != m.query_keyframe)) {
    Reject("late cloud");
    return Ok();
  }
  if (it == requested_.end() || m.query_keyframe >= own_.size()) {
    Reject("unrequested cloud");
    return Error{"keyframe cloud of " + m.owner + " " + std::to_string(m.keyframe) + " was not requested"};
  }
  requested_.erase(it);
  const auto d = st.descriptors.find(m.keyframe);
  Verify(m.query_keyframe, *peer, m.keyframe, m.points, d == st.descriptors.end() ? nullptr : &d->second, 0.0);
  if (d != st.descriptors.end()) st.descriptors.erase(d);
  return Ok();
}

registration::LoopVerdict Mapper::TimedVerify(const registration::PreparedScan& target, const registration::PreparedScan& source,
                                              const registration::LoopCandidate& candidate) {
  const auto t0 = std::chrono::steady_clock::now();
  registration::LoopVerdict v = registration::VerifyLoop(target, source, candidate, config_.gicp, config_.verify);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const std::string outcome = v.accepted ? "accepted" : registration::GateName(v.failed);
  stats_.verify_ms[outcome] += ms;
  ++stats_.verified[outcome];
  if (!v.accepted) ++stats_.refused[outcome];
  return v;
}

void Mapper::Verify(std::uint32_t own_keyframe, int peer, std::uint32_t peer_keyframe, const std::vector<Eigen::Vector3f>& cloud,
                    const place_recognition::Descriptor* peer_descriptor, double distance) {
  tried_.insert({peer, peer_keyframe, own_keyframe});
  std::optional<StageTimer> stage(std::in_place, stats_, "peer loop");
  const registration::SanitizeResult clean = registration::Sanitize(cloud);
  const registration::PreparedScan source(clean.points, config_.gicp);
  registration::LoopCandidate c;
  c.descriptor_distance = distance;
  const auto T_own = Estimate(self_, own_keyframe);
  const auto T_peer = Estimate(peer, peer_keyframe);
  // Both clouds are in their sensor frames; the loop is between the keyframes' base frames.
  const auto in_sensor_frames = [&](const Eigen::Isometry3d& T_base) { return config_.T_base_sensor.inverse() * T_base * config_.T_base_sensor; };
  std::vector<Eigen::Isometry3d> guesses;
  if (T_own && T_peer && Tied(config_.team[static_cast<std::size_t>(peer)])) {
    c.T_guess = in_sensor_frames(T_own->inverse() * *T_peer);
    c.prediction = registration::LoopPrediction{c.T_guess, PredictionCovariance(self_, own_keyframe, peer, peer_keyframe)};
    guesses.push_back(c.T_guess);
  } else {
    const auto* sga = dynamic_cast<const place_recognition::SgaDescriptor*>(method_.get());
    const double yaw = sga && peer_descriptor ? sga->RelativeYaw(own_[own_keyframe].descriptor, *peer_descriptor) : NAN;
    for (const Eigen::Isometry3d& g : UntiedGuesses(yaw, config_)) guesses.push_back(in_sensor_frames(g));
  }
  registration::LoopVerdict v;
  for (const Eigen::Isometry3d& guess : guesses) {
    c.T_guess = guess;
    v = TimedVerify(*Prepared(own_keyframe), source, c);
    if (v.accepted || v.failed == registration::Gate::kDescriptor) break;
  }
  if (!v.accepted) return;
  const Eigen::Isometry3d T_a_b = config_.T_base_sensor * v.forward.T_target_source * config_.T_base_sensor.inverse();
  LoopClosure loop{robot_, config_.team[static_cast<std::size_t>(peer)], own_keyframe, peer_keyframe, T_a_b,
                   Diagonal(config_.loop_sigma_m, config_.loop_sigma_rad).inverse(), v.forward.fitness, v.forward.inlier_ratio, 1.0 - distance};
  stage.reset();
  if (AddLoop(loop)) {
    ++stats_.loops_inter_verified;
    records_.push_back(loop);
    KeepOwnLoop(loop);
    Send(loop);
    Optimize();
    RetryPending();
  }
}

double Mapper::ChainLength(int robot, std::uint32_t keyframe, std::optional<std::uint32_t> stop) const {
  // The robot's keyframes in order.
  std::vector<std::uint32_t> ids;
  if (robot == self_) {
    for (std::uint32_t k = 0; k < own_.size(); ++k) ids.push_back(k);
  } else if (const auto p = peers_.find(robot); p != peers_.end()) {
    for (const auto& [k, odometry] : p->second.odometry) ids.push_back(k);
  }
  const auto at = std::lower_bound(ids.begin(), ids.end(), keyframe);
  if (at == ids.end() || *at != keyframe) return std::numeric_limits<double>::infinity();
  std::set<std::uint32_t> anchors;
  if (stop) {
    anchors.insert(*stop);
  } else {
    for (const auto& [a, b] : loops_) {
      for (const NodeId n : {a, b}) {
        if (static_cast<int>(n >> 32) == robot) anchors.insert(static_cast<std::uint32_t>(n & 0xffffffff));
      }
    }
    if (robot == self_ || start_tied_[static_cast<std::size_t>(robot)]) anchors.insert(0);
  }
  double best = std::numeric_limits<double>::infinity();
  for (const int dir : {-1, +1}) {
    double length = 0;
    auto i = at - ids.begin();
    while (true) {
      if (anchors.count(ids[static_cast<std::size_t>(i)])) {
        best = std::min(best, length);
        break;
      }
      const auto next = i + dir;
      if (next < 0 || next >= static_cast<std::ptrdiff_t>(ids.size())) break;
      const auto a = Estimate(robot, ids[static_cast<std::size_t>(i)]), b = Estimate(robot, ids[static_cast<std::size_t>(next)]);
      if (!a || !b) break;
      length += (a->translation() - b->translation()).norm();
      i = next;
    }
  }
  return best;
}

geometry::Matrix6d Mapper::PredictionCovariance(int robot_a, std::uint32_t keyframe_a, int robot_b, std::uint32_t keyframe_b) const {
  double chain = ChainLength(robot_a, keyframe_a) + ChainLength(robot_b, keyframe_b);
  if (robot_a == robot_b) chain = std::min(chain, ChainLength(robot_a, keyframe_a, keyframe_b));
  const double sigma = std::min(config_.tied_sigma_m, config_.prediction_sigma_floor_m + config_.prediction_sigma_per_m * chain);
  return Diagonal(sigma, config_.tied_sigma_rad);
}

Result<geometry::Matrix6d> Mapper::PredictionCovariance(const std::string& robot_a, std::uint32_t keyframe_a, const std::string& robot_b,
                                                        std::uint32_t keyframe_b) const {
  const auto a = Index(robot_a), b = Index(robot_b);
  if (!a) return Error{"prediction covariance: " + a.error()};
  if (!b) return Error{"prediction covariance: " + b.error()};
  return PredictionCovariance(*a, keyframe_a, *b, keyframe_b);
}

bool Mapper::NearAcceptedLoop(int robot_a, std::uint32_t keyframe_a, int robot_b, std::uint32_t keyframe_b) const {
  const auto near = [&](NodeId n, int robot, std::uint32_t kf) {
    return static_cast<int>(n >> 32) == robot && std::abs(static_cast<long>(n & 0xffffffff) - static_cast<long>(kf)) <= config_.loop_spacing;
  };
  for (const auto& [x, y] : loops_) {
    if ((near(x, robot_a, keyframe_a) && near(y, robot_b, keyframe_b)) || (near(y, robot_a, keyframe_a) && near(x, robot_b, keyframe_b))) return true;
  }
  return false;
}

bool Mapper::AddLoop(const LoopClosure& in) {
  LoopClosure loop = in;
  loop.T_a_b = Normalized(in.T_a_b);  // GICP's and the wire's rotations are orthonormal to ~1e-7 only
  const auto a = Index(loop.robot_a), b = Index(loop.robot_b);
  if (!a.ok() || !b.ok()) return false;
  const NodeId na = Node(*a, loop.keyframe_a), nb = Node(*b, loop.keyframe_b);
  if (loops_.count({na, nb}) || loops_.count({nb, na})) return false;
  if (!Estimate(*a, loop.keyframe_a) || !Estimate(*b, loop.keyframe_b)) {
    pending_loops_.push_back(loop);
    return true;  // accepted; it enters the graph when both keyframes are known
  }
  const auto edge = optimizer_.AddEdge({na, nb, loop.T_a_b, loop.information, EdgeKind::kLoop});
  if (!edge.ok()) return false;
  loops_.insert({na, nb});
  loop_edges_.push_back(*edge);
  dirty_ = true;
  return true;
}

Result<void> Mapper::Handle(const LoopClosure& m) {
  const auto a = Index(m.robot_a), b = Index(m.robot_b);
  if (!a.ok() || !b.ok()) {
    Reject("unknown robot");
    return Error{"loop closure: " + (a.ok() ? b.error() : a.error())};
  }
  if (auto e = CheckIsometry(m.T_a_b, "T_a_b"); !e.empty()) {
    Reject("bad loop");
    return Error{"loop closure: " + e};
  }
  const Eigen::LLT<geometry::Matrix6d> llt(m.information);
  if (!m.information.allFinite() || llt.info() != Eigen::Success) {
    Reject("bad loop");
    return Error{"loop closure: information is not positive definite"};
  }
  if (*a == *b && m.keyframe_a == m.keyframe_b) {
    Reject("bad loop");
    return Error{"loop closure: a keyframe onto itself"};
  }
  if (!AddLoop(m)) return Ok();
  ++stats_.loops_received;
  if (!replaying_) records_.push_back(m);
  if (dirty_) Optimize();
  return Ok();
}

std::optional<Eigen::Isometry3d> Mapper::StartPrediction(int peer, const KeyframeOdometry& keyframe) const {
  const auto self_start = config_.starts.find(robot_);
  const auto peer_start = config_.starts.find(config_.team[static_cast<std::size_t>(peer)]);
  if (own_.empty() || self_start == config_.starts.end() || peer_start == config_.starts.end()) return std::nullopt;
  // Our world frame is our odometry's, the peer's keyframe's pose its odometry's in its own.
  return Normalized(self_start->second.inverse() * peer_start->second * keyframe.T_odom_keyframe);
}

void Mapper::TieStart(int peer) {
  if (peer == self_ || start_tied_[static_cast<std::size_t>(peer)]) return;
  const auto st = peers_.find(peer);
  if (st == peers_.end() || st->second.odometry.empty()) return;
  // The peer's earliest keyframe here (its first unless that message was lost: then the
  // odometry from its start widens the edge).
  const KeyframeOdometry& first = st->second.odometry.begin()->second;
  const auto T_world_peer = StartPrediction(peer, first);
  if (!T_world_peer) return;
  geometry::Matrix6d cov = Diagonal(config_.start_sigma_m, config_.start_sigma_rad);
  if (first.keyframe != 0) cov += OdometryCovariance(first.T_odom_keyframe) * 4.0;
  const auto edge = optimizer_.AddEdge(
      {Node(self_, 0), Node(peer, first.keyframe), Normalized(Estimate(self_, 0)->inverse() * *T_world_peer), cov.inverse(), EdgeKind::kOdometry});
  Check(edge);
  if (!edge.ok()) return;
  start_edges_.push_back(*edge);
  start_tied_[static_cast<std::size_t>(peer)] = 1;
  dirty_ = true;  // the next solve moves the peer's chain into our frame and ties it
}

void Mapper::AddGravity(int robot, const KeyframeOdometry& keyframe) {
  if (config_.gravity_sigma_rad <= 0) return;
  geometry::Matrix6d information = geometry::Matrix6d::Identity();
  information(3, 3) = 1.0 / (config_.gravity_sigma_rad * config_.gravity_sigma_rad);
  Eigen::Isometry3d attitude = Eigen::Isometry3d::Identity();
  attitude.linear() = keyframe.T_odom_keyframe.linear();
  const NodeId node = Node(robot, keyframe.keyframe);
  Check(optimizer_.AddEdge({node, node, attitude, information, EdgeKind::kGravity}));
}

void Mapper::RetryPending() {
  std::vector<LoopClosure> waiting = std::exchange(pending_loops_, {});
  for (const LoopClosure& l : waiting) AddLoop(l);
  if (dirty_) Optimize();
  StageTimer stage(stats_, "fused graph");
  fused_.Retry(Anchors(), EdgeChecker());
}

void Mapper::Optimize() {
  dirty_ = false;
  std::optional<StageTimer> stage(std::in_place, stats_, "solve");
  const pose_graph::OptimizeResult r = optimizer_.Optimize();
  ++stats_.optimizations;
  stats_.loops_rejected = optimizer_.rejected_count();
  stats_.last_solve_ms = r.seconds * 1e3;
  stats_.last_solve_converged = r.converged;
  // Robots tied by loops the solve kept.
  std::vector<int> tie(config_.team.size());
  for (std::size_t i = 0; i < tie.size(); ++i) tie[i] = static_cast<int>(i);
  const auto& edges = optimizer_.graph().edges;
  for (std::size_t e : start_edges_) {
    const int a = static_cast<int>(edges[e].from >> 32), b = static_cast<int>(edges[e].to >> 32);
    tie[static_cast<std::size_t>(Find(tie, a))] = Find(tie, b);
  }
  for (std::size_t e : loop_edges_) {
    if (optimizer_.rejected(e)) continue;
    const int a = static_cast<int>(edges[e].from >> 32), b = static_cast<int>(edges[e].to >> 32);
    tie[static_cast<std::size_t>(Find(tie, a))] = Find(tie, b);
  }
  for (std::size_t i = 0; i < tie.size(); ++i) tied_[i] = Find(tie, static_cast<int>(i)) == Find(tie, self_);
  stage.reset();
  Reintegrate();
  StageTimer refresh(stats_, "fused graph");
  fused_.Refresh(Anchors());
}

Result<void> Mapper::Handle(const SubgraphUpdate& m) {
  const auto peer = Sender(m.robot, "subgraph delta");
  if (!peer.ok()) return Error{peer.error()};
  if (*peer == self_) return Ok();
  if (m.delta.seq == 0) {
    Reject("bad delta");
    return Error{"subgraph delta of " + m.robot + ": sequence number 0"};
  }
  for (const auto& v : m.delta.vertices) {
    if (!v.offset.allFinite() || v.offset.norm() > 1e4) {
      Reject("bad delta");
      return Error{"subgraph delta of " + m.robot + " " + std::to_string(m.delta.seq) + ": vertex " + std::to_string(v.id) + " offset is not finite or too far"};
    }
  }
  for (const auto& e : m.delta.edges) {
    if (!std::isfinite(e.cost) || e.cost < 0) {
      Reject("bad delta");
      return Error{"subgraph delta of " + m.robot + " " + std::to_string(m.delta.seq) + ": edge cost must be finite and >= 0"};
    }
  }
  if (!replaying_) records_.push_back(m);
  fused_.Offer(m.robot, m.delta, Anchors(), EdgeChecker());
  // Ask for what a gap is missing, again every gap_retry_s of our scans' time while it stays open
  // (the request or its answers may be lost too; a robot standing still makes no keyframes).
  for (const auto& [robot, range] : fused_.MissingRanges()) AskForDeltas(gap_requested_, robot, range, true);
  // A delta that waits for its anchors this long lost their keyframe odometry on the way: asked
  // for again with those waiting behind it, they come back after their anchors.
  for (const auto& [robot, range] : fused_.WaitingForAnchors()) AskForDeltas(anchor_wait_, robot, range, false);
  return Ok();
}

void Mapper::AskForDeltas(std::map<std::pair<int, std::uint64_t>, std::int64_t>& asked, const std::string& robot,
                          std::pair<std::uint64_t, std::uint64_t> range, bool at_once) {
  const auto r = Index(robot);
  if (!r.ok()) return;
  const auto [last, first] = asked.try_emplace({*r, range.first}, last_stamp_ns_);
  if ((first && !at_once) || (!first && static_cast<double>(last_stamp_ns_ - last->second) < config_.gap_retry_s * 1e9)) return;
  last->second = last_stamp_ns_;
  Send(SubgraphRequest{robot_, robot, range.first, range.second});
}

Result<void> Mapper::Handle(const SubgraphRequest& m) {
  if (m.owner != robot_) return Ok();
  if (const auto r = Index(m.requester); !r.ok()) {
    Reject("unknown robot");
    return Error{"subgraph request: " + r.error()};
  }
  if (m.from_seq == 0 || (m.to_seq != 0 && m.to_seq < m.from_seq)) {
    Reject("bad request");
    return Error{"subgraph request from " + m.requester + ": range [" + std::to_string(m.from_seq) + ", " + std::to_string(m.to_seq) + "] is empty"};
  }
  // A peer that missed deltas (out of contact) missed the keyframe odometry they hang on too, and
  // a delta waits until its anchors are known: those keyframes go first (a repeat is ignored by
  // whoever had them), then the deltas, on the same link in order. It missed the loops we made
  // meanwhile as well: they follow, with the odometry of our keyframes they join (a loop waits
  // for both its keyframes; one onto a third robot's keyframe the peer lacks waits for that one).
  // The keyframes we made while it missed those deltas go too (from the one after the last delta it
  // has before the gap to that of the first it has after it: those made after the gap's last delta
  // were missed as well), whether or not a delta hangs on them, each with its descriptor: the peer
  // seeks loops with what it missed as with what it heard (a repeat it tried is skipped).
  std::set<std::uint32_t> anchors;
  std::uint32_t first = 0, last = own_.empty() ? 0 : static_cast<std::uint32_t>(own_.size() - 1);
  std::optional<std::uint32_t> gap_end, after_gap;  // the keyframes of deltas to_seq and to_seq + 1
  for (const auto& d : own_deltas_) {
    if (d.seq + 1 == m.from_seq) first = d.keyframe + 1;
    if (m.to_seq != 0 && d.seq == m.to_seq) gap_end = d.keyframe;
    if (m.to_seq != 0 && d.seq == m.to_seq + 1) after_gap = d.keyframe;
    if (d.seq < m.from_seq || (m.to_seq != 0 && d.seq > m.to_seq)) continue;
    anchors.insert(d.keyframe);
    for (const auto& v : d.vertices) anchors.insert(v.anchor_keyframe);
  }
  // A range that ends at our newest delta (the peer waits for its anchors) ends at its keyframe.
  if (after_gap) {
    last = *after_gap;
  } else if (gap_end) {
    last = *gap_end;
  }
  for (std::uint32_t k = first; k <= last && k < own_.size(); ++k) anchors.insert(k);
  std::vector<const LoopClosure*> loops;
  for (const auto& [seq, loop] : own_loops_) {
    if (seq + 1 < m.from_seq || (m.to_seq != 0 && seq > m.to_seq)) continue;
    loops.push_back(&loop);
    anchors.insert(loop.keyframe_a);
    if (loop.robot_b == robot_) anchors.insert(loop.keyframe_b);
  }
  for (const std::uint32_t k : anchors) {
    if (k < own_.size()) Send(own_[k].odometry);
  }
  if (config_.loop_closure) {
    for (std::uint32_t k = first; k <= last && k < own_.size(); ++k) {
      Send(KeyframeDescriptor{robot_, k, own_[k].descriptor});
      ++stats_.descriptors_resent;
    }
  }
  for (const auto& d : own_deltas_) {
    if (d.seq >= m.from_seq && (m.to_seq == 0 || d.seq <= m.to_seq)) Send(SubgraphUpdate{robot_, d});
  }
  for (const LoopClosure* loop : loops) Send(*loop);
  stats_.loops_resent += loops.size();
  return Ok();
}

void Mapper::KeepOwnLoop(const LoopClosure& loop) { own_loops_.emplace_back(own_deltas_.empty() ? 0 : own_deltas_.back().seq, loop); }

Result<void> Mapper::Replay(const Record& r) {
  replaying_ = true;
  Result<void> out = Ok();
  if (const auto* o = std::get_if<KeyframeOdometry>(&r)) {
    if (o->robot != robot_) {
      out = Handle(*o);
    } else if (o->keyframe != own_.size()) {
      out = Error{"replay: own keyframe " + std::to_string(o->keyframe) + " out of order (have " + std::to_string(own_.size()) + ")"};
    } else {
      OwnKeyframe kf;
      kf.odometry = *o;
      own_.push_back(std::move(kf));  // completed by its descriptor and cloud records
    }
  } else if (const auto* d = std::get_if<KeyframeDescriptor>(&r)) {
    if (d->robot == robot_) {
      if (own_.empty() || d->keyframe + 1 != own_.size()) {
        out = Error{"replay: descriptor of own keyframe " + std::to_string(d->keyframe) + " without its odometry"};
      } else {
        own_.back().descriptor = d->descriptor;
      }
    }
  } else if (const auto* c = std::get_if<KeyframeCloud>(&r)) {
    if (c->owner == robot_) {
      if (own_.empty() || c->keyframe + 1 != own_.size()) {
        out = Error{"replay: cloud of own keyframe " + std::to_string(c->keyframe) + " without its odometry"};
      } else {
        OwnKeyframe kf = std::move(own_.back());
        own_.pop_back();
        kf.map_cloud = c->points;
        kf.cloud = LoopCloud(c->points, config_);
        AddKeyframe(std::move(kf), true);
      }
    }
  } else if (const auto* l = std::get_if<LoopClosure>(&r)) {
    if (AddLoop(*l)) {
      if (l->robot_a == robot_ && l->robot_b == robot_) ++stats_.loops_intra;
      else if (l->robot_a == robot_) ++stats_.loops_inter_verified;
      else ++stats_.loops_received;
      if (l->robot_a == robot_) KeepOwnLoop(*l);
    }
    if (dirty_) Optimize();
  } else if (const auto* s = std::get_if<SubgraphUpdate>(&r)) {
    if (s->robot == robot_) {
      builder_.Apply(s->delta);
      own_deltas_.push_back(s->delta);
      fused_.Offer(robot_, s->delta, Anchors(), EdgeChecker());
    } else {
      out = Handle(*s);
    }
  }
  replaying_ = false;
  return out;
}

std::size_t Mapper::KeyframesHeld(const std::string& robot) const {
  const auto i = Index(robot);
  if (!i.ok()) return 0;
  if (*i == self_) return own_.size();
  const auto p = peers_.find(*i);
  return p == peers_.end() ? 0 : p->second.odometry.size();
}

std::size_t Mapper::DescriptorsHeard(const std::string& robot) const {
  const auto i = Index(robot);
  if (!i.ok() || *i == self_) return 0;
  const auto p = peers_.find(*i);
  return p == peers_.end() ? 0 : p->second.heard.size();
}

std::vector<Mapper::KeyframePose> Mapper::KeyframePoses(const std::string& robot) const {
  std::vector<KeyframePose> out;
  const auto i = Index(robot);
  if (!i.ok() || !Tied(robot)) return out;
  if (*i == self_) {
    for (const auto& kf : own_) {
      if (const auto T = Estimate(self_, kf.odometry.keyframe)) out.push_back({kf.odometry.keyframe, kf.odometry.stamp_ns * 1e-9, *T});
    }
    return out;
  }
  const auto p = peers_.find(*i);
  if (p == peers_.end()) return out;
  for (const auto& [k, o] : p->second.odometry) {
    if (const auto T = Estimate(*i, k)) out.push_back({k, o.stamp_ns * 1e-9, *T});
  }
  return out;
}

geometry::Trajectory Mapper::Trajectory(const std::string& robot) const {
  geometry::Trajectory out;
  for (const auto& k : KeyframePoses(robot)) out.push_back({k.stamp_s, k.T_world_base});
  return out;
}

std::vector<std::pair<std::pair<std::string, std::uint32_t>, std::pair<std::string, std::uint32_t>>> Mapper::LoopClosures() const {
  std::vector<std::pair<std::pair<std::string, std::uint32_t>, std::pair<std::string, std::uint32_t>>> out;
  const auto end = [&](NodeId n) { return std::pair{config_.team[static_cast<std::size_t>(n >> 32)], static_cast<std::uint32_t>(n & 0xffffffff)}; };
  for (const auto& [a, b] : loops_) out.emplace_back(end(a), end(b));
  return out;
}

Eigen::Isometry3d Mapper::CurrentPose() const {
  if (own_.empty()) return T_odom_now_;
  return *Estimate(self_, own_.back().odometry.keyframe) * T_odom_last_kf_.inverse() * T_odom_now_;
}

std::vector<frontier::Viewpoint> Mapper::UpdateTasks() {
  if (!grid_) return tasks_;
  StageTimer stage(stats_, "tasks");
  const frontier::FrontierResult now = Frontiers();
  stats_.tasks_reached_back += now.reached_back;
  stats_.clusters_unplaced += now.unplaced;
  const topo::TraversabilityGrid& g = *grid_;
  const Eigen::Vector2d lo = g.origin, hi = g.origin + Eigen::Vector2d(g.nx, g.ny) * g.resolution_m;
  std::vector<frontier::Viewpoint> kept;
  for (frontier::Viewpoint v : tasks_) {
    if (!fused_.Alive(v.node)) continue;
    v.position = fused_.Position(v.node);
    const bool inside = (v.position.head<2>().array() >= lo.array()).all() && (v.position.head<2>().array() < hi.array()).all();
    if (!inside) kept.push_back(v);  // inside, this horizon's frontiers say what is left there
  }
  for (frontier::Viewpoint v : now.viewpoints) {
    v.cluster = -1;  // cluster indices are this computation's only
    kept.push_back(v);
  }
  tasks_ = std::move(kept);
  return tasks_;
}

frontier::FrontierResult Mapper::Frontiers() const {
  if (!grid_) return {};
  return frontier::FindFrontiers(*grid_, fused_, config_.frontier, explored_.empty() ? nullptr : &explored_);
}

}  // namespace cairn::mapper
