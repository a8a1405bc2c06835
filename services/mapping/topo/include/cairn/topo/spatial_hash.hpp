// Points by id in square x-y buckets, for radius queries over graph vertices (positions are
// looked up through the caller, who owns them).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace cairn::topo {

class SpatialHash {
 public:
  explicit SpatialHash(double cell_m) : cell_(cell_m) {}

  void Insert(std::uint32_t id, const Eigen::Vector3d& p) { buckets_[Bucket(p)].push_back(id); }
  void Erase(std::uint32_t id, const Eigen::Vector3d& p) {
    auto it = buckets_.find(Bucket(p));
    if (it == buckets_.end()) return;
    auto& v = it->second;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] == id) {
        v[i] = v.back();
        v.pop_back();
        break;
      }
    }
  }
  void Clear() { buckets_.clear(); }

  /// Ids within r of p (3-D distance); `at(id)` gives an id's position.
  template <class At>
  std::vector<std::uint32_t> Within(const Eigen::Vector3d& p, double r, const At& at) const { return Collect(p, r, at, false); }
  /// Ids within r of p in x-y (heights aside).
  template <class At>
  std::vector<std::uint32_t> WithinXy(const Eigen::Vector3d& p, double r, const At& at) const { return Collect(p, r, at, true); }
  template <class At>
  bool AnyWithin(const Eigen::Vector3d& p, double r, const At& at) const {
    bool any = false;
    Visit(p, r, at, [&](std::uint32_t, double) { return !(any = true); });
    return any;
  }
  /// The nearest id within r, or -1.
  template <class At>
  std::int64_t Nearest(const Eigen::Vector3d& p, double r, const At& at) const {
    std::int64_t best = -1;
    double best_d = r;
    Visit(p, r, at, [&](std::uint32_t id, double d) {
      if (d < best_d || (d == best_d && best >= 0 && id < best)) best = id, best_d = d;
      return true;
    });
    return best;
  }

 private:
  std::int64_t Bucket(const Eigen::Vector3d& p) const { return Key(static_cast<std::int64_t>(std::floor(p.x() / cell_)), static_cast<std::int64_t>(std::floor(p.y() / cell_))); }
  static std::int64_t Key(std::int64_t x, std::int64_t y) { return (x << 32) ^ (y & 0xffffffff); }
  template <class At>
  std::vector<std::uint32_t> Collect(const Eigen::Vector3d& p, double r, const At& at, bool xy) const {
    std::vector<std::uint32_t> out;
    Visit(p, r, at, [&](std::uint32_t id, double) {
      out.push_back(id);
      return true;
    }, xy);
    return out;
  }
  /// f(id, distance) for ids within r (3-D, or x-y only); f returns false to stop.
  template <class At, class F>
  void Visit(const Eigen::Vector3d& p, double r, const At& at, F&& f, bool xy = false) const {
    const auto x0 = static_cast<std::int64_t>(std::floor((p.x() - r) / cell_)), x1 = static_cast<std::int64_t>(std::floor((p.x() + r) / cell_));
    const auto y0 = static_cast<std::int64_t>(std::floor((p.y() - r) / cell_)), y1 = static_cast<std::int64_t>(std::floor((p.y() + r) / cell_));
    for (auto y = y0; y <= y1; ++y) {
      for (auto x = x0; x <= x1; ++x) {
        const auto it = buckets_.find(Key(x, y));
        if (it == buckets_.end()) continue;
        for (std::uint32_t id : it->second) {
          const double d = xy ? (at(id) - p).template head<2>().norm() : (at(id) - p).norm();
          if (d <= r && !f(id, d)) return;
        }
      }
    }
  }

  double cell_;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> buckets_;
};

}  // namespace cairn::topo
