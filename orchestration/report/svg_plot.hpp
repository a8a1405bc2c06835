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

/// Grouped bars: one group per category (labelled under the axis), one bar per series in each,
/// values[series][category]; non-finite values leave a gap. The y axis starts at 0.
struct BarSeries {
  std::string name;
  std::vector<double> values;
};
std::string BarChart(const std::vector<std::string>& categories, const std::vector<BarSeries>& series, const ChartOptions& options);

/// A top-down map: grid cells coloured by value (white 0 to red at the maximum; cells of 0 are
/// left out) under the tracks drawn as polylines, one colour each, with a legend and a scale bar.
struct Cell {
  double x = 0, y = 0;  ///< the cell's lower corner [m]
  double value = 0;
};
std::string HeatMap(const std::vector<Cell>& cells, double cell_m, const std::vector<Series>& tracks, const ChartOptions& options,
                    const std::string& value_label);

/// "Nice" axis ticks covering [lo, hi] (1, 2, 5 x 10^k steps).
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

}  // namespace cairn::report
