#include "cairn/tsp/cost_matrix.hpp"

#include <cmath>

namespace cairn::tsp {
namespace {

std::string Entry(std::size_t i, std::size_t j) { return "cost[" + std::to_string(i) + "][" + std::to_string(j) + "]"; }

}  // namespace

Result<CostMatrix> CostMatrix::FromFlat(std::size_t n, std::vector<double> c) {
  if (c.size() != n * n) return Error{"cost matrix has " + std::to_string(c.size()) + " entries, expected " + std::to_string(n) + " x " + std::to_string(n)};
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const double v = c[i * n + j];
      if (!std::isfinite(v)) return Error{Entry(i, j) + " is not finite"};
      if (v < 0) return Error{Entry(i, j) + " is negative"};
      if (i == j && v != 0) return Error{Entry(i, j) + " is not 0"};
      if (j > i && std::abs(v - c[j * n + i]) > 1e-9 * std::max(1.0, std::abs(v))) {
        return Error{Entry(i, j) + " differs from " + Entry(j, i) + " (the matrix must be symmetric)"};
      }
    }
  }
  return CostMatrix(n, std::move(c));
}

Result<CostMatrix> CostMatrix::FromRows(const std::vector<std::vector<double>>& rows) {
  const std::size_t n = rows.size();
  std::vector<double> c;
  c.reserve(n * n);
  for (std::size_t i = 0; i < n; ++i) {
    if (rows[i].size() != n) return Error{"cost row " + std::to_string(i) + " has " + std::to_string(rows[i].size()) + " entries, expected " + std::to_string(n)};
    c.insert(c.end(), rows[i].begin(), rows[i].end());
  }
  return FromFlat(n, std::move(c));
}

CostMatrix CostMatrix::Euclidean(const std::vector<std::pair<double, double>>& xy, bool round) {
  const std::size_t n = xy.size();
  std::vector<double> c(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      double d = std::hypot(xy[i].first - xy[j].first, xy[i].second - xy[j].second);
      if (round) d = std::floor(d + 0.5);  // TSPLIB nint
      c[i * n + j] = c[j * n + i] = d;
    }
  }
  return CostMatrix(n, std::move(c));
}

}  // namespace cairn::tsp
