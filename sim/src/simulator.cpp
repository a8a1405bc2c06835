#include "cairn/sim/simulator.hpp"

#include <cmath>
#include <stdexcept>

namespace cairn::sim {

Simulator::Simulator(World world, SimConfig config, std::vector<SimRobotSpec> robots)
    : world_(std::move(world)), config_(config) {
  if (robots.size() > static_cast<std::size_t>(kMaxRobots)) throw std::invalid_argument("too many robots");
  scene_ = std::make_unique<Scene>(world_);
  nav_ = std::make_unique<NavGrid>(world_, *scene_, config_.nav);
  const std::size_t cells = static_cast<std::size_t>(nav_->nx()) * nav_->ny();
  team_seen_.assign(cells, 0);
  for (std::size_t i = 0; i < robots.size(); ++i) {
    Vehicle v(robots[i].vehicle, robots[i].start, *nav_);
    OdometrySim o(robots[i].drift, config_.seed, i);
    BeamTable beams = MakeBeamTable(robots[i].lidar);
    robots_.push_back(Robot{std::move(robots[i]), std::move(beams), v, o, 0, std::vector<std::uint8_t>(cells, 0), 0});
  }
  UpdateBodies();
}

void Simulator::UpdateBodies() {
  std::vector<RobotBody> bodies;
  for (const Robot& r : robots_) {
    const VehicleParams& p = r.vehicle.params();
    bodies.push_back({r.vehicle.T_world_base(), {p.length_m, p.width_m, p.height_m}});
  }
  scene_->SetRobots(bodies);
}

void Simulator::Step(double dt) {
  // Robots move one after another in id order, each seeing the others' latest positions: a
  // fixed order keeps it deterministic.
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    std::vector<Eigen::Vector2d> others;
    for (std::size_t k = 0; k < robots_.size(); ++k) {
      if (k != i) others.emplace_back(robots_[k].vehicle.state().x, robots_[k].vehicle.state().y);
    }
    const Eigen::Isometry3d before = robots_[i].vehicle.T_world_base();
    robots_[i].vehicle.Step(dt, *nav_, others);
    robots_[i].odometry.Update(before, robots_[i].vehicle.T_world_base(), dt);
  }
  time_ += dt;
  UpdateBodies();
}

void Simulator::SetPath(std::size_t robot, std::vector<Eigen::Vector2d> waypoints, std::uint64_t id) {
  robots_.at(robot).vehicle.SetPath(std::move(waypoints), id);
}

void Simulator::FollowInOdometryFrame(std::size_t robot, const std::vector<Eigen::Vector3d>& waypoints_odom, std::uint64_t id) {
  Robot& r = robots_.at(robot);
  const Eigen::Isometry3d T_world_odom_belief = r.vehicle.T_world_base() * r.odometry.T_odom_base().inverse();
  std::vector<Eigen::Vector2d> waypoints;
  for (const auto& p : waypoints_odom) waypoints.push_back((T_world_odom_belief * p).head<2>());
  r.vehicle.SetPath(std::move(waypoints), id);
}

Scan Simulator::TakeScan(std::size_t i) {
  Robot& r = robots_.at(i);
  const Eigen::Isometry3d T = r.vehicle.T_world_sensor();
  Scan scan = CastScan(*scene_, r.spec.lidar, r.beams, T, static_cast<int>(i), Hash(config_.seed, 0x5ca4ull, i, r.scans),
                       config_.scan_noise);
  if (r.scans % static_cast<std::uint64_t>(std::max(1, config_.coverage_every)) == 0) MarkCoverage(r, i, scan, T);
  ++r.scans;
  return scan;
}

void Simulator::MarkCoverage(Robot& r, std::size_t, const Scan& scan, const Eigen::Isometry3d& T_world_sensor) {
  // Along each column: the ground is seen as far as the farthest ground return below the horizon,
  // but not beyond the nearest obstacle below it.
  const LidarModel& m = r.spec.lidar;
  const Eigen::Vector2d o = T_world_sensor.translation().head<2>();
  const double step = nav_->cell();
  // Every other column is enough: at the coverage radius neighbouring columns are 7 cm apart.
  for (int c = 0; c < scan.cols; c += 2) {
    double ground = 0, obstacle = config_.coverage_radius_m;
    for (int row = 0; row < scan.rows; ++row) {
      if (m.elevation_deg[row] >= 0) continue;
      const std::size_t k = scan.Index(row, c);
      if (scan.range[k] <= 0) continue;
      const Eigen::Vector3d p = T_world_sensor * scan.xyz[k].cast<double>();
      const double horiz = (p.head<2>() - o).norm();
      if (p.z() < nav_->Ground(p.x(), p.y()) + 0.15) {
        ground = std::max(ground, horiz);
      } else {
        obstacle = std::min(obstacle, horiz);
      }
    }
    const double reach = std::min({ground, obstacle, config_.coverage_radius_m});
    const double az = m.Azimuth(c);
    const Eigen::Vector3d dir3 = T_world_sensor.linear() * Eigen::Vector3d(std::cos(az), std::sin(az), 0);
    const Eigen::Vector2d dir = dir3.head<2>().normalized();
    for (double s = 0; s <= reach; s += step) {
      const Eigen::Vector2d q = o + s * dir;
      int ci, cj;
      if (!nav_->CellOf(q.x(), q.y(), ci, cj)) break;
      const std::size_t k = nav_->Index(ci, cj);
      if (!nav_->explorable_mask()[k]) continue;
      if (!r.seen[k]) {
        r.seen[k] = 1;
        ++r.seen_cells;
      }
      if (!team_seen_[k]) {
        team_seen_[k] = 1;
        ++team_seen_cells_;
      }
    }
  }
}

double Simulator::CoveredArea() const { return team_seen_cells_ * nav_->cell() * nav_->cell(); }

double Simulator::Coverage() const {
  return nav_->explorable_cells() ? static_cast<double>(team_seen_cells_) / static_cast<double>(nav_->explorable_cells()) : 0.0;
}

double Simulator::CoveredAreaOf(std::size_t i) const { return robots_.at(i).seen_cells * nav_->cell() * nav_->cell(); }

}  // namespace cairn::sim
