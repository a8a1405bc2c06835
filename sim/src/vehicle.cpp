#include "cairn/sim/vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <queue>

namespace cairn::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSubStep = 0.02;  // [s]

double Wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// The segment of `path` nearest to p among the 50 from `from` on, and its distance.
std::size_t NearestSegment(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& p, std::size_t from, double& distance) {
  distance = 1e18;
  std::size_t best = from;
  for (std::size_t k = from; k + 1 < path.size() && k < from + 50; ++k) {
    const Eigen::Vector2d a = path[k], ab = path[k + 1] - a;
    const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    const double d = (a + t * ab - p).norm();
    if (d < distance) {
      distance = d;
      best = k;
    }
  }
  return best;
}

// Every cell the segment a-b crosses (a grid walk, Amanatides & Woo) is drivable.
bool CellsDrivable(const NavGrid& nav, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  int i = 0, j = 0, ie = 0, je = 0;
  if (!nav.CellOf(a.x(), a.y(), i, j) || !nav.CellOf(b.x(), b.y(), ie, je)) return false;
  const double c = nav.cell();
  const Eigen::Vector2d d = b - a, o = nav.origin();
  const int si = d.x() > 0 ? 1 : -1, sj = d.y() > 0 ? 1 : -1;
  constexpr double kFar = std::numeric_limits<double>::infinity();
  double tx = d.x() != 0 ? (o.x() + (i + (si > 0 ? 1 : 0)) * c - a.x()) / d.x() : kFar;
  double ty = d.y() != 0 ? (o.y() + (j + (sj > 0 ? 1 : 0)) * c - a.y()) / d.y() : kFar;
  const double dtx = d.x() != 0 ? c / std::abs(d.x()) : kFar, dty = d.y() != 0 ? c / std::abs(d.y()) : kFar;
  const int steps = std::abs(ie - i) + std::abs(je - j);
  for (int k = 0; k <= steps; ++k) {
    const Eigen::Vector2d at = o + Eigen::Vector2d((i + 0.5) * c, (j + 0.5) * c);
    if (!nav.Drivable(at.x(), at.y())) return false;
    if (tx <= ty) {
      i += si;
      tx += dtx;
    } else {
      j += sj;
      ty += dty;
    }
  }
  return true;
}

}  // namespace

const char* ToString(DriveMode mode) {
  switch (mode) {
    case DriveMode::kIdle: return "idle";
    case DriveMode::kMoving: return "moving";
    case DriveMode::kBlocked: return "blocked";
    case DriveMode::kArrived: return "arrived";
  }
  return "?";
}

Vehicle::Vehicle(const VehicleParams& params, const Pose2& start, const NavGrid& nav) : p_(params) {
  s_.x = start.x;
  s_.y = start.y;
  s_.yaw = start.yaw;
  Settle(nav);
}

void Vehicle::SetPath(std::vector<Eigen::Vector2d> waypoints, std::uint64_t id) {
  // The same plan again (re-anchored as the odometry drifts): keep the progress along it, else
  // the search for the nearest segment starts over and, 50 segments deep, misses where the
  // robot is on a long, densely sampled path.
  const bool same = id == s_.path_id && waypoints.size() == path_.size() && (s_.mode == DriveMode::kMoving || s_.mode == DriveMode::kBlocked || s_.mode == DriveMode::kArrived);
  path_ = std::move(waypoints);
  if (same) return;
  progress_ = 0;
  // A new plan (the explorer plans every second) that still passes where the detour comes out:
  // the way around stays, else the robot would start over at each plan and never get past.
  if (!detour_.empty()) {
    double d = 0;
    const std::size_t seg = NearestSegment(path_, detour_.back(), 0, d);
    if (d < 0.3) {
      rejoin_ = seg;
    } else {
      detour_.clear();
    }
  }
  s_.path_id = id;
  s_.reason.clear();
  s_.mode = path_.empty() ? DriveMode::kIdle : DriveMode::kMoving;
}

void Vehicle::Settle(const NavGrid& nav) {
  s_.z = nav.Ground(s_.x, s_.y);
  // Roll and pitch from the ground height around the footprint.
  const double h = 0.5 * p_.length_m, c = std::cos(s_.yaw), s = std::sin(s_.yaw);
  const double front = nav.Ground(s_.x + c * h, s_.y + s * h), back = nav.Ground(s_.x - c * h, s_.y - s * h);
  const double left = nav.Ground(s_.x - s * h, s_.y + c * h), right = nav.Ground(s_.x + s * h, s_.y - c * h);
  s_.pitch = -std::atan2(front - back, 2 * h);
  s_.roll = std::atan2(left - right, 2 * h);
}

void Vehicle::Step(double dt, const NavGrid& nav, const std::vector<Eigen::Vector2d>& others) {
  const int n = std::max(1, static_cast<int>(std::ceil(dt / kSubStep - 1e-9)));
  for (int i = 0; i < n; ++i) SubStep(dt / n, nav, others);
}

void Vehicle::Steer(const Eigen::Vector2d& target, double turn_above, double stop_in, double& v_des, double& w_des, double& heading_error) const {
  const double dx = target.x() - s_.x, dy = target.y() - s_.y;
  const double alpha = Wrap(std::atan2(dy, dx) - s_.yaw);
  heading_error = alpha;
  const double ld = std::max(std::hypot(dx, dy), 1e-3);
  if (std::abs(alpha) > turn_above) {
    w_des = std::copysign(p_.max_yaw_rate, alpha);  // turn on the spot
    return;
  }
  v_des = p_.max_speed_mps * std::max(0.2, 1.0 - std::abs(alpha) / (kPi / 2));
  v_des = std::min(v_des, std::sqrt(2 * p_.max_accel_mps2 * std::max(stop_in, 0.0)) + 0.05);
  const double kappa = 2 * std::sin(alpha) / ld;
  w_des = v_des * kappa;
  if (std::abs(w_des) > p_.max_yaw_rate) {
    v_des *= p_.max_yaw_rate / std::abs(w_des);
    w_des = std::copysign(p_.max_yaw_rate, w_des);
  }
}

void Vehicle::SubStep(double dt, const NavGrid& nav, const std::vector<Eigen::Vector2d>& others) {
  since_detour_s_ += dt;
  double v_des = 0, w_des = 0;
  double heading_error = 0;  // to the point steered to [rad]
  if (s_.mode == DriveMode::kMoving || s_.mode == DriveMode::kBlocked) {
    const Eigen::Vector2d pos(s_.x, s_.y);
    if (!detour_.empty()) {
      // On the local planner's way: vertex by vertex (its straight legs are clear), then the path
      // again from where the detour joined it. A vertex is passed within 2 cm, or within 10 cm
      // where the leg on from here is as clear.
      while (detour_next_ < detour_.size()) {
        const double d = (detour_[detour_next_] - pos).norm();
        const bool last = detour_next_ + 1 == detour_.size();
        if (d >= 0.1 || (d >= 0.02 && !last && !CellsDrivable(nav, pos, detour_[detour_next_ + 1]))) break;
        ++detour_next_;
      }
      if (detour_next_ == detour_.size()) {
        progress_ = rejoin_;
        detour_.clear();
      }
    }
    if (!detour_.empty()) {
      const Eigen::Vector2d& target = detour_[detour_next_];
      Steer(target, 0.1, (target - pos).norm() - 0.05, v_des, w_des, heading_error);  // straight legs: turn, then go
    } else {
      // Progress: the nearest point on the path at or after the segment reached so far.
      double d = 0;
      progress_ = NearestSegment(path_, pos, progress_, d);
      const double to_goal = (path_.back() - pos).norm();
      if (to_goal < p_.goal_tolerance_m && progress_ + 2 >= path_.size()) {
        s_.mode = DriveMode::kArrived;
        s_.reason.clear();
      } else {
        // Lookahead point: first path point at least lookahead away, beyond the progress point.
        Eigen::Vector2d target = path_.back();
        for (std::size_t k = progress_ + 1; k < path_.size(); ++k) {
          if ((path_[k] - pos).norm() >= p_.lookahead_m) {
            const Eigen::Vector2d a = path_[k - 1], b = path_[k];
            // Point on segment a-b at distance lookahead from pos (the far root).
            const Eigen::Vector2d d = b - a, f = a - pos;
            const double A = d.squaredNorm(), B = 2 * f.dot(d), C = f.squaredNorm() - p_.lookahead_m * p_.lookahead_m;
            const double disc = B * B - 4 * A * C;
            double t = 1.0;
            if (A > 0 && disc >= 0) t = std::clamp((-B + std::sqrt(disc)) / (2 * A), 0.0, 1.0);
            target = a + t * d;
            break;
          }
        }
        Steer(target, kPi / 3, to_goal - 0.5 * p_.goal_tolerance_m, v_des, w_des, heading_error);
      }
    }
  }
  const double v = s_.v + std::clamp(v_des - s_.v, -p_.max_accel_mps2 * dt, p_.max_accel_mps2 * dt);
  const double w = s_.w + std::clamp(w_des - s_.w, -p_.max_yaw_accel * dt, p_.max_yaw_accel * dt);
  const double yaw = s_.yaw + w * dt;
  const double mid = s_.yaw + 0.5 * w * dt;
  const double x = s_.x + v * dt * std::cos(mid), y = s_.y + v * dt * std::sin(mid);
  if (v != 0.0) {
    // The footprint must stay clear of obstacles and of the other robots.
    std::string why;
    const bool obstacle = !nav.Drivable(x, y);
    if (obstacle) {
      char buf[96];
      std::snprintf(buf, sizeof(buf), "obstacle ahead at (%.1f, %.1f)", x, y);
      why = buf;
    } else {
      const double min_gap = 2 * nav.params().radius_m;
      for (std::size_t k = 0; k < others.size(); ++k) {
        const double d_new = std::hypot(others[k].x() - x, others[k].y() - y);
        const double d_now = std::hypot(others[k].x() - s_.x, others[k].y() - s_.y);
        if (d_new < min_gap && d_new < d_now) {  // moving away from a too-close robot is fine
          char buf[96];
          std::snprintf(buf, sizeof(buf), "another robot in the way at (%.1f, %.1f)", others[k].x(), others[k].y());
          why = buf;
          break;
        }
      }
    }
    if (!why.empty() && obstacle && std::abs(heading_error) > 1e-3) {
      // The footprint is a disc: turning on the spot is always free. Face the point steered to
      // exactly (a straight leg of a detour is clear only along itself), then go on.
      const double turn = std::clamp(heading_error, -p_.max_yaw_rate * dt, p_.max_yaw_rate * dt);
      s_.v = 0;
      s_.w = turn == heading_error ? 0.0 : std::copysign(p_.max_yaw_rate, heading_error);
      s_.yaw = Wrap(s_.yaw + turn);
      s_.mode = DriveMode::kMoving;
      s_.reason.clear();
      Settle(nav);
      return;
    }
    // Facing the path and still blocked: the way on is through the obstacle, or through a robot
    // that has not moved for 2 s (two robots waiting for each other wait for good). Look for one
    // around it (at most once a second: a search costs a few thousand cells).
    const bool waited = !obstacle && waiting_s_ >= 2.0;
    if (!why.empty() && (obstacle || waited) && p_.detour_radius_m > 0 && since_detour_s_ >= 1.0) {
      since_detour_s_ = 0;
      if (PlanDetour(nav, others)) {
        s_.v = 0;
        s_.w = 0;
        s_.mode = DriveMode::kMoving;
        s_.reason.clear();
        return;
      }
    }
    if (!why.empty()) {
      s_.v = 0;
      s_.w = 0;
      waiting_s_ = obstacle ? 0.0 : waiting_s_ + dt;
      if (s_.mode == DriveMode::kMoving || s_.mode == DriveMode::kBlocked) {
        s_.mode = DriveMode::kBlocked;
        s_.reason = why;
      }
      return;
    }
  }
  waiting_s_ = 0;
  s_.odometer_m += std::abs(v) * dt;
  s_.x = x;
  s_.y = y;
  s_.yaw = Wrap(yaw);
  s_.v = v;
  s_.w = w;
  if (s_.mode == DriveMode::kBlocked) {
    s_.mode = DriveMode::kMoving;
    s_.reason.clear();
  }
  Settle(nav);
}

bool Vehicle::PlanDetour(const NavGrid& nav, const std::vector<Eigen::Vector2d>& others) {
  // Dijkstra over the drivable cells of a disc around the robot (8-connected; a diagonal step
  // needs both of its sides free, so that no corner is cut). The other robots are obstacles
  // where they stand now: a place nearer one than the gap is closed, except within 2.5 cells of
  // the robot where it lies farther from that robot than the robot is now. The first steps away
  // are free, as in Step (two robots that met closer than the gap found no open cell next to them
  // and stood for good: urban-M seed 101, 143 s); farther out the full gap holds, or detours would
  // hug the other robot.
  const double c = nav.cell();
  const double gap = 2 * nav.params().radius_m + c;
  const Eigen::Vector2d here(s_.x, s_.y);
  const auto clear = [&](const Eigen::Vector2d& p) {
    if (!nav.Drivable(p.x(), p.y())) return false;
    const bool next_to_us = (p - here).norm() <= 2.5 * c;
    return std::none_of(others.begin(), others.end(), [&](const Eigen::Vector2d& o) {
      const double d = (o - p).norm();
      return d < gap && !(next_to_us && d > (o - here).norm());
    });
  };
  const int r = static_cast<int>(std::ceil(p_.detour_radius_m / c));
  int ci = 0, cj = 0;
  if (!nav.CellOf(s_.x, s_.y, ci, cj) || path_.size() < 2) return false;
  const int w = 2 * r + 1;
  const auto centre = [&](int a, int b) { return Eigen::Vector2d(nav.origin() + Eigen::Vector2d((ci - r + a + 0.5) * c, (cj - r + b + 0.5) * c)); };
  std::vector<char> free_cell(static_cast<std::size_t>(w) * w, 0);  // each cell tested once
  for (int b = 0; b < w; ++b) {
    for (int a = 0; a < w; ++a) free_cell[static_cast<std::size_t>(b) * w + a] = (a - r) * (a - r) + (b - r) * (b - r) <= r * r && clear(centre(a, b));
  }
  const auto open = [&](int a, int b) { return a >= 0 && b >= 0 && a < w && b < w && free_cell[static_cast<std::size_t>(b) * w + a]; };
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> dist(static_cast<std::size_t>(w) * w, kInf);
  std::vector<int> parent(dist.size(), -1);
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  const int start = r * w + r;
  dist[start] = 0;
  queue.push({0.0F, start});
  while (!queue.empty()) {
    const auto [d, k] = queue.top();
    queue.pop();
    if (d > dist[k]) continue;
    const int a = k % w, b = k / w;
    for (int da = -1; da <= 1; ++da) {
      for (int db = -1; db <= 1; ++db) {
        if ((da == 0 && db == 0) || !open(a + da, b + db)) continue;
        if (da != 0 && db != 0 && (!open(a + da, b) || !open(a, b + db))) continue;
        const int m = (b + db) * w + a + da;
        const float nd = d + static_cast<float>(da != 0 && db != 0 ? c * std::sqrt(2.0) : c);
        if (nd < dist[m]) {
          dist[m] = nd;
          parent[m] = k;
          queue.push({nd, m});
        }
      }
    }
  }
  // Along the path from where the robot is, every 0.1 m: past the first place the robot cannot
  // stand (or 0.5 m on, where the path itself is clear), the point that the detour reaches with
  // the least extra distance (detour length less the path length it replaces).
  const Eigen::Vector2d pos(s_.x, s_.y);
  const auto local = [&](const Eigen::Vector2d& p) {
    int i = 0, j = 0;
    if (!nav.CellOf(p.x(), p.y(), i, j)) return -1;
    const int a = i - ci + r, b = j - cj + r;
    return a < 0 || b < 0 || a >= w || b >= w ? -1 : b * w + a;
  };
  double s = 0, blocked_at = -1, best = 1e18;
  int best_cell = -1;
  Eigen::Vector2d best_point = pos;
  std::size_t best_seg = progress_;
  bool inside = true;
  for (std::size_t k = progress_; k + 1 < path_.size() && inside; ++k) {
    Eigen::Vector2d a = path_[k];
    const Eigen::Vector2d ab = path_[k + 1] - path_[k];
    if (k == progress_ && ab.squaredNorm() > 0) a += std::clamp((pos - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) * ab;
    const double len = (path_[k + 1] - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.1)));
    for (int q = k == progress_ ? 0 : 1; q <= n; ++q) {
      const Eigen::Vector2d p = a + (path_[k + 1] - a) * (static_cast<double>(q) / n);
      const double sp = s + len * q / n;
      if ((p - pos).norm() > p_.detour_radius_m) {
        inside = false;
        break;
      }
      const bool passable = clear(p);
      if (!passable && blocked_at < 0) blocked_at = sp;
      if (!passable || sp < (blocked_at >= 0 ? blocked_at : 0.5)) continue;
      const int cell = local(p);
      if (cell < 0 || dist[cell] == kInf) continue;
      const double extra = dist[cell] - sp;
      if (extra < best) {
        best = extra;
        best_cell = cell;
        best_point = p;
        best_seg = k;
      }
    }
    s += len;
  }
  if (best_cell < 0) return false;
  // The robot's own cell's centre first: from there on, the legs run between cell centres.
  std::vector<Eigen::Vector2d> cells;
  for (int k = best_cell;; k = parent[k]) {
    cells.push_back(centre(k % w, k / w));
    if (k == start) break;
  }
  std::reverse(cells.begin(), cells.end());
  cells.push_back(best_point);
  // Straight legs through drivable cells only (every cell the segment crosses, by a grid walk)
  // and clear of the other robots (checked every 5 cm).
  const auto clear_line = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    if (!CellsDrivable(nav, a, b)) return false;
    const Eigen::Vector2d d = b - a;
    const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / 0.05)));
    for (int q = 1; q <= n; ++q) {
      if (!clear(a + d * (static_cast<double>(q) / n))) return false;
    }
    return true;
  };
  detour_.clear();
  Eigen::Vector2d from = pos;
  for (std::size_t i = 0; i < cells.size();) {
    std::size_t j = i;
    while (j + 1 < cells.size() && clear_line(from, cells[j + 1])) ++j;
    detour_.push_back(cells[j]);
    from = cells[j];
    i = j + 1;
  }
  detour_next_ = 0;
  rejoin_ = best_seg;
  return true;
}

Eigen::Isometry3d Vehicle::T_world_base() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(s_.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(s_.pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(s_.roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(s_.x, s_.y, s_.z);
  return T;
}

Eigen::Isometry3d Vehicle::T_world_sensor() const {
  Eigen::Isometry3d T = T_world_base();
  T.translation() += T.linear() * Eigen::Vector3d(0, 0, p_.sensor_height_m);
  return T;
}

}  // namespace cairn::sim
