#include "cairn/place_recognition/scan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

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

namespace {

// An empty rows x cols image: no returns.
OrganizedScan Empty(int rows, int cols) {
  OrganizedScan s;
  s.rows = rows;
  s.cols = cols;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  s.xyz.assign(static_cast<std::size_t>(rows) * cols, Eigen::Vector3f(nan, nan, nan));
  s.range.assign(s.xyz.size(), 0.0f);
  return s;
}

// Point p (range r) into `row` at its azimuth's column, where it is the nearest so far:
// azimuth = pi - 2 pi (c + 0.5) / cols  =>  c = (pi - azimuth) / (2 pi) cols - 0.5.
void Keep(OrganizedScan& s, int row, const Eigen::Vector3f& p, double r) {
  int col = static_cast<int>(std::lround((M_PI - std::atan2(p.y(), p.x())) / (2 * M_PI) * s.cols - 0.5));
  col = ((col % s.cols) + s.cols) % s.cols;
  const std::size_t i = static_cast<std::size_t>(row) * s.cols + col;
  if (s.range[i] == 0 || r < s.range[i]) {
    s.range[i] = static_cast<float>(r);
    s.xyz[i] = p;
  }
}

}  // namespace

OrganizedScan ProjectToRangeImage(const std::vector<Eigen::Vector3f>& points, int rows, int cols, double fov_up_deg, double fov_down_deg) {
  OrganizedScan s = Empty(rows, cols);
  const double up = fov_up_deg * M_PI / 180, down = fov_down_deg * M_PI / 180;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const double r = p.norm();
    if (r < 1e-3) continue;
    const int row = static_cast<int>(std::floor((up - std::asin(p.z() / r)) / (up - down) * rows));
    if (row < 0 || row >= rows) continue;
    Keep(s, row, p, r);
  }
  return s;
}

OrganizedScan ProjectToBeams(const std::vector<Eigen::Vector3f>& points, int rows, int cols, double top_beam_deg, double bottom_beam_deg) {
  const double half = rows > 1 ? 0.5 * (top_beam_deg - bottom_beam_deg) / (rows - 1) : 0.5;
  return ProjectToRangeImage(points, rows, cols, top_beam_deg + half, bottom_beam_deg - half);
}

Result<OrganizedScan> ProjectByRing(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& ring, int rows, int cols) {
  if (ring.size() != points.size()) return Error{std::to_string(ring.size()) + " ring numbers for " + std::to_string(points.size()) + " points"};
  if (rows < 2 || cols < 8) return Error{"a range image of " + std::to_string(rows) + " x " + std::to_string(cols) + " (at least 2 x 8)"};
  // Which way the rings count: by the mean elevation of the lowest and the highest ring seen.
  int lo = rows, hi = -1;
  std::vector<double> sum(static_cast<std::size_t>(rows), 0.0);
  std::vector<int> n(static_cast<std::size_t>(rows), 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (ring[i] < 0 || ring[i] >= rows) return Error{"point " + std::to_string(i) + ": ring " + std::to_string(ring[i]) + " outside the LiDAR's " + std::to_string(rows) + " rows"};
    const Eigen::Vector3f& p = points[i];
    const double r = p.norm();
    if (!p.allFinite() || r < 1e-3) continue;
    sum[static_cast<std::size_t>(ring[i])] += std::asin(p.z() / r);
    ++n[static_cast<std::size_t>(ring[i])];
    lo = std::min(lo, ring[i]);
    hi = std::max(hi, ring[i]);
  }
  if (hi < 0) return Error{"no finite point"};
  const auto mean = [&](int k) { return sum[static_cast<std::size_t>(k)] / n[static_cast<std::size_t>(k)]; };
  const bool ring0_on_top = lo == hi || mean(lo) > mean(hi);  // row 0 is the highest beam
  OrganizedScan s = Empty(rows, cols);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    const double r = p.norm();
    if (!p.allFinite() || r < 1e-3) continue;
    Keep(s, ring0_on_top ? ring[i] : rows - 1 - ring[i], p, r);
  }
  return s;
}

}  // namespace cairn::place_recognition
