// How well the ground laid between a scan's rings lies on the world's ground (cairn bench
// ring-ground): per world type, single VLP-16 scans from random explorable places (the sensor
// level, 0.75 m over the drivable surface, heading random; the cloud sanitized and downsampled at
// 0.1 m as the mapper keeps it), laid by topo::GroundBetweenRings with the given configuration, and every laid point checked against the simulator's navigation grid:
// how far it lies from the drivable surface under it (terrain, sidewalk or ramp) and whether it
// lies in a cell an obstacle stands in. The grid's step test is 4 cm between neighbouring cells
// in the bench (half the vehicle's 8 cm step), so ground laid a few centimetres off reads as a
// step; the shares beyond 5 and 10 cm say how often.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/topo/traversability.hpp"

namespace cairn::evaluation {

struct RingGroundOptions {
  std::vector<std::string> worlds = {"urban", "campus", "industrial", "suburban", "open"};
  char size = 'M';
  std::uint64_t world_seed = 101;
  int scans = 40;                 ///< places per world
  std::uint64_t seed = 1;         ///< the places and the LiDAR noise
  topo::RingGroundConfig config;  ///< the walk (max_gap_m must be > 0)
};

struct RingGroundRow {
  std::string world;
  int scans = 0;
  std::size_t laid = 0;        ///< laid points inside the world
  double mean_abs_m = 0;       ///< mean distance from the drivable surface [m]
  double off_5cm = 0;          ///< share more than 5 cm off
  double off_10cm = 0;         ///< share more than 10 cm off
  double in_obstacle = 0;      ///< share in a cell an obstacle stands in
};

struct RingGroundReport {
  std::vector<RingGroundRow> rows;
  std::string markdown;
};

/// Errors name an unknown world, a bad size or a configuration that lays nothing.
Result<RingGroundReport> RunRingGround(const RingGroundOptions& options);

}  // namespace cairn::evaluation
