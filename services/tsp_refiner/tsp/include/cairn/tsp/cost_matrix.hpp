// A symmetric travel-cost matrix between n places (metres, seconds, or TSPLIB units): what the
// routing cores (TSP, mTSP, MDVRP) take. Costs are finite, >= 0, symmetric, 0 on the diagonal.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::tsp {

class CostMatrix {
 public:
  CostMatrix() = default;
  /// Checks the rows; the error names the first bad entry ("cost[3][7] is negative").
  static Result<CostMatrix> FromRows(const std::vector<std::vector<double>>& rows);
  /// n x n, row-major; the same checks.
  static Result<CostMatrix> FromFlat(std::size_t n, std::vector<double> costs);
  /// Euclidean distances of 2-D points, rounded like TSPLIB's EUC_2D (nint) when `round`.
  static CostMatrix Euclidean(const std::vector<std::pair<double, double>>& xy, bool round);

  std::size_t size() const { return n_; }
  double operator()(std::size_t i, std::size_t j) const { return c_[i * n_ + j]; }
  const std::vector<double>& flat() const { return c_; }

 private:
  CostMatrix(std::size_t n, std::vector<double> c) : n_(n), c_(std::move(c)) {}
  std::size_t n_ = 0;
  std::vector<double> c_;
};

}  // namespace cairn::tsp
