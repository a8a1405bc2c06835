// Procedural, seeded worlds that stress what the paper stresses, and the world of a real route.
//
//   urban       dense blocks, narrow alleys, parked cars, poles, trees, curbs with ramps
//   campus      large buildings, plazas, ring roads (loops)
//   industrial  warehouses and rows of identical containers (descriptor aliasing)
//   suburban    houses along long roads, cul-de-sacs (few loop opportunities)
//   open        a playground with sparse features
//   kitti       roads along a KITTI trajectory with buildings, trees and cars beside them
//
// Sizes S, M, L are about 60, 150 and 400 m across. Same spec, same world, on any machine.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/sim/world.hpp"

namespace cairn::sim {

struct WorldSpec {
  std::string name = "urban";
  char size = 'S';
  std::uint64_t seed = 1;
  std::string file;  ///< kitti: the poses file (KITTI 3x4 format); file: the world file
};

struct WorldInfo {
  const char* name;
  const char* summary;
  bool generated = true;  ///< made from a size and a seed alone (kitti and file need a --file)
};
const std::vector<WorldInfo>& WorldCatalog();

/// Side length of a size class [m].
double SizeMetres(char size);

/// Builds the world, or says what is wrong with the spec (unknown name or size, unreadable file).
Result<World> MakeWorld(const WorldSpec& spec);

/// KITTI poses (12 floats a line, camera frame: x right, y down, z forward) to planar poses in a
/// z-up world frame (x forward of the first camera pose, y left).
Result<std::vector<Pose2>> LoadKittiRoute(const std::string& path);

}  // namespace cairn::sim
