// Pictures a person can look at: a top-down map of a world (obstacles by material, drivable
// and explorable ground, start poses, optional trajectories) as PNG, and scans as PCD files.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/sim/lidar.hpp"
#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/world.hpp"

namespace cairn::sim {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< width * height * 3, row 0 at the top

  void Set(int x, int y, std::array<std::uint8_t, 3> c);
};

struct Trajectory {
  std::string label;
  std::vector<Eigen::Vector2d> points;
};

struct RenderOptions {
  double metres_per_pixel = 0.1;
  std::vector<Trajectory> trajectories;
  std::vector<Eigen::Vector2d> marks;  ///< drawn as rings (e.g. loop closures)
  /// Thin dark lines under the trajectories (e.g. a robot's topological graph, world frame).
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> segments;
  /// Thin lines in the trajectories' colours, by the same index (e.g. each robot's plan).
  std::vector<Trajectory> paths;
  /// Small filled squares (e.g. task viewpoints), and a second kind in another colour (goals).
  std::vector<Eigen::Vector2d> points, goals;
  /// Per nav cell (NavGrid::Index): explorable ground so marked is tinted (e.g. seen by a LiDAR).
  const std::vector<std::uint8_t>* tint = nullptr;
};

/// Top-down map: blocked cells coloured by the tallest thing there, explorable ground light,
/// drivable-but-unreachable ground grey, start poses as arrows, trajectories in colour.
Image RenderTopDown(const World& world, const NavGrid& nav, const RenderOptions& options);

Result<void> WritePng(const std::string& path, const Image& image);

/// The range image of a scan (rows = elevation, columns = azimuth), near bright, far dark,
/// no return black; each row repeated `row_scale` times so that 16 rows stay visible.
Image RenderRangeImage(const Scan& scan, double max_range_m, int row_scale = 4);

/// An organized PCD (ASCII-free binary), fields x y z intensity ring column time; points without a
/// return are NaN so that the H x W structure stays.
Result<void> WritePcd(const std::string& path, const Scan& scan);

/// Colour of a material in renders.
std::array<std::uint8_t, 3> MaterialColor(Material m);

}  // namespace cairn::sim
