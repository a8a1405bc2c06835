#include "cairn/sim/vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cairn::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSubStep = 0.02;  // [s]

double Wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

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

void Vehicle::SubStep(double dt, const NavGrid& nav, const std::vector<Eigen::Vector2d>& others) {
  double v_des = 0, w_des = 0;
  double heading_error = 0;  // to the lookahead point [rad]
  if (s_.mode == DriveMode::kMoving || s_.mode == DriveMode::kBlocked) {
    const Eigen::Vector2d pos(s_.x, s_.y);
    // Progress: the nearest point on the path at or after the segment reached so far.
    double best = 1e18;
    std::size_t best_seg = progress_;
    for (std::size_t k = progress_; k + 1 < path_.size() && k < progress_ + 50; ++k) {
      const Eigen::Vector2d a = path_[k], ab = path_[k + 1] - a;
      const double t = ab.squaredNorm() > 0 ? std::clamp((pos - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
      const double d = (a + t * ab - pos).norm();
      if (d < best) {
        best = d;
        best_seg = k;
      }
    }
    progress_ = best_seg;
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
      const double dx = target.x() - s_.x, dy = target.y() - s_.y;
      const double alpha = Wrap(std::atan2(dy, dx) - s_.yaw);
      heading_error = alpha;
      const double ld = std::max(std::hypot(dx, dy), 1e-3);
      if (std::abs(alpha) > kPi / 3) {
        w_des = std::copysign(p_.max_yaw_rate, alpha);  // turn on the spot
      } else {
        v_des = p_.max_speed_mps * std::max(0.2, 1.0 - std::abs(alpha) / (kPi / 2));
        v_des = std::min(v_des, std::sqrt(2 * p_.max_accel_mps2 * std::max(to_goal - 0.5 * p_.goal_tolerance_m, 0.0)) + 0.05);
        const double kappa = 2 * std::sin(alpha) / ld;
        w_des = v_des * kappa;
        if (std::abs(w_des) > p_.max_yaw_rate) {
          v_des *= p_.max_yaw_rate / std::abs(w_des);
          w_des = std::copysign(p_.max_yaw_rate, w_des);
        }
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
    if (!why.empty() && obstacle && std::abs(heading_error) > 0.1) {
      // The footprint is a disc: turning on the spot is always free. Face the path, then go on.
      s_.v = 0;
      s_.w = std::copysign(p_.max_yaw_rate, heading_error);
      s_.yaw = Wrap(s_.yaw + s_.w * dt);
      s_.mode = DriveMode::kMoving;
      s_.reason.clear();
      Settle(nav);
      return;
    }
    if (!why.empty()) {
      s_.v = 0;
      s_.w = 0;
      if (s_.mode == DriveMode::kMoving || s_.mode == DriveMode::kBlocked) {
        s_.mode = DriveMode::kBlocked;
        s_.reason = why;
      }
      return;
    }
  }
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
