// Worlds from files: a YAML of primitives and meshes (PLY, OBJ). Format (every key optional but
// `bounds`; unknown keys are errors naming their path):
//
//   name: my_world
//   bounds: [[-30, -30], [30, 30]]          # playable area, x/y min and max [m]
//   ground: {z: 0}                          # flat ground height (default 0)
//   boxes:     [{center: [x, y, z], size: [sx, sy, sz], yaw: 0.0, material: building}]
//   cylinders: [{center: [x, y], radius: 0.2, z: [0, 3], material: pole}]
//   meshes:    [{file: chair.ply, position: [x, y, z], yaw: 0.0, scale: 1.0, material: prop}]
//   spawns:    [[x, y, yaw], ...]           # start poses (default: a column at the west edge)
//
// Mesh paths are relative to the world file. Materials: ground road sidewalk ramp building wall
// car pole trunk foliage container fence prop.
#pragma once

#include <string>

#include "cairn/result.hpp"
#include "cairn/sim/world.hpp"

namespace cairn::sim {

Result<World> LoadWorldFile(const std::string& path);

/// Triangle meshes: PLY (ascii or binary little-endian; vertex x y z as float or double, faces
/// as a list of vertex indices, polygons fanned into triangles) and OBJ (v and f lines).
Result<Mesh> LoadMesh(const std::string& path);

}  // namespace cairn::sim
