#include "cairn/topo/traversability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cairn::topo {

Eigen::Vector2d TraversabilityGrid::Centre(int x, int y) const { return origin + (Eigen::Vector2d(x, y) + Eigen::Vector2d::Constant(0.5)) * resolution_m; }

CellLabel TraversabilityGrid::LabelAt(const Eigen::Vector2d& p) const {
  const Eigen::Vector2i c = CellOf(p);
  return Label(c.x(), c.y());
}

namespace {

// Whether `pred` holds for the label of some cell under a disc of radius_m at p (its centre cell
// always counts).
template <typename Pred>
bool AnyUnderFootprint(const TraversabilityGrid& g, const Eigen::Vector2d& p, double radius_m, Pred pred) {
  const Eigen::Vector2i c = g.CellOf(p);
  const int r = static_cast<int>(std::ceil(radius_m / g.resolution_m));
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if ((g.Centre(c.x() + dx, c.y() + dy) - p).norm() > radius_m + 0.5 * g.resolution_m && (dx != 0 || dy != 0)) continue;
      if (pred(g.Label(c.x() + dx, c.y() + dy))) return true;
    }
  }
  return false;
}

// Whether `pred` holds at some sample of the segment from a to b (every half cell, both ends).
template <typename Pred>
bool AnyAlong(const TraversabilityGrid& g, const Eigen::Vector2d& a, const Eigen::Vector2d& b, Pred pred) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / (0.5 * g.resolution_m))));
  for (int i = 0; i <= n; ++i) {
    if (pred(Eigen::Vector2d(a + (b - a) * (static_cast<double>(i) / n)))) return true;
  }
  return false;
}

}  // namespace

bool TraversabilityGrid::FootprintTraversable(const Eigen::Vector2d& p, double radius_m) const {
  return !AnyUnderFootprint(*this, p, radius_m, [](CellLabel l) { return l != CellLabel::kTraversable; });
}

bool TraversabilityGrid::FootprintBlocked(const Eigen::Vector2d& p, double radius_m) const {
  return AnyUnderFootprint(*this, p, radius_m, [](CellLabel l) { return l == CellLabel::kObstacle || l == CellLabel::kUntraversable; });
}

bool TraversabilityGrid::SegmentTraversable(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius_m) const {
  return !AnyAlong(*this, a, b, [&](const Eigen::Vector2d& p) { return radius_m > 0 ? !FootprintTraversable(p, radius_m) : LabelAt(p) != CellLabel::kTraversable; });
}

bool TraversabilityGrid::SegmentBlocked(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius_m) const {
  return AnyAlong(*this, a, b, [&](const Eigen::Vector2d& p) { return FootprintBlocked(p, radius_m); });
}

std::size_t TraversabilityGrid::Count(CellLabel label) const { return static_cast<std::size_t>(std::count(labels.begin(), labels.end(), label)); }

TraversabilityGrid ComputeTraversability(const VoxelMap& map, const Eigen::Vector2d& min, const Eigen::Vector2d& max, double reference_z,
                                         const TraversabilityConfig& config, const std::vector<Eigen::Vector2d>& seeds) {
  const double res = map.resolution();
  const VoxelMap::Key lo = map.KeyOf({min.x(), min.y(), reference_z - config.band_below_m});
  const VoxelMap::Key hi = map.KeyOf({max.x(), max.y(), reference_z + config.band_above_m});
  TraversabilityGrid g;
  g.resolution_m = res;
  g.origin = lo.head<2>().cast<double>() * res;
  g.nx = std::max(0, hi.x() - lo.x() + 1);
  g.ny = std::max(0, hi.y() - lo.y() + 1);
  const int nz = std::max(0, hi.z() - lo.z() + 1);
  const std::size_t cells = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
  g.labels.assign(cells, CellLabel::kUnknown);
  g.ground_z.assign(cells, std::numeric_limits<float>::quiet_NaN());
  if (cells == 0 || nz == 0) return g;
  // The box's voxels, dense: state and the occupied ones' mean hit heights, a cell's column
  // contiguous (every pass below walks columns).
  std::vector<VoxelState> state(cells * static_cast<std::size_t>(nz), VoxelState::kUnknown);
  std::vector<float> z_of(cells * static_cast<std::size_t>(nz), std::numeric_limits<float>::quiet_NaN());
  auto at = [&](int x, int y, int z) { return g.Index(x, y) * static_cast<std::size_t>(nz) + static_cast<std::size_t>(z); };
  map.ForEachObserved(lo, hi, [&](const VoxelMap::Key& k, const Voxel& v) {
    const VoxelMap::Key d = k - lo;
    const std::size_t i = at(d.x(), d.y(), d.z());
    if (map.IsOccupied(v)) {
      state[i] = VoxelState::kOccupied;
      z_of[i] = v.z_sum / v.hits;
    } else {
      state[i] = VoxelState::kFree;
    }
  });
  // Observed ground: the lowest occupied voxel that rays did not pass under (an overhang such
  // as a canopy has free voxels below it). Laid ground (VoxelMap::AddLaidGround) stands in where
  // none was observed, inside the band. Where it reads blocked (laid up a wall's foot, under
  // something standing), it stays blocked: a column dropped back to unknown is a hole in seen
  // ground, a frontier no scan clears (dropping them: -0.2 points of coverage over 14 M cases at
  // 200 s, keeping them: +6.6; docs/exploration.md).
  const double band_lo = reference_z - config.band_below_m, band_hi = reference_z + config.band_above_m;
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      float& ground = g.ground_z[g.Index(x, y)];
      for (int z = 0; z < nz; ++z) {
        if (state[at(x, y, z)] != VoxelState::kOccupied) continue;
        if (z == 0 || state[at(x, y, z - 1)] != VoxelState::kFree) ground = z_of[at(x, y, z)];
        break;
      }
      if (!std::isnan(ground)) continue;
      const float laid = map.LaidGround(lo.x() + x, lo.y() + y);
      if (!std::isnan(laid) && laid >= band_lo && laid <= band_hi) ground = laid;
    }
  }
  std::vector<char> blocked(cells, 0);
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      const float ground = g.ground_z[g.Index(x, y)];
      if (std::isnan(ground)) continue;
      for (int u = 0; u < nz; ++u) {
        const float h = z_of[at(x, y, u)];
        if (std::isnan(h) || h - ground <= config.max_step_m) continue;
        if (h - ground > config.robot_height_m) break;
        blocked[g.Index(x, y)] = 1;
        break;
      }
    }
  }
  const double max_grad = std::tan(config.max_slope_deg * M_PI / 180.0);
  // Obstacle, step and slope labels from the ground heights there are.
  auto label = [&] {
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        const std::size_t i = g.Index(x, y);
        const float z0 = g.ground_z[i];
        if (std::isnan(z0)) continue;
        if (blocked[i]) {
          g.labels[i] = CellLabel::kObstacle;
          continue;
        }
        bool ok = true;
        for (int dy = -1; dy <= 1 && ok; ++dy) {
          for (int dx = -1; dx <= 1 && ok; ++dx) {
            if (!g.Inside(x + dx, y + dy)) continue;
            const float zn = g.ground_z[g.Index(x + dx, y + dy)];
            if (!std::isnan(zn) && std::abs(zn - z0) > config.max_step_m) ok = false;
          }
        }
        for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
          if (!ok || !g.Inside(x - dx, y - dy) || !g.Inside(x + dx, y + dy)) continue;
          const float za = g.ground_z[g.Index(x - dx, y - dy)], zb = g.ground_z[g.Index(x + dx, y + dy)];
          if (!std::isnan(za) && !std::isnan(zb) && std::abs(zb - za) > 2 * res * max_grad) ok = false;
        }
        g.labels[i] = ok ? CellLabel::kTraversable : CellLabel::kUntraversable;
      }
    }
  };
  label();
  // Ground between the rings a sparse LiDAR leaves on the ground: where rays crossed the body's
  // height band and the observed traversable ground around (within fill_radius_m) agrees within
  // half a step, its mean stands in (integral images of count, sum and sum of
  // squares). The band check below keeps a filled column free of occupied voxels.
  const int r = static_cast<int>(std::round(config.fill_radius_m / res));
  const int W = g.nx + 1;
  std::vector<double> n_sum(static_cast<std::size_t>(W) * static_cast<std::size_t>(g.ny + 1), 0.0), z_sum = n_sum, zz_sum = n_sum;
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      const float z = g.ground_z[g.Index(x, y)];
      // Only ground that passed the step test extends: an obstacle's foot or the sparse hits on a
      // far wall are no floor.
      const bool use = g.labels[g.Index(x, y)] == CellLabel::kTraversable;
      const double n = use ? 1.0 : 0.0, zz = use ? z : 0.0;
      const std::size_t i = static_cast<std::size_t>(y + 1) * static_cast<std::size_t>(W) + static_cast<std::size_t>(x + 1);
      const std::size_t up = i - static_cast<std::size_t>(W), left = i - 1, diag = up - 1;
      n_sum[i] = n + n_sum[up] + n_sum[left] - n_sum[diag];
      z_sum[i] = zz + z_sum[up] + z_sum[left] - z_sum[diag];
      zz_sum[i] = zz * zz + zz_sum[up] + zz_sum[left] - zz_sum[diag];
    }
  }
  auto box_sum = [&](const std::vector<double>& s, int x0, int y0, int x1, int y1) {
    const auto idx = [&](int x, int y) { return static_cast<std::size_t>(y) * static_cast<std::size_t>(W) + static_cast<std::size_t>(x); };
    return s[idx(x1 + 1, y1 + 1)] - s[idx(x0, y1 + 1)] - s[idx(x1 + 1, y0)] + s[idx(x0, y0)];
  };
  std::vector<float> filled = g.ground_z;
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      if (!std::isnan(g.ground_z[g.Index(x, y)])) continue;
      const int x0 = std::max(0, x - r), y0 = std::max(0, y - r), x1 = std::min(g.nx - 1, x + r), y1 = std::min(g.ny - 1, y + r);
      const double n = box_sum(n_sum, x0, y0, x1, y1);
      if (n < 3) continue;
      const double mean = box_sum(z_sum, x0, y0, x1, y1) / n;
      const double var = std::max(0.0, box_sum(zz_sum, x0, y0, x1, y1) / n - mean * mean);
      if (std::sqrt(var) > 0.5 * config.max_step_m) continue;
      bool seen = false, blocked_here = false;
      for (int z = 0; z < nz; ++z) {
        const double zc = lo.z() * res + (z + 0.5) * res;
        if (zc < mean + config.max_step_m || zc > mean + config.robot_height_m) continue;
        seen |= state[at(x, y, z)] == VoxelState::kFree;
        blocked_here |= state[at(x, y, z)] == VoxelState::kOccupied;
      }
      if (seen && !blocked_here) filled[g.Index(x, y)] = static_cast<float>(mean);
    }
  }
  g.ground_z = std::move(filled);
  label();
  if (seeds.empty()) return g;
  std::vector<char> reached(cells, 0);
  std::vector<std::size_t> open;
  for (const Eigen::Vector2d& s : seeds) {
    const Eigen::Vector2i c = g.CellOf(s);
    if (g.Label(c.x(), c.y()) == CellLabel::kTraversable && !reached[g.Index(c.x(), c.y())]) {
      reached[g.Index(c.x(), c.y())] = 1;
      open.push_back(g.Index(c.x(), c.y()));
    }
  }
  while (!open.empty()) {
    const std::size_t i = open.back();
    open.pop_back();
    const int x = static_cast<int>(i % static_cast<std::size_t>(g.nx)), y = static_cast<int>(i / static_cast<std::size_t>(g.nx));
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (g.Label(x + dx, y + dy) != CellLabel::kTraversable) continue;
        const std::size_t j = g.Index(x + dx, y + dy);
        if (!reached[j]) reached[j] = 1, open.push_back(j);
      }
    }
  }
  for (std::size_t i = 0; i < cells; ++i) {
    if (g.labels[i] == CellLabel::kTraversable && !reached[i]) g.labels[i] = CellLabel::kUnreachable;
  }
  return g;
}

std::vector<Eigen::Vector3f> GroundBetweenRings(const std::vector<Eigen::Vector3f>& points_sensor, const Eigen::Isometry3d& T_base_sensor,
                                                const RingGroundConfig& config) {
  std::vector<Eigen::Vector3f> out;
  if (config.max_gap_m <= 0 || config.azimuth_bins <= 0 || config.step_m <= 0) return out;
  struct Return {
    double range, z;        // horizontal range from the sensor, height in the base frame
    Eigen::Vector3d base;   // the point in the base frame
  };
  const Eigen::Vector3d o = T_base_sensor.translation();
  // Returns above the horizon are kept up to this high, for the face test alone [m].
  constexpr double kFaceAboveSensorM = 2.0;
  std::vector<std::vector<Return>> bins(static_cast<std::size_t>(config.azimuth_bins));
  for (const Eigen::Vector3f& pf : points_sensor) {
    if (!pf.allFinite()) continue;
    const Eigen::Vector3d p = T_base_sensor * pf.cast<double>();
    if (p.z() >= o.z() + kFaceAboveSensorM) continue;  // neither ground nor the face over a far return
    const Eigen::Vector2d d = (p - o).head<2>();
    const double range = d.norm();
    if (range <= 0 || range > config.max_range_m) continue;
    const double az = std::atan2(d.y(), d.x()) + M_PI;
    const int bin = std::min(config.azimuth_bins - 1, static_cast<int>(az / (2 * M_PI) * config.azimuth_bins));
    bins[static_cast<std::size_t>(bin)].push_back({range, p.z(), p});
  }
  const double tan_change = std::tan(config.slope_change_deg * M_PI / 180.0);
  const double tan_max_slope = std::tan(config.max_slope_deg * M_PI / 180.0);
  const Eigen::Isometry3d T_sensor_base = T_base_sensor.inverse();
  for (auto& bin : bins) {
    std::sort(bin.begin(), bin.end(), [](const Return& a, const Return& b) { return a.range < b.range; });
    const Return* last = nullptr;  // the last ground return
    double slope = 0;              // of the ground so far (the base stands on it: level at first)
    for (std::size_t i = 0; i < bin.size(); ++i) {
      const Return& r = bin[i];
      if (r.z >= o.z()) continue;  // at or above the horizon: no ground
      if (!last) {
        if (std::abs(r.z) > config.start_band_m) break;  // something stands nearest: no ground seen past it
        last = &r;
        continue;
      }
      const double gap = r.range - last->range;
      // The ground goes on as it went, within noise and a slowly changing slope; a low hit on an
      // obstacle's face does not (nor a drop).
      if (std::abs(r.z - last->z - slope * gap) > config.max_dz_m + gap * tan_change) break;
      if (gap > config.step_m) {
        // A return higher up at about the same range: r is the foot of a face.
        bool face = false;
        for (std::size_t j = i + 1; j < bin.size() && bin[j].range - r.range <= config.face_window_m && !face; ++j) face = bin[j].z - r.z > config.face_rise_m;
        if (face) break;
        slope = std::clamp((r.z - last->z) / gap, -tan_max_slope, tan_max_slope);
        const int n = gap <= config.max_gap_m ? static_cast<int>(std::floor(gap / config.step_m)) : 0;
        for (int k = 1; k < n; ++k) {
          const double t = static_cast<double>(k) / n;
          out.push_back((T_sensor_base * (last->base + t * (r.base - last->base))).cast<float>());
        }
      }
      last = &r;
    }
  }
  return out;
}

std::optional<double> GroundOffset(const TraversabilityGrid& grid, const std::vector<Eigen::Vector3f>& points_map, const Eigen::Vector3d& base,
                                   const GroundLockConfig& config) {
  std::vector<double> residuals;
  for (const Eigen::Vector3f& pf : points_map) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (!p.allFinite()) continue;
    const double r = (p - base).head<2>().norm();
    if (r < config.min_range_m || r > config.max_range_m) continue;
    const Eigen::Vector2i c = grid.CellOf(p.head<2>());
    const CellLabel l = grid.Label(c.x(), c.y());
    if (l != CellLabel::kTraversable && l != CellLabel::kUnreachable) continue;
    const double dz = grid.ground_z[grid.Index(c.x(), c.y())] - p.z();
    if (std::isfinite(dz) && std::abs(dz) <= config.band_m) residuals.push_back(dz);
  }
  if (residuals.size() < std::max<std::size_t>(config.min_points, 1)) return std::nullopt;
  const auto median = [](std::vector<double>& v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  const double offset = median(residuals);
  for (double& r : residuals) r = std::abs(r - offset);
  if (median(residuals) > config.max_spread_m || std::abs(offset) > config.max_offset_m) return std::nullopt;
  return offset;
}

}  // namespace cairn::topo
