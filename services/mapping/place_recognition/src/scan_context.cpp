#include "cairn/place_recognition/scan_context.hpp"

#include <algorithm>
#include <cmath>

namespace cairn::place_recognition {

ScanContextPlusPlus::ScanContextPlusPlus(ScanContextOptions options) : options_(options) {}

std::vector<float> ScanContextPlusPlus::Context(const OrganizedScan& scan, const Eigen::Vector2f& offset) const {
  const int R = options_.rings, S = options_.sectors;
  constexpr float kNoPoint = -1000;
  std::vector<float> sc(static_cast<std::size_t>(R) * S, kNoPoint);
  for (std::size_t i = 0; i < scan.xyz.size(); ++i) {
    if (scan.range[i] <= 0) continue;
    const Eigen::Vector3f& p = scan.xyz[i];
    const float x = p.x() - offset.x(), y = p.y() - offset.y(), z = p.z() + static_cast<float>(options_.lidar_height_m);
    const double range = std::hypot(x, y);
    if (range > options_.max_radius_m) continue;
    double angle = std::atan2(y, x) * 180.0 / M_PI;  // [0, 360) as the reference's xy2theta
    if (angle < 0) angle += 360.0;
    const int ring = std::clamp(static_cast<int>(std::ceil(range / options_.max_radius_m * R)), 1, R) - 1;
    const int sector = std::clamp(static_cast<int>(std::ceil(angle / 360.0 * S)), 1, S) - 1;
    float& bin = sc[static_cast<std::size_t>(ring) * S + sector];
    bin = std::max(bin, z);
  }
  for (float& v : sc) {
    if (v == kNoPoint) v = 0;
  }
  return sc;
}

std::pair<double, int> ScanContextPlusPlus::ContextDistance(const std::vector<float>& a, const std::vector<float>& b) const {
  const int R = options_.rings, S = options_.sectors;
  // Sector keys (column means) and the shift of b that best matches a.
  std::vector<double> ka(S, 0.0), kb(S, 0.0);
  for (int r = 0; r < R; ++r) {
    for (int s = 0; s < S; ++s) {
      ka[s] += a[r * S + s] / R;
      kb[s] += b[r * S + s] / R;
    }
  }
  int key_shift = 0;
  double key_best = 1e300;
  for (int shift = 0; shift < S; ++shift) {
    double d = 0;
    for (int s = 0; s < S; ++s) {
      const double e = ka[s] - kb[((s - shift) % S + S) % S];  // b shifted right by `shift`
      d += e * e;
    }
    if (d < key_best) {
      key_best = d;
      key_shift = shift;
    }
  }
  const int radius = static_cast<int>(std::lround(0.5 * options_.search_ratio * S));
  double best = 1e300;
  int best_shift = key_shift;
  for (int k = -radius; k <= radius; ++k) {
    const int shift = ((key_shift + k) % S + S) % S;
    double sum = 0;
    int effective = 0;
    for (int s = 0; s < S; ++s) {
      const int sb = ((s - shift) % S + S) % S;
      double dot = 0, na = 0, nb = 0;
      for (int r = 0; r < R; ++r) {
        const double x = a[r * S + s], y = b[r * S + sb];
        dot += x * y;
        na += x * x;
        nb += y * y;
      }
      if (na == 0 || nb == 0) continue;  // empty sectors do not count
      sum += dot / std::sqrt(na * nb);
      ++effective;
    }
    const double d = effective ? 1.0 - sum / effective : 1.0;
    if (d < best) {
      best = d;
      best_shift = shift;
    }
  }
  return {best, best_shift};
}

Descriptor ScanContextPlusPlus::Describe(const OrganizedScan& scan) const {
  Descriptor d;
  d.data = Context(scan, Eigen::Vector2f::Zero());
  const int R = options_.rings, S = options_.sectors;
  d.key.assign(R, 0.0f);
  for (int r = 0; r < R; ++r) {
    for (int s = 0; s < S; ++s) d.key[r] += d.data[r * S + s] / static_cast<float>(S);
  }
  if (options_.lateral_shift_m > 0) {
    for (float side : {1.0f, -1.0f}) {
      d.alternate_data.push_back(Context(scan, {0.0f, side * static_cast<float>(options_.lateral_shift_m)}));
      std::vector<float> key(R, 0.0f);
      for (int r = 0; r < R; ++r) {
        for (int s = 0; s < S; ++s) key[r] += d.alternate_data.back()[r * S + s] / static_cast<float>(S);
      }
      d.alternates.push_back(std::move(key));
    }
  }
  return d;
}

double ScanContextPlusPlus::Distance(const Descriptor& q, const Descriptor& c) const {
  double best = ContextDistance(q.data, c.data).first;
  for (const auto& a : q.alternate_data) best = std::min(best, ContextDistance(a, c.data).first);
  return best;
}

}  // namespace cairn::place_recognition
