#include "cairn/place_recognition/scan.hpp"

#include <cmath>

namespace cairn::place_recognition {

std::size_t OrganizedScan::returns() const {
  std::size_t n = 0;
  for (float r : range) n += r > 0;
  return n;
}

Result<void> Validate(const OrganizedScan& s) {
  if (s.rows < 2 || s.cols < 8) return Error{"scan is " + std::to_string(s.rows) + " x " + std::to_string(s.cols) + " (needs at least 2 rows and 8 columns)"};
  const std::size_t n = static_cast<std::size_t>(s.rows) * s.cols;
  if (s.range.size() != n || s.xyz.size() != n) {
    return Error{"scan of " + std::to_string(s.rows) + " x " + std::to_string(s.cols) + " has " + std::to_string(s.range.size()) +
                 " ranges and " + std::to_string(s.xyz.size()) + " points"};
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(s.range[i]) || s.range[i] < 0) return Error{"scan range " + std::to_string(i) + " is not a finite non-negative number"};
    if (s.range[i] > 0 && !s.xyz[i].allFinite()) return Error{"scan point " + std::to_string(i) + " is not finite but has a range"};
  }
  if (s.returns() == 0) return Error{"scan has no returns"};
  return Ok();
}

OrganizedScan ProjectToRangeImage(const std::vector<Eigen::Vector3f>& points, int rows, int cols, double fov_up_deg, double fov_down_deg) {
  OrganizedScan s;
  s.rows = rows;
  s.cols = cols;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  s.xyz.assign(static_cast<std::size_t>(rows) * cols, Eigen::Vector3f(nan, nan, nan));
  s.range.assign(s.xyz.size(), 0.0f);
  const double up = fov_up_deg * M_PI / 180, down = fov_down_deg * M_PI / 180;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const double r = p.norm();
    if (r < 1e-3) continue;
    const double elevation = std::asin(p.z() / r), azimuth = std::atan2(p.y(), p.x());
    const int row = static_cast<int>(std::floor((up - elevation) / (up - down) * rows));
    // azimuth = pi - 2 pi (c + 0.5) / cols  =>  c = (pi - azimuth) / (2 pi) cols - 0.5
    int col = static_cast<int>(std::lround((M_PI - azimuth) / (2 * M_PI) * cols - 0.5));
    col = ((col % cols) + cols) % cols;
    if (row < 0 || row >= rows) continue;
    const std::size_t i = static_cast<std::size_t>(row) * cols + col;
    if (s.range[i] == 0 || r < s.range[i]) {
      s.range[i] = static_cast<float>(r);
      s.xyz[i] = p;
    }
  }
  return s;
}

}  // namespace cairn::place_recognition
