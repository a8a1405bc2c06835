// Small, dependency-free SVG charts for results a person looks at (traffic, coverage, ...).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace cairn::report {

struct Series {
  std::string name;
  std::vector<std::pair<double, double>> points;  ///< (x, y), x ascending
};

struct ChartOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 800;
  int height = 450;
};

/// A line chart with axes, grid, ticks and a legend; series get distinct colours.
std::string LineChart(const std::vector<Series>& series, const ChartOptions& options);

/// "Nice" axis ticks covering [lo, hi] (1, 2, 5 x 10^k steps).
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

}  // namespace cairn::report
