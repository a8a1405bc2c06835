// TSPLIB 95 files (Reinelt): problems with NODE_COORD_SECTION (EUC_2D, CEIL_2D, ATT) or an
// EXPLICIT FULL_MATRIX / UPPER_ROW / LOWER_DIAG_ROW, and tours (TOUR_SECTION ... -1). Node ids in
// the files are 1-based; in memory they are 0-based.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/tsp/cost_matrix.hpp"

namespace cairn::tsp {

struct TsplibProblem {
  std::string name;
  std::string edge_weight_type;                     ///< EUC_2D, CEIL_2D, ATT or EXPLICIT
  std::vector<std::pair<double, double>> coordinates;  ///< empty for EXPLICIT
  CostMatrix costs;                                 ///< TSPLIB's integer distances
};

/// `exact`: for coordinate problems, unrounded Euclidean distances instead of the type's
/// integer rule (the mTSP benchmark sets are scored that way).
Result<TsplibProblem> ReadTsplib(const std::string& path, bool exact = false);

/// A tour file: node ids 0-based in file order (for LKH's mTSP tours the dummy depots beyond the
/// problem's dimension are kept as they are).
Result<std::vector<int>> ReadTour(const std::string& path);

}  // namespace cairn::tsp
