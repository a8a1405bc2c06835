// Ground truth of where a vehicle can be: a 2-D grid over the world with the ground height, what
// blocks each cell (an obstacle within the vehicle's height, a step higher than it can climb, a
// slope too steep), the clearance to the nearest blocked cell, and the explorable area (drivable
// and reachable from the start poses) that coverage is measured against.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "cairn/sim/scene.hpp"
#include "cairn/sim/world.hpp"

namespace cairn::sim {

struct NavParams {
  double cell_m = 0.1;
  double max_step_m = 0.08;     ///< highest step the vehicle climbs [m]
  double max_slope_deg = 15;
  double height_m = 1.0;        ///< the vehicle's height: anything lower above ground blocks it [m]
  double radius_m = 0.45;       ///< footprint radius [m]
};

enum class CellState : std::uint8_t { kFree, kObstacle, kStep, kSlope };

class NavGrid {
 public:
  NavGrid(const World& world, const Scene& scene, NavParams params);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double cell() const { return params_.cell_m; }
  const NavParams& params() const { return params_; }
  Eigen::Vector2d origin() const { return origin_; }

  bool Inside(double x, double y) const;
  /// Height of the drivable surface (terrain, sidewalk, ramp) under (x, y) [m].
  double Ground(double x, double y) const;
  CellState State(double x, double y) const;
  /// Distance from (x, y)'s cell to the nearest blocked cell [m] (large far from everything).
  double Clearance(double x, double y) const;
  /// A disc of the vehicle's radius centred at (x, y) touches nothing blocked (conservative by a
  /// cell diagonal, so that the real geometry is never entered).
  bool Drivable(double x, double y) const;
  /// Drivable and reachable from the world's start poses.
  bool Explorable(double x, double y) const;
  double ExplorableArea() const { return explorable_cells_ * params_.cell_m * params_.cell_m; }
  std::size_t explorable_cells() const { return explorable_cells_; }

  std::size_t Index(int i, int j) const { return static_cast<std::size_t>(j) * nx_ + i; }
  bool CellOf(double x, double y, int& i, int& j) const;
  const std::vector<std::uint8_t>& explorable_mask() const { return explorable_; }

 private:
  NavParams params_;
  Eigen::Vector2d origin_;
  int nx_ = 0, ny_ = 0;
  std::vector<float> ground_;
  std::vector<CellState> state_;
  std::vector<float> clearance_;
  std::vector<std::uint8_t> explorable_;
  std::size_t explorable_cells_ = 0;
};

/// Exact Euclidean distance transform (Felzenszwalb & Huttenlocher) of `blocked` on an nx by ny
/// grid, in cells.
std::vector<float> DistanceTransform(const std::vector<std::uint8_t>& blocked, int nx, int ny);

}  // namespace cairn::sim
