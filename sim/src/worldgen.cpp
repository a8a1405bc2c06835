#include "cairn/sim/worldgen.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "cairn/geometry/trajectory.hpp"
#include "cairn/sim/rng.hpp"
#include "cairn/sim/world_file.hpp"

namespace cairn::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Coarse 2-D occupancy for placement: keeps objects from overlapping each other and the roads.
class Occupancy {
 public:
  Occupancy(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double cell = 0.5)
      : min_(min), cell_(cell),
        nx_(static_cast<int>(std::ceil((max.x() - min.x()) / cell)) + 1),
        ny_(static_cast<int>(std::ceil((max.y() - min.y()) / cell)) + 1),
        bits_(static_cast<std::size_t>(nx_) * ny_, 0) {}

  /// True if the rotated rectangle (plus margin) touches nothing marked.
  bool Free(double cx, double cy, double sx, double sy, double yaw, double margin = 0.3) const {
    bool free = true;
    Visit(cx, cy, sx + 2 * margin, sy + 2 * margin, yaw, [&](std::size_t i) { free = free && !bits_[i]; });
    return free;
  }
  void Mark(double cx, double cy, double sx, double sy, double yaw) {
    Visit(cx, cy, sx, sy, yaw, [&](std::size_t i) { bits_[i] = 1; });
  }
  bool Inside(double x, double y, double r, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) const {
    return x - r >= lo.x() && x + r <= hi.x() && y - r >= lo.y() && y + r <= hi.y();
  }

 private:
  template <class F>
  void Visit(double cx, double cy, double sx, double sy, double yaw, F f) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double ex = 0.5 * (std::abs(c) * sx + std::abs(s) * sy), ey = 0.5 * (std::abs(s) * sx + std::abs(c) * sy);
    const int x0 = std::max(0, static_cast<int>((cx - ex - min_.x()) / cell_));
    const int x1 = std::min(nx_ - 1, static_cast<int>((cx + ex - min_.x()) / cell_));
    const int y0 = std::max(0, static_cast<int>((cy - ey - min_.y()) / cell_));
    const int y1 = std::min(ny_ - 1, static_cast<int>((cy + ey - min_.y()) / cell_));
    for (int j = y0; j <= y1; ++j) {
      for (int i = x0; i <= x1; ++i) {
        const double px = min_.x() + (i + 0.5) * cell_ - cx, py = min_.y() + (j + 0.5) * cell_ - cy;
        const double lx = c * px + s * py, ly = -s * px + c * py;
        if (std::abs(lx) <= 0.5 * sx + cell_ && std::abs(ly) <= 0.5 * sy + cell_) f(static_cast<std::size_t>(j) * nx_ + i);
      }
    }
  }
  Eigen::Vector2d min_;
  double cell_;
  int nx_, ny_;
  std::vector<std::uint8_t> bits_;
};

class Builder {
 public:
  Builder(World& w, std::uint64_t seed) : w_(w), rng_(seed, 1), occ_(w.min, w.max) {}

  Stream& rng() { return rng_; }
  Occupancy& occ() { return occ_; }
  double Ground(double x, double y) const { return w_.terrain.Height(x, y); }

  void Box(double cx, double cy, double z0, double sx, double sy, double sz, double yaw, Material m, bool mark = true) {
    w_.boxes.push_back({{cx, cy, z0 + 0.5 * sz}, {sx, sy, sz}, yaw, m});
    if (mark) occ_.Mark(cx, cy, sx, sy, yaw);
  }
  /// A box standing on the ground (sunk 0.3 m so that slopes leave no gap under it).
  void StandingBox(double cx, double cy, double sx, double sy, double sz, double yaw, Material m) {
    const double z = Ground(cx, cy) - 0.3;
    Box(cx, cy, z, sx, sy, sz + 0.3, yaw, m);
  }
  bool TryStandingBox(double cx, double cy, double sx, double sy, double sz, double yaw, Material m, double margin) {
    if (!occ_.Inside(cx, cy, 0.5 * std::hypot(sx, sy), w_.min, w_.max)) return false;
    if (!occ_.Free(cx, cy, sx, sy, yaw, margin)) return false;
    StandingBox(cx, cy, sx, sy, sz, yaw, m);
    return true;
  }
  void Pole(double x, double y, double r, double h, Material m = Material::kPole) {
    const double z = Ground(x, y) - 0.3;
    w_.cylinders.push_back({{x, y}, r, z, z + h + 0.3, m});
    occ_.Mark(x, y, 2 * r, 2 * r, 0);
  }
  bool TryTree(double x, double y, double margin = 0.5) {
    const double crown = rng_.Uniform(1.2, 2.4);
    if (!occ_.Inside(x, y, crown, w_.min, w_.max) || !occ_.Free(x, y, 0.6, 0.6, 0, margin)) return false;
    const double trunk_h = rng_.Uniform(2.2, 3.5);
    Pole(x, y, rng_.Uniform(0.12, 0.25), trunk_h, Material::kTrunk);
    Sphere(x, y, Ground(x, y) + trunk_h + 0.7 * crown, crown, Material::kFoliage);
    return true;
  }
  bool TryCar(double x, double y, double yaw) {
    if (!occ_.Inside(x, y, 2.5, w_.min, w_.max) || !occ_.Free(x, y, 4.4, 1.9, yaw, 0.2)) return false;
    const double z = Ground(x, y);
    Box(x, y, z + 0.25, 4.3, 1.8, 0.75, yaw, Material::kCar);  // body (a gap under it, like a real car)
    const double c = std::cos(yaw), s = std::sin(yaw), back = -0.3;
    Box(x + c * back, y + s * back, z + 1.0, 2.3, 1.6, 0.5, yaw, Material::kCar, false);  // cabin
    return true;
  }
  /// An icosphere of radius r (subdivided twice: 320 triangles).
  void Sphere(double cx, double cy, double cz, double r, Material m) {
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                      {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
    std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                      {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (auto& p : v) p.normalize();
    for (int level = 0; level < 2; ++level) {
      std::vector<Eigen::Vector3i> next;
      for (const auto& tri : f) {
        int mid[3];
        for (int e = 0; e < 3; ++e) {
          v.push_back((v[tri[e]] + v[tri[(e + 1) % 3]]).normalized());
          mid[e] = static_cast<int>(v.size()) - 1;
        }
        next.push_back({tri[0], mid[0], mid[2]});
        next.push_back({tri[1], mid[1], mid[0]});
        next.push_back({tri[2], mid[2], mid[1]});
        next.push_back({mid[0], mid[1], mid[2]});
      }
      f.swap(next);
    }
    Mesh mesh;
    mesh.material = m;
    for (const auto& p : v) mesh.vertices.push_back((Eigen::Vector3d(cx, cy, cz) + r * p).cast<float>());
    mesh.triangles = f;
    w_.meshes.push_back(std::move(mesh));
  }
  /// A house: walls (box) with a gable roof (prism) along its x axis.
  void House(double cx, double cy, double sx, double sy, double wall_h, double roof_h, double yaw) {
    StandingBox(cx, cy, sx, sy, wall_h, yaw, Material::kBuilding);
    const double z = Ground(cx, cy) + wall_h;
    const double c = std::cos(yaw), s = std::sin(yaw);
    auto P = [&](double lx, double ly, double lz) {
      return Eigen::Vector3f(static_cast<float>(cx + c * lx - s * ly), static_cast<float>(cy + s * lx + c * ly),
                             static_cast<float>(z + lz));
    };
    const double hx = 0.5 * sx + 0.3, hy = 0.5 * sy + 0.3;
    Mesh roof;
    roof.material = Material::kBuilding;
    roof.vertices = {P(-hx, -hy, 0), P(hx, -hy, 0), P(hx, hy, 0), P(-hx, hy, 0), P(-hx, 0, roof_h), P(hx, 0, roof_h)};
    roof.triangles = {{0, 1, 5}, {0, 5, 4}, {3, 4, 5}, {3, 5, 2}, {0, 4, 3}, {1, 2, 5}, {0, 3, 2}, {0, 2, 1}};
    w_.meshes.push_back(std::move(roof));
  }
  /// A walkable wedge rising from `z0` at (x0,y0) to z0+h over `length` along `yaw`, `width` wide.
  void Ramp(double x0, double y0, double z0, double length, double width, double h, double yaw) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    auto P = [&](double lx, double ly, double lz) {
      return Eigen::Vector3f(static_cast<float>(x0 + c * lx - s * ly), static_cast<float>(y0 + s * lx + c * ly),
                             static_cast<float>(z0 + lz));
    };
    Mesh ramp;
    ramp.material = Material::kRamp;
    const double hw = 0.5 * width;
    ramp.vertices = {P(0, -hw, -0.05), P(length, -hw, -0.05), P(length, hw, -0.05), P(0, hw, -0.05),
                     P(length, -hw, h),  P(length, hw, h)};
    ramp.triangles = {{0, 1, 4}, {0, 4, 5}, {0, 5, 3}, {1, 2, 5}, {1, 5, 4}, {3, 5, 2}, {0, 3, 2}, {0, 2, 1}};
    w_.meshes.push_back(std::move(ramp));
  }
  /// Keeps an area free of generated objects (the deployment area).
  void Reserve(double cx, double cy, double sx, double sy, double yaw = 0) { occ_.Mark(cx, cy, sx, sy, yaw); }
  /// The deployment area: eight start poses facing `yaw`, in two columns 3 m apart and four
  /// rows 3 m apart, starting at (x, y) and going forward; reserved against other objects.
  void Spawns(double x, double y, double yaw) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    for (int i = 0; i < 8; ++i) {
      const double lateral = (i % 2 ? -1.5 : 1.5), ahead = 3.0 * (i / 2);
      w_.spawns.push_back({x + c * ahead - s * lateral, y + s * ahead + c * lateral, yaw});
    }
    Reserve(x + c * 4.5, y + s * 4.5, 14.0, 6.0, yaw);
  }

 private:
  World& w_;
  Stream rng_;
  Occupancy occ_;
};

// Gentle ground: a few long waves, slopes of a few degrees at most.
Terrain WavyTerrain(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double amplitude, std::uint64_t seed) {
  Terrain t = FlatTerrain(min, max, 0.0, 2.0);
  Stream rng(seed, 2);
  struct Wave {
    double kx, ky, phase, a;
  };
  std::vector<Wave> waves;
  for (int i = 0; i < 3; ++i) {
    const double wl = rng.Uniform(50, 140), dir = rng.Uniform(0, kPi);
    waves.push_back({2 * kPi / wl * std::cos(dir), 2 * kPi / wl * std::sin(dir), rng.Uniform(0, 2 * kPi), amplitude / 3});
  }
  for (int j = 0; j < t.ny; ++j) {
    for (int i = 0; i < t.nx; ++i) {
      const double x = t.origin.x() + i * t.cell, y = t.origin.y() + j * t.cell;
      double z = 0;
      for (const auto& w : waves) z += w.a * std::sin(w.kx * x + w.ky * y + w.phase);
      t.z[static_cast<std::size_t>(j) * t.nx + i] = static_cast<float>(z);
    }
  }
  return t;
}

World Base(const std::string& name, char size, double amplitude, std::uint64_t seed) {
  World w;
  const double half = 0.5 * SizeMetres(size);
  w.name = name + "-" + std::string(1, size);
  w.min = {-half, -half};
  w.max = {half, half};
  w.terrain = amplitude > 0 ? WavyTerrain(w.min, w.max, amplitude, seed) : FlatTerrain(w.min, w.max);
  return w;
}

// A perimeter wall so that nothing drives off the world.
void Perimeter(Builder& b, const World& w, Material m = Material::kWall, double h = 2.5) {
  const double t = 0.4;
  const Eigen::Vector2d c = 0.5 * (w.min + w.max), e = w.max - w.min;
  b.Box(c.x(), w.min.y() - t / 2, b.Ground(c.x(), w.min.y()) - 0.5, e.x() + 2 * t, t, h + 0.5, 0, m);
  b.Box(c.x(), w.max.y() + t / 2, b.Ground(c.x(), w.max.y()) - 0.5, e.x() + 2 * t, t, h + 0.5, 0, m);
  b.Box(w.min.x() - t / 2, c.y(), b.Ground(w.min.x(), c.y()) - 0.5, t, e.y(), h + 0.5, 0, m);
  b.Box(w.max.x() + t / 2, c.y(), b.Ground(w.max.x(), c.y()) - 0.5, t, e.y(), h + 0.5, 0, m);
}

// Dense blocks between roads; sidewalks with curbs and ramps; alleys; cars, poles, trees.
World Urban(char size, std::uint64_t seed) {
  World w = Base("urban", size, 0.0, seed);
  Builder b(w, seed);
  const double road = 8.0, curb = 0.15;
  const double extent = w.max.x() - w.min.x();
  const int blocks = std::max(2, static_cast<int>(std::round(extent / 30.0)));
  const double pitch = extent / blocks;  // road centre to road centre
  std::vector<double> lines;             // road centre lines (same in x and y)
  for (int i = 0; i <= blocks; ++i) lines.push_back(w.min.x() + i * pitch);
  // Deployment on the first inner north-south road, facing north.
  b.Spawns(lines[1], 0.5 * (lines[blocks / 2] + lines[blocks / 2 + 1]) - 6.0, kPi / 2);
  // Block interiors: raised sidewalks around (with ramps: curb cuts), buildings inside, and
  // sometimes an alley at road level through the whole block.
  const double walk = 3.0;
  for (int bx = 0; bx < blocks; ++bx) {
    for (int by = 0; by < blocks; ++by) {
      const double x0 = lines[bx] + road / 2, x1 = lines[bx + 1] - road / 2;
      const double y0 = lines[by] + road / 2, y1 = lines[by + 1] - road / 2;
      const double cy = 0.5 * (y0 + y1);
      const double alley_w = 4.0;
      const bool alley = b.rng().Uniform() < 0.6 && (x1 - x0) > 2 * walk + alley_w + 10;
      const double ax = alley ? b.rng().Uniform(x0 + walk + 5 + alley_w / 2, x1 - walk - 5 - alley_w / 2) : 0.0;
      // Sidewalk slabs; the alley cuts the north and south ones.
      std::vector<std::pair<double, double>> ns = alley ? std::vector<std::pair<double, double>>{{x0, ax - alley_w / 2}, {ax + alley_w / 2, x1}}
                                                        : std::vector<std::pair<double, double>>{{x0, x1}};
      for (const auto& [sx0, sx1] : ns) {
        const double mx = 0.5 * (sx0 + sx1);
        b.Box(mx, y0 + walk / 2, -0.3, sx1 - sx0, walk, 0.3 + curb, 0, Material::kSidewalk, false);
        b.Box(mx, y1 - walk / 2, -0.3, sx1 - sx0, walk, 0.3 + curb, 0, Material::kSidewalk, false);
        b.Ramp(mx, y0 - 1.5, 0.0, 1.5, 3.0, curb, kPi / 2);
        b.Ramp(mx, y1 + 1.5, 0.0, 1.5, 3.0, curb, -kPi / 2);
      }
      b.Box(x0 + walk / 2, cy, -0.3, walk, y1 - y0 - 2 * walk, 0.3 + curb, 0, Material::kSidewalk, false);
      b.Box(x1 - walk / 2, cy, -0.3, walk, y1 - y0 - 2 * walk, 0.3 + curb, 0, Material::kSidewalk, false);
      b.Ramp(x0 - 1.5, cy, 0.0, 1.5, 3.0, curb, 0.0);
      b.Ramp(x1 + 1.5, cy, 0.0, 1.5, 3.0, curb, kPi);
      // Buildings fill the block inside the sidewalks, on both sides of the alley.
      const double ix0 = x0 + walk, ix1 = x1 - walk, iy0 = y0 + walk, iy1 = y1 - walk;
      if (alley) b.Reserve(ax, cy, alley_w, y1 - y0);
      std::vector<std::pair<double, double>> spans = alley ? std::vector<std::pair<double, double>>{{ix0, ax - alley_w / 2}, {ax + alley_w / 2, ix1}}
                                                           : std::vector<std::pair<double, double>>{{ix0, ix1}};
      for (const auto& [sx0, sx1] : spans) {
        const int n = 1 + static_cast<int>(b.rng().Below(3));  // one to three buildings along y
        const double seg = (iy1 - iy0) / n;
        for (int k = 0; k < n; ++k) {
          const double h = b.rng().Uniform(6, 24), inset = b.rng().Uniform(0.2, 1.0);
          const double gap = n > 1 ? 1.2 : 0.0;  // narrow passages between buildings
          if (sx1 - sx0 - 2 * inset < 3 || seg - 2 * inset - gap < 3) continue;
          b.Box(0.5 * (sx0 + sx1), iy0 + (k + 0.5) * seg, -0.3, sx1 - sx0 - 2 * inset, seg - 2 * inset - gap, h + 0.3, 0,
                Material::kBuilding);
        }
      }
      // Poles and trees along the sidewalks' outer edges.
      for (double x = x0 + 3; x < x1 - 3; x += b.rng().Uniform(9, 16)) {
        if (alley && std::abs(x - ax) < alley_w) continue;
        if (b.rng().Uniform() < 0.5) {
          if (b.occ().Free(x, y0 + 0.4, 0.3, 0.3, 0, 0.5)) b.Pole(x, y0 + 0.4, 0.12, 5.0);
        } else {
          b.TryTree(x, y0 + 0.6, 0.1);
        }
        if (b.rng().Uniform() < 0.5) b.TryTree(x + 2, y1 - 0.6, 0.1);
      }
    }
  }
  // Parked cars along the roads, next to the curb, some gaps.
  for (std::size_t i = 0; i < lines.size(); ++i) {
    for (double t = w.min.x() + 8; t < w.max.x() - 8; t += b.rng().Uniform(5.5, 11)) {
      const double side = b.rng().Uniform() < 0.5 ? 1.0 : -1.0;
      const double off = side * (road / 2 - 1.1);
      if (b.rng().Uniform() < 0.55) b.TryCar(t, lines[i] + off, 0.0);
      if (b.rng().Uniform() < 0.55) b.TryCar(lines[i] + off, t, kPi / 2);
    }
  }
  Perimeter(b, w);
  return w;
}

World Campus(char size, std::uint64_t seed) {
  World w = Base("campus", size, 0.6, seed);
  Builder b(w, seed);
  b.Spawns(w.min.x() + 5, 0.0, 0.0);
  const double extent = w.max.x() - w.min.x();
  const int cells = std::max(2, static_cast<int>(std::round(extent / 60.0)));
  const double pitch = extent / cells;
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      const double cx = w.min.x() + (i + 0.5) * pitch, cy = w.min.y() + (j + 0.5) * pitch;
      // A large building, sometimes L-shaped, off-centre, leaving a plaza and a ring road.
      const double bw = b.rng().Uniform(0.3, 0.45) * pitch, bd = b.rng().Uniform(0.25, 0.4) * pitch;
      const double ox = b.rng().Uniform(-0.08, 0.08) * pitch, oy = b.rng().Uniform(-0.08, 0.08) * pitch;
      const double yaw = b.rng().Uniform() < 0.3 ? b.rng().Uniform(-0.3, 0.3) : 0.0;
      const double h = b.rng().Uniform(9, 22);
      b.StandingBox(cx + ox, cy + oy, bw, bd, h, yaw, Material::kBuilding);
      if (b.rng().Uniform() < 0.5) {
        const double wing = b.rng().Uniform(0.12, 0.2) * pitch;
        b.StandingBox(cx + ox + 0.5 * bw - 0.5 * wing, cy + oy + 0.5 * bd + 0.25 * pitch * 0.5, wing, 0.25 * pitch, h * 0.7,
                      yaw, Material::kBuilding);
      }
      // Plaza furniture: trees in rows, benches, lamp poles.
      for (int k = 0; k < 10; ++k) {
        const double a = b.rng().Uniform(0, 2 * kPi), r = b.rng().Uniform(0.3, 0.48) * pitch;
        const double x = cx + r * std::cos(a), y = cy + r * std::sin(a);
        if (b.rng().Uniform() < 0.6) {
          b.TryTree(x, y, 1.0);
        } else if (b.rng().Uniform() < 0.5) {
          b.TryStandingBox(x, y, 1.8, 0.5, 0.45, a, Material::kProp, 0.8);
        } else if (b.occ().Free(x, y, 0.3, 0.3, 0, 1.0)) {
          b.Pole(x, y, 0.1, 4.5);
        }
      }
    }
  }
  Perimeter(b, w);
  return w;
}

World Industrial(char size, std::uint64_t seed) {
  World w = Base("industrial", size, 0.15, seed);
  Builder b(w, seed);
  const double extent = w.max.x() - w.min.x();
  // Bands along y: warehouses (north, south), roads, container yards in the middle.
  const double yard = 0.15 * extent, wh_y = 0.32 * extent, wh_depth = std::min(20.0, 0.14 * extent);
  b.Spawns(w.min.x() + 5, -0.5 * (yard + wh_y - wh_depth / 2), 0.0);
  const int warehouses = std::max(1, static_cast<int>(extent / 55));
  for (int i = 0; i < warehouses; ++i) {
    const double x = w.min.x() + (i + 0.5) * extent / warehouses;
    const double len = std::min(40.0, 0.8 * extent / warehouses);
    for (double y : {wh_y, -wh_y}) b.TryStandingBox(x, y, len, wh_depth, b.rng().Uniform(8, 12), 0, Material::kBuilding, 1.0);
  }
  // Container rows: 2.44 m wide, 12.19 m long, stacked 1-3 high, pairs of rows with 6 m aisles.
  for (double y = -yard + 1.22; y + 2.5 + 1.22 <= yard; y += 2.44 * 2 + 6.0) {  // rows stay inside the yard
    for (double x = w.min.x() + 14; x < w.max.x() - 8; x += 12.19 + 0.4) {
      if (b.rng().Uniform() < 0.12) continue;  // gaps make cross aisles
      // Two containers side by side, 6 cm apart (the yard is laid out on its own grid).
      for (double dy : {0.0, 2.5}) {
        const int stack = 1 + static_cast<int>(b.rng().Below(3));
        b.StandingBox(x, y + dy, 12.19, 2.44, 2.59 * stack, 0, Material::kContainer);
      }
    }
  }
  // Light poles along the roads, a few trucks (boxes).
  for (double x = w.min.x() + 12; x < w.max.x() - 5; x += 18) {
    for (double y : {yard + 3.0, -yard - 3.0}) {
      if (b.occ().Free(x, y, 0.3, 0.3, 0, 1.5)) b.Pole(x, y, 0.15, 9.0);
    }
  }
  for (int k = 0; k < static_cast<int>(extent / 20); ++k) {
    b.TryStandingBox(b.rng().Uniform(w.min.x(), w.max.x()), b.rng().Uniform(w.min.y(), w.max.y()), 8.0, 2.5, 3.2,
                     b.rng().Uniform() < 0.5 ? 0.0 : kPi / 2, Material::kCar, 1.5);
  }
  Perimeter(b, w, Material::kFence, 2.2);
  return w;
}

// A main road with cul-de-sacs branching off it; houses on hedged lots open to the road, so
// the roads form a tree: few loops, long dead ends.
World Suburban(char size, std::uint64_t seed) {
  World w = Base("suburban", size, 0.8, seed);
  Builder b(w, seed);
  b.Spawns(w.min.x() + 5, 0.0, 0.0);
  const double extent = w.max.x() - w.min.x(), half = 0.5 * extent;
  const double road = 7.0, lot_w = 18.0, lot_d = 22.0, hedge = 0.5, hedge_h = 1.6;
  struct Street {
    double x, end_north, end_south;
  };
  std::vector<Street> streets;
  const int n = std::max(1, static_cast<int>(extent / 60));
  for (int i = 0; i < n; ++i) {
    const double x = w.min.x() + (i + 0.5) * extent / n + b.rng().Uniform(-5, 5);
    streets.push_back({x, b.rng().Uniform(0.45, 0.9) * half, -b.rng().Uniform(0.45, 0.9) * half});
  }
  auto on_road = [&](double x, double y, double margin) {
    if (std::abs(y) < road / 2 + margin) return true;
    for (const Street& st : streets) {
      if (std::abs(x - st.x) < road / 2 + margin && y < st.end_north + margin && y > st.end_south - margin) return true;
    }
    return false;
  };
  // A lot: its front edge on the road at `front` (centre), facing along `normal` away from it.
  auto lot = [&](double fx, double fy, double nx, double ny) {
    const double tx = -ny, ty = nx;  // along the road
    const double cx = fx + nx * lot_d / 2, cy = fy + ny * lot_d / 2;
    if (!b.occ().Inside(cx, cy, 0, w.min, w.max) || on_road(cx, cy, lot_d / 2 - 1)) return;
    const double yaw = std::atan2(ny, nx);
    // The house, set back from the road, with a tree behind it.
    const double hx = fx + nx * 9, hy = fy + ny * 9;
    const double sx = b.rng().Uniform(7, 9), sy = b.rng().Uniform(9, 12);
    if (!b.occ().Free(hx, hy, sx, sy, yaw, 0.5)) return;
    b.House(hx, hy, sx, sy, b.rng().Uniform(3, 5.5), b.rng().Uniform(1.5, 3), yaw);
    b.occ().Mark(hx, hy, sx, sy, yaw);
    b.TryTree(fx + nx * 18 + tx * b.rng().Uniform(-6, 6), fy + ny * 18 + ty * b.rng().Uniform(-6, 6), 0.8);
    // Hedges: back and sides, not across a road.
    auto hedge_at = [&](double x, double y, double len, double yaw_h) {
      if (on_road(x, y, 1.0)) return;
      b.TryStandingBox(x, y, len, hedge, hedge_h, yaw_h, Material::kFence, 0.05);
    };
    hedge_at(fx + nx * lot_d, fy + ny * lot_d, lot_w, yaw + 1.5707963);
    for (double side : {-0.5, 0.5}) {
      hedge_at(fx + nx * (lot_d / 2 + 1.5) + tx * side * lot_w, fy + ny * (lot_d / 2 + 1.5) + ty * side * lot_w, lot_d - 3, yaw);
    }
    if (b.rng().Uniform() < 0.35) b.TryCar(fx - nx * 1.2 + tx * 4, fy - ny * 1.2 + ty * 4, yaw + 1.5707963);
  };
  for (double x = w.min.x() + 14; x < w.max.x() - 10; x += lot_w) {
    lot(x, road / 2 + 0.5, 0, 1);
    lot(x, -road / 2 - 0.5, 0, -1);
  }
  for (const Street& st : streets) {
    for (double y = road / 2 + lot_w / 2 + 1; y < st.end_north - lot_w / 2; y += lot_w) {
      lot(st.x + road / 2 + 0.5, y, 1, 0);
      lot(st.x - road / 2 - 0.5, y, -1, 0);
    }
    for (double y = -road / 2 - lot_w / 2 - 1; y > st.end_south + lot_w / 2; y -= lot_w) {
      lot(st.x + road / 2 + 0.5, y, 1, 0);
      lot(st.x - road / 2 - 0.5, y, -1, 0);
    }
    // The dead ends: a hedge across the street's end.
    b.TryStandingBox(st.x, st.end_north + 1, road + 4, hedge, hedge_h, 0, Material::kFence, 0.05);
    b.TryStandingBox(st.x, st.end_south - 1, road + 4, hedge, hedge_h, 0, Material::kFence, 0.05);
  }
  // Woods beyond the lots.
  for (int k = 0; k < static_cast<int>(extent * extent / 400); ++k) {
    const double x = b.rng().Uniform(w.min.x(), w.max.x()), y = b.rng().Uniform(w.min.y(), w.max.y());
    if (!on_road(x, y, 3)) b.TryTree(x, y, 1.0);
  }
  Perimeter(b, w);
  return w;
}

World Open(char size, std::uint64_t seed) {
  World w = Base("open", size, 0.3, seed);
  Builder b(w, seed);
  b.Spawns(w.min.x() + 5, 0.0, 0.0);
  const double extent = w.max.x() - w.min.x();
  // Sparse: a few playground frames, benches, poles, small tree clusters.
  const int n = static_cast<int>(extent * extent / 900);
  for (int k = 0; k < n; ++k) {
    const double x = b.rng().Uniform(w.min.x() + 5, w.max.x() - 5), y = b.rng().Uniform(w.min.y() + 5, w.max.y() - 5);
    const double u = b.rng().Uniform();
    if (u < 0.3) {
      // A swing frame: two poles and a bar.
      const double yaw = b.rng().Uniform(0, kPi), c = std::cos(yaw), s = std::sin(yaw);
      if (!b.occ().Free(x, y, 4, 1, yaw, 1.5)) continue;
      b.Pole(x + 1.8 * c, y + 1.8 * s, 0.08, 2.4);
      b.Pole(x - 1.8 * c, y - 1.8 * s, 0.08, 2.4);
      b.Box(x, y, b.Ground(x, y) + 2.3, 3.8, 0.12, 0.12, yaw, Material::kProp, false);
    } else if (u < 0.55) {
      b.TryStandingBox(x, y, 1.8, 0.5, 0.45, b.rng().Uniform(0, kPi), Material::kProp, 1.0);
    } else if (u < 0.75) {
      if (b.occ().Free(x, y, 0.3, 0.3, 0, 1.0)) b.Pole(x, y, 0.1, 4.0);
    } else {
      for (int t = 0; t < 3; ++t) b.TryTree(x + b.rng().Uniform(-4, 4), y + b.rng().Uniform(-4, 4), 0.8);
    }
  }
  // A low fence around the playground with a gap at each side.
  const double t = 0.1, h = 1.1;
  const Eigen::Vector2d c = 0.5 * (w.min + w.max), e = w.max - w.min;
  for (double side : {-1.0, 1.0}) {
    const double gap = 6.0, len = 0.5 * (e.x() - gap);
    for (double dir : {-1.0, 1.0}) {
      b.Box(c.x() + dir * (gap / 2 + len / 2), c.y() + side * 0.5 * e.y(), b.Ground(c.x(), side * 0.5 * e.y()) - 0.3, len, t,
            h + 0.3, 0, Material::kFence);
      b.Box(c.x() + side * 0.5 * e.x(), c.y() + dir * (gap / 2 + len / 2), b.Ground(side * 0.5 * e.x(), c.y()) - 0.3, t, len,
            h + 0.3, 0, Material::kFence);
    }
  }
  Perimeter(b, w, Material::kWall, 2.0);
  return w;
}

// Distance from p to the polyline `route` (brute force over a window of indices near a hint).
struct RouteIndex {
  std::vector<Pose2> route;
  double cell = 10.0;
  Eigen::Vector2d min;
  int nx = 0, ny = 0;
  std::vector<std::vector<int>> buckets;

  explicit RouteIndex(std::vector<Pose2> r) : route(std::move(r)) {
    Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
    for (const auto& p : route) {
      lo = lo.cwiseMin(Eigen::Vector2d(p.x, p.y));
      hi = hi.cwiseMax(Eigen::Vector2d(p.x, p.y));
    }
    min = lo - Eigen::Vector2d(50, 50);
    nx = static_cast<int>((hi.x() - min.x() + 50) / cell) + 1;
    ny = static_cast<int>((hi.y() - min.y() + 50) / cell) + 1;
    buckets.resize(static_cast<std::size_t>(nx) * ny);
    for (std::size_t i = 0; i + 1 < route.size(); ++i) {
      const int bx = static_cast<int>((route[i].x - min.x()) / cell), by = static_cast<int>((route[i].y - min.y()) / cell);
      buckets[static_cast<std::size_t>(by) * nx + bx].push_back(static_cast<int>(i));
    }
  }
  double Distance(double x, double y) const {
    double best = 1e18;
    const int bx = static_cast<int>((x - min.x()) / cell), by = static_cast<int>((y - min.y()) / cell);
    for (int j = by - 2; j <= by + 2; ++j) {
      for (int i = bx - 2; i <= bx + 2; ++i) {
        if (i < 0 || j < 0 || i >= nx || j >= ny) continue;
        for (int k : buckets[static_cast<std::size_t>(j) * nx + i]) {
          const Eigen::Vector2d a(route[k].x, route[k].y), b(route[k + 1].x, route[k + 1].y), p(x, y);
          const Eigen::Vector2d ab = b - a;
          const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
          best = std::min(best, (a + t * ab - p).norm());
        }
      }
    }
    return best;
  }
};

World Kitti(const WorldSpec& spec) {
  auto route = LoadKittiRoute(spec.file);
  World w;
  w.name = "kitti";
  Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
  for (const auto& p : *route) {
    lo = lo.cwiseMin(Eigen::Vector2d(p.x, p.y));
    hi = hi.cwiseMax(Eigen::Vector2d(p.x, p.y));
  }
  w.min = lo - Eigen::Vector2d(30, 30);
  w.max = hi + Eigen::Vector2d(30, 30);
  w.terrain = FlatTerrain(w.min, w.max, 0.0, 4.0);
  Builder b(w, spec.seed);
  b.Spawns((*route)[0].x, (*route)[0].y, (*route)[0].yaw);
  const RouteIndex index(*route);
  const double road_half = 5.0;
  // Walk along the route every ~4 m and line both sides with buildings, trees, cars and poles,
  // keeping the road (everything within road_half of the route) clear.
  double travelled = 0;
  for (std::size_t i = 1; i < route->size(); ++i) {
    const auto& p = (*route)[i];
    travelled += std::hypot(p.x - (*route)[i - 1].x, p.y - (*route)[i - 1].y);
    if (travelled < 4.0) continue;
    travelled = 0;
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    for (double side : {1.0, -1.0}) {
      const double nx = -s * side, ny = c * side;  // left (side > 0) or right
      const double u = b.rng().Uniform();
      if (u < 0.35) {
        const double depth = b.rng().Uniform(8, 18), width = b.rng().Uniform(8, 20), off = road_half + 4 + depth / 2;
        const double x = p.x + nx * off, y = p.y + ny * off;
        if (index.Distance(x, y) > road_half + depth / 2 + 1 && index.Distance(x, y) > 0.5 * std::hypot(depth, width)) {
          b.TryStandingBox(x, y, width, depth, b.rng().Uniform(5, 18), p.yaw, Material::kBuilding, 1.0);
        }
      } else if (u < 0.65) {
        const double off = road_half + b.rng().Uniform(1.5, 4);
        const double x = p.x + nx * off, y = p.y + ny * off;
        if (index.Distance(x, y) > road_half + 1.2) b.TryTree(x, y, 1.0);
      } else if (u < 0.85) {
        const double off = road_half - 1.2;
        const double x = p.x + nx * off, y = p.y + ny * off;
        if (index.Distance(x, y) > road_half - 1.6) b.TryCar(x, y, p.yaw);
      } else {
        const double off = road_half + 0.8;
        const double x = p.x + nx * off, y = p.y + ny * off;
        if (index.Distance(x, y) > road_half + 0.5 && b.occ().Free(x, y, 0.3, 0.3, 0, 0.5)) b.Pole(x, y, 0.12, 6.0);
      }
    }
  }
  w.routes.push_back(*route);
  return w;
}

}  // namespace

const std::vector<WorldInfo>& WorldCatalog() {
  static const std::vector<WorldInfo> catalog = {
      {"urban", "dense blocks, narrow alleys, parked cars, poles, trees, curbs with ramps"},
      {"campus", "large buildings, plazas, loops around them"},
      {"industrial", "warehouses and rows of identical containers (aliasing)"},
      {"suburban", "houses along long roads, cul-de-sacs, few loops"},
      {"open", "a playground with sparse features"},
      {"kitti", "roads along a KITTI trajectory (--file poses.txt), buildings, trees, cars beside them", false},
      {"file", "a world file (--file world.yaml): primitives and PLY/OBJ meshes", false},
  };
  return catalog;
}

double SizeMetres(char size) {
  switch (size) {
    case 'S': return 60.0;
    case 'M': return 150.0;
    case 'L': return 400.0;
    default: return 0.0;
  }
}

Result<std::vector<Pose2>> LoadKittiRoute(const std::string& path) {
  const auto poses = geometry::ReadKittiPoses(path);
  if (!poses) return Error{poses.error()};
  std::vector<Pose2> out;
  for (const Eigen::Isometry3d& T : *poses) {
    // Camera frame: x right, y down, z forward; the ground plane is camera x-z, yaw about camera y.
    // World: X = cam z, Y = -cam x. The camera's forward axis is its third column.
    const Eigen::Vector3d forward = T.linear().col(2);  // R * (0, 0, 1): forward in the frame of camera 0
    out.push_back({T.translation().z(), -T.translation().x(), std::atan2(-forward.x(), forward.z())});
  }
  if (out.size() < 2) return Error{path + ": fewer than two poses"};
  return out;
}

Result<World> MakeWorld(const WorldSpec& spec) {
  if (spec.name == "kitti") {
    if (spec.file.empty()) return Error{"world kitti: needs the poses file (--file, e.g. data/kitti_poses/00.txt)"};
    auto route = LoadKittiRoute(spec.file);
    if (!route) return Error{route.error()};
    return Kitti(spec);
  }
  if (spec.name == "file") {
    if (spec.file.empty()) return Error{"world file: needs the world file (--file world.yaml)"};
    return LoadWorldFile(spec.file);
  }
  if (SizeMetres(spec.size) == 0) return Error{std::string("world size '") + spec.size + "': expected S, M or L"};
  if (spec.name == "urban") return Urban(spec.size, spec.seed);
  if (spec.name == "campus") return Campus(spec.size, spec.seed);
  if (spec.name == "industrial") return Industrial(spec.size, spec.seed);
  if (spec.name == "suburban") return Suburban(spec.size, spec.seed);
  if (spec.name == "open") return Open(spec.size, spec.seed);
  std::string names;
  for (const auto& w : WorldCatalog()) names += (names.empty() ? "" : ", ") + std::string(w.name);
  return Error{"unknown world '" + spec.name + "' (" + names + ")"};
}

}  // namespace cairn::sim
