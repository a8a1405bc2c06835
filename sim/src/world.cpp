#include "cairn/sim/world.hpp"

#include <algorithm>
#include <cmath>

namespace cairn::sim {

const char* ToString(Material m) {
  switch (m) {
    case Material::kGround: return "ground";
    case Material::kRoad: return "road";
    case Material::kSidewalk: return "sidewalk";
    case Material::kRamp: return "ramp";
    case Material::kBuilding: return "building";
    case Material::kWall: return "wall";
    case Material::kCar: return "car";
    case Material::kPole: return "pole";
    case Material::kTrunk: return "trunk";
    case Material::kFoliage: return "foliage";
    case Material::kContainer: return "container";
    case Material::kFence: return "fence";
    case Material::kProp: return "prop";
    case Material::kRobot: return "robot";
  }
  return "?";
}

bool Walkable(Material m) {
  return m == Material::kGround || m == Material::kRoad || m == Material::kSidewalk || m == Material::kRamp;
}

float Reflectivity(Material m) {
  switch (m) {
    case Material::kGround: return 0.25f;
    case Material::kRoad: return 0.12f;
    case Material::kSidewalk: return 0.35f;
    case Material::kRamp: return 0.35f;
    case Material::kBuilding: return 0.55f;
    case Material::kWall: return 0.5f;
    case Material::kCar: return 0.8f;
    case Material::kPole: return 0.6f;
    case Material::kTrunk: return 0.3f;
    case Material::kFoliage: return 0.2f;
    case Material::kContainer: return 0.7f;
    case Material::kFence: return 0.45f;
    case Material::kProp: return 0.5f;
    case Material::kRobot: return 0.9f;
  }
  return 0.5f;
}

double Terrain::Height(double x, double y) const {
  if (nx < 2 || ny < 2) return z.empty() ? 0.0 : z[0];
  const double fx = std::clamp((x - origin.x()) / cell, 0.0, static_cast<double>(nx - 1) - 1e-9);
  const double fy = std::clamp((y - origin.y()) / cell, 0.0, static_cast<double>(ny - 1) - 1e-9);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const double tx = fx - ix, ty = fy - iy;
  auto at = [&](int i, int j) { return static_cast<double>(z[static_cast<std::size_t>(j) * nx + i]); };
  return (1 - ty) * ((1 - tx) * at(ix, iy) + tx * at(ix + 1, iy)) + ty * ((1 - tx) * at(ix, iy + 1) + tx * at(ix + 1, iy + 1));
}

Eigen::Vector3d Terrain::Normal(double x, double y) const {
  const double h = std::max(cell * 0.25, 0.05);
  const double dzdx = (Height(x + h, y) - Height(x - h, y)) / (2 * h);
  const double dzdy = (Height(x, y + h) - Height(x, y - h)) / (2 * h);
  return Eigen::Vector3d(-dzdx, -dzdy, 1.0).normalized();
}

Terrain FlatTerrain(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double z, double cell) {
  Terrain t;
  t.origin = min - Eigen::Vector2d(cell, cell);
  t.cell = cell;
  t.nx = static_cast<int>(std::ceil((max.x() - min.x()) / cell)) + 3;
  t.ny = static_cast<int>(std::ceil((max.y() - min.y()) / cell)) + 3;
  t.z.assign(static_cast<std::size_t>(t.nx) * t.ny, static_cast<float>(z));
  return t;
}

}  // namespace cairn::sim
