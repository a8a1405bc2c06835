#include "cairn/sim/navgrid.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

namespace cairn::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// 1-D squared distance transform of f (Felzenszwalb & Huttenlocher 2012): lower envelope of the
// parabolas rooted at (q, f[q]).
void Dt1(const double* f, int n, double* d, std::vector<int>& v, std::vector<double>& z) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  v.assign(n, 0);
  z.assign(n + 1, 0.0);
  int k = 0;
  z[0] = -kInf;
  z[1] = kInf;
  auto meet = [&](int q, int p) { return ((f[q] + 1.0 * q * q) - (f[p] + 1.0 * p * p)) / (2.0 * q - 2.0 * p); };
  for (int q = 1; q < n; ++q) {
    double s = meet(q, v[k]);
    while (s <= z[k]) {
      --k;
      s = meet(q, v[k]);
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = q - v[k];
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

std::vector<float> DistanceTransform(const std::vector<std::uint8_t>& blocked, int nx, int ny) {
  // A finite "infinity": larger than any squared distance on the grid, small enough that adding
  // q^2 to it stays exact in a double.
  const double inf = 1e15;
  std::vector<double> g(static_cast<std::size_t>(nx) * ny);
  for (std::size_t i = 0; i < g.size(); ++i) g[i] = blocked[i] ? 0.0 : inf;
  // Columns, then rows.
  tbb::parallel_for(0, nx, [&](int i) {
    std::vector<double> f(ny), d(ny), z;
    std::vector<int> v;
    for (int j = 0; j < ny; ++j) f[j] = g[static_cast<std::size_t>(j) * nx + i];
    Dt1(f.data(), ny, d.data(), v, z);
    for (int j = 0; j < ny; ++j) g[static_cast<std::size_t>(j) * nx + i] = d[j];
  });
  std::vector<float> out(g.size());
  tbb::parallel_for(0, ny, [&](int j) {
    std::vector<double> f(g.begin() + static_cast<long>(j) * nx, g.begin() + static_cast<long>(j + 1) * nx), d(nx), z;
    std::vector<int> v;
    Dt1(f.data(), nx, d.data(), v, z);
    for (int i = 0; i < nx; ++i) out[static_cast<std::size_t>(j) * nx + i] = static_cast<float>(std::sqrt(d[i]));
  });
  return out;
}

NavGrid::NavGrid(const World& world, const Scene& scene, NavParams params) : params_(params) {
  const double c = params_.cell_m;
  origin_ = world.min;
  nx_ = static_cast<int>(std::ceil((world.max.x() - world.min.x()) / c));
  ny_ = static_cast<int>(std::ceil((world.max.y() - world.min.y()) / c));
  const std::size_t n = static_cast<std::size_t>(nx_) * ny_;
  ground_.assign(n, 0.0f);
  state_.assign(n, CellState::kFree);

  // Ground and obstacles by rays: down from 0.6 m above the terrain onto what is walkable, and up
  // from one step above it through the vehicle's height.
  tbb::parallel_for(0, ny_, [&](int j) {
    for (int i = 0; i < nx_; ++i) {
      const double x = origin_.x() + (i + 0.5) * c, y = origin_.y() + (j + 0.5) * c;
      const double terrain = world.terrain.Height(x, y);
      const Hit down = scene.Cast({x, y, terrain + 0.6}, {0, 0, -1}, 1.2);
      double ground = terrain;
      const std::size_t k = Index(i, j);
      if (down.hit()) {
        ground = terrain + 0.6 - down.t;
        if (!Walkable(down.material)) state_[k] = CellState::kObstacle;
      }
      ground_[k] = static_cast<float>(ground);
      const Hit up = scene.Cast({x, y, ground + params_.max_step_m}, {0, 0, 1}, params_.height_m - params_.max_step_m);
      if (up.hit()) state_[k] = CellState::kObstacle;
      const Eigen::Vector3d normal = world.terrain.Normal(x, y);
      if (std::acos(std::clamp(normal.z(), -1.0, 1.0)) > params_.max_slope_deg * kPi / 180) state_[k] = CellState::kSlope;
    }
  });

  // Thin things between ray samples: rasterise every blocking primitive's footprint, inflated by
  // half a cell diagonal, wherever its height overlaps the vehicle's.
  const double pad = 0.5 * c * std::sqrt(2.0);
  auto mark = [&](double x0, double y0, double x1, double y1, auto inside, double z0, double z1) {
    const int i0 = std::max(0, static_cast<int>((x0 - pad - origin_.x()) / c)), i1 = std::min(nx_ - 1, static_cast<int>((x1 + pad - origin_.x()) / c));
    const int j0 = std::max(0, static_cast<int>((y0 - pad - origin_.y()) / c)), j1 = std::min(ny_ - 1, static_cast<int>((y1 + pad - origin_.y()) / c));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const double x = origin_.x() + (i + 0.5) * c, y = origin_.y() + (j + 0.5) * c;
        const std::size_t k = Index(i, j);
        const double g = ground_[k];
        if (z1 <= g + params_.max_step_m || z0 >= g + params_.height_m) continue;
        if (inside(x, y)) state_[k] = CellState::kObstacle;
      }
    }
  };
  for (const Box& b : world.boxes) {
    if (Walkable(b.material)) continue;
    const double cy = std::cos(b.yaw), sy = std::sin(b.yaw);
    const double ex = 0.5 * (std::abs(cy) * b.size.x() + std::abs(sy) * b.size.y());
    const double ey = 0.5 * (std::abs(sy) * b.size.x() + std::abs(cy) * b.size.y());
    mark(b.center.x() - ex, b.center.y() - ey, b.center.x() + ex, b.center.y() + ey,
         [&](double x, double y) {
           const double dx = x - b.center.x(), dy = y - b.center.y();
           const double lx = cy * dx + sy * dy, ly = -sy * dx + cy * dy;
           return std::abs(lx) <= 0.5 * b.size.x() + pad && std::abs(ly) <= 0.5 * b.size.y() + pad;
         },
         b.center.z() - 0.5 * b.size.z(), b.center.z() + 0.5 * b.size.z());
  }
  for (const Cylinder& cyl : world.cylinders) {
    if (Walkable(cyl.material)) continue;
    mark(cyl.center.x() - cyl.radius, cyl.center.y() - cyl.radius, cyl.center.x() + cyl.radius, cyl.center.y() + cyl.radius,
         [&](double x, double y) { return std::hypot(x - cyl.center.x(), y - cyl.center.y()) <= cyl.radius + pad; }, cyl.z0,
         cyl.z1);
  }
  for (const Mesh& m : world.meshes) {
    if (Walkable(m.material)) continue;
    for (const auto& t : m.triangles) {
      Eigen::Vector3f lo = m.vertices[t[0]], hi = lo;
      for (int k = 1; k < 3; ++k) {
        lo = lo.cwiseMin(m.vertices[t[k]]);
        hi = hi.cwiseMax(m.vertices[t[k]]);
      }
      mark(lo.x(), lo.y(), hi.x(), hi.y(), [](double, double) { return true; }, lo.z(), hi.z());
    }
  }

  // Steps: a neighbour higher or lower than the vehicle can climb.
  std::vector<CellState> with_steps = state_;
  tbb::parallel_for(1, ny_ - 1, [&](int j) {
    for (int i = 1; i < nx_ - 1; ++i) {
      const std::size_t k = Index(i, j);
      if (state_[k] != CellState::kFree) continue;
      const float g = ground_[k];
      for (std::size_t nb : {k - 1, k + 1, k - static_cast<std::size_t>(nx_), k + static_cast<std::size_t>(nx_)}) {
        if (std::abs(ground_[nb] - g) > params_.max_step_m) {
          with_steps[k] = CellState::kStep;
          break;
        }
      }
    }
  });
  state_.swap(with_steps);

  std::vector<std::uint8_t> blocked(n);
  for (std::size_t k = 0; k < n; ++k) blocked[k] = state_[k] != CellState::kFree;
  for (int i = 0; i < nx_; ++i) blocked[Index(i, 0)] = blocked[Index(i, ny_ - 1)] = 1;  // the world's edge
  for (int j = 0; j < ny_; ++j) blocked[Index(0, j)] = blocked[Index(nx_ - 1, j)] = 1;
  clearance_ = DistanceTransform(blocked, nx_, ny_);
  for (float& d : clearance_) d *= static_cast<float>(c);

  // Explorable: flood fill over drivable cells from every start pose.
  explorable_.assign(n, 0);
  std::deque<std::size_t> queue;
  for (const Pose2& s : world.spawns) {
    int i, j;
    if (CellOf(s.x, s.y, i, j) && Drivable(s.x, s.y) && !explorable_[Index(i, j)]) {
      explorable_[Index(i, j)] = 1;
      queue.push_back(Index(i, j));
    }
  }
  const double need = params_.radius_m + c * std::sqrt(2.0);
  while (!queue.empty()) {
    const std::size_t k = queue.front();
    queue.pop_front();
    ++explorable_cells_;
    const int i = static_cast<int>(k % nx_), j = static_cast<int>(k / nx_);
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    for (int d = 0; d < 4; ++d) {
      const int a = i + di[d], b = j + dj[d];
      if (a < 0 || b < 0 || a >= nx_ || b >= ny_) continue;
      const std::size_t m = Index(a, b);
      if (explorable_[m] || clearance_[m] < need) continue;
      explorable_[m] = 1;
      queue.push_back(m);
    }
  }
}

bool NavGrid::CellOf(double x, double y, int& i, int& j) const {
  i = static_cast<int>(std::floor((x - origin_.x()) / params_.cell_m));
  j = static_cast<int>(std::floor((y - origin_.y()) / params_.cell_m));
  return i >= 0 && j >= 0 && i < nx_ && j < ny_;
}

bool NavGrid::Inside(double x, double y) const {
  int i, j;
  return CellOf(x, y, i, j);
}

double NavGrid::Ground(double x, double y) const {
  int i, j;
  if (!CellOf(x, y, i, j)) return 0.0;
  return ground_[Index(i, j)];
}

CellState NavGrid::State(double x, double y) const {
  int i, j;
  if (!CellOf(x, y, i, j)) return CellState::kObstacle;
  return state_[Index(i, j)];
}

double NavGrid::Clearance(double x, double y) const {
  int i, j;
  if (!CellOf(x, y, i, j)) return 0.0;
  return clearance_[Index(i, j)];
}

bool NavGrid::Drivable(double x, double y) const {
  return Clearance(x, y) >= params_.radius_m + params_.cell_m * std::sqrt(2.0);
}

bool NavGrid::Explorable(double x, double y) const {
  int i, j;
  return CellOf(x, y, i, j) && explorable_[Index(i, j)];
}

}  // namespace cairn::sim
