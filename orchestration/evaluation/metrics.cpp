#include "metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace cairn::evaluation {
namespace {

struct Sample {
  double t;
  Eigen::Vector3d p;
  std::size_t robot;
  double s;        ///< path length driven to here
  double segment;  ///< length of the step that ended here
};

std::uint64_t Cell(int x, int y) { return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x)) << 32) | static_cast<std::uint32_t>(y); }

}  // namespace

double PathLength(const Track& track) {
  double s = 0;
  for (std::size_t i = 1; i < track.size(); ++i) s += (track[i].p - track[i - 1].p).norm();
  return s;
}

Track Resample(const Track& track, double step_m) {
  if (track.size() < 2 || step_m <= 0) return track;
  Track out = {track.front()};
  double carried = 0;
  for (std::size_t i = 1; i < track.size(); ++i) {
    const TrackPoint& a = track[i - 1];
    const TrackPoint& b = track[i];
    const double len = (b.p - a.p).norm();
    double at = step_m - carried;  // along this segment
    while (at <= len) {
      const double f = at / len;
      out.push_back({a.t + f * (b.t - a.t), a.p + f * (b.p - a.p)});
      at += step_m;
    }
    carried = len - (at - step_m);
  }
  if ((out.back().p - track.back().p).norm() > 1e-9 || out.back().t != track.back().t) out.push_back(track.back());
  return out;
}

Overlap OverlapDistance(const std::vector<Track>& tracks, const OverlapOptions& o) {
  Overlap out;
  out.per_robot_m.assign(tracks.size(), 0.0);
  std::vector<Sample> all;
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    const Track r = Resample(tracks[k], o.step_m);
    double s = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double seg = i ? (r[i].p - r[i - 1].p).norm() : 0.0;
      s += seg;
      all.push_back({r[i].t, r[i].p, k, s, seg});
    }
  }
  std::stable_sort(all.begin(), all.end(), [](const Sample& a, const Sample& b) { return a.t < b.t; });
  // Samples inserted into a grid of radius-sized cells once their stamp has passed.
  const double cell = o.radius_m;
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
  const double r2 = o.radius_m * o.radius_m;
  std::size_t inserted = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    while (inserted < i && all[inserted].t < all[i].t) {
      const Sample& q = all[inserted];
      grid[Cell(static_cast<int>(std::floor(q.p.x() / cell)), static_cast<int>(std::floor(q.p.y() / cell)))].push_back(inserted);
      ++inserted;
    }
    const Sample& a = all[i];
    if (a.segment <= 0) continue;
    const int cx = static_cast<int>(std::floor(a.p.x() / cell)), cy = static_cast<int>(std::floor(a.p.y() / cell));
    bool near = false;
    for (int dx = -1; dx <= 1 && !near; ++dx) {
      for (int dy = -1; dy <= 1 && !near; ++dy) {
        const auto it = grid.find(Cell(cx + dx, cy + dy));
        if (it == grid.end()) continue;
        for (std::size_t j : it->second) {
          const Sample& b = all[j];
          if (b.robot == a.robot && b.s > a.s - o.own_gap_m) continue;
          if ((b.p - a.p).squaredNorm() <= r2) {
            near = true;
            break;
          }
        }
      }
    }
    // Own samples with the same stamp never count, and own samples are inserted in path order:
    // an own sample is only "earlier" through its path length, checked above.
    if (near) {
      out.per_robot_m[a.robot] += a.segment;
      out.where.push_back({a.segment, a.p});
    }
  }
  out.total_m = std::accumulate(out.per_robot_m.begin(), out.per_robot_m.end(), 0.0);
  return out;
}

double PathBalance(const std::vector<double>& lengths) {
  if (lengths.empty()) return 0;
  const double mean = std::accumulate(lengths.begin(), lengths.end(), 0.0) / static_cast<double>(lengths.size());
  if (mean <= 0) return 0;
  double var = 0;
  for (double l : lengths) var += (l - mean) * (l - mean);
  return 1.0 - std::sqrt(var / static_cast<double>(lengths.size())) / mean;
}

std::optional<double> ExplorationTime(const std::vector<std::pair<double, double>>& coverage, double goal) {
  for (const auto& [t, f] : coverage) {
    if (f >= goal) return t;
  }
  return std::nullopt;
}

}  // namespace cairn::evaluation
