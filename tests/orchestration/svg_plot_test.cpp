#include <gtest/gtest.h>

#include <cmath>

#include "report/svg_plot.hpp"

namespace cairn::report {
namespace {

TEST(SvgPlot, NiceTicksCoverTheRange) {
  EXPECT_EQ(NiceTicks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  const auto t = NiceTicks(0.3, 97);
  EXPECT_LE(t.front(), 20);
  EXPECT_GE(t.back(), 80);
}

TEST(SvgPlot, ChartHasSeriesLegendAndEscapedText) {
  const std::string svg = LineChart({{"odometry <kB>", {{0, 0}, {1, 2}, {2, 3}}}, {"topo", {{0, 1}, {2, 5}}}},
                                    {"Traffic & more", "t [s]", "bytes"});
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_EQ(std::count(svg.begin(), svg.end(), '\n') > 10, true);
  EXPECT_NE(svg.find("odometry &lt;kB&gt;"), std::string::npos);
  EXPECT_NE(svg.find("Traffic &amp; more"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  size_t lines = 0;
  for (size_t p = svg.find("<polyline"); p != std::string::npos; p = svg.find("<polyline", p + 1)) ++lines;
  EXPECT_EQ(lines, 2u);
}

TEST(SvgPlot, BarChartHasOneBarPerFiniteValueAndCategoryLabels) {
  const std::string svg =
      BarChart({"kitti00/vlp16", "lateral <8 m>"}, {{"sga", {96.2, 89.6}}, {"sc++", {93.9, std::nan("")}}}, {"AR@1", "case", "%"});
  std::size_t bars = 0;
  for (std::size_t p = svg.find("<rect x="); p != std::string::npos; p = svg.find("<rect x=", p + 1)) ++bars;
  EXPECT_EQ(bars, 3u + 1u + 2u);  // three bars, the frame, two legend swatches
  EXPECT_NE(svg.find("lateral &lt;8 m&gt;"), std::string::npos);
  EXPECT_NE(svg.find("<title>sga kitti00/vlp16: 96.2</title>"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_NE(svg.find(">0</text>"), std::string::npos) << "the axis starts at 0";
  EXPECT_EQ(svg.find(">-0</text>"), std::string::npos) << "a tick at zero reads 0, not -0";
}

TEST(SvgPlot, HeatMapDrawsNonZeroCellsTracksAndAScale) {
  const std::vector<Cell> cells = {{0, 0, 4.0}, {2, 0, 1.0}, {4, 0, 0.0}};
  const std::vector<Series> tracks = {{"r1", {{0, 0}, {6, 0}, {6, 6}}}, {"r<2>", {{0, 6}, {6, 6}}}};
  const std::string svg = HeatMap(cells, 2.0, tracks, {"overlap", "", ""}, "max [m]");
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  std::size_t rects = 0;
  for (std::size_t p = svg.find("fill=\"rgb(255,"); p != std::string::npos; p = svg.find("fill=\"rgb(255,", p + 1)) ++rects;
  EXPECT_EQ(rects, 3u);  // two cells (the zero one left out) and the legend swatch
  EXPECT_NE(svg.find("rgb(255,0,0)"), std::string::npos);  // the maximum is full red
  EXPECT_EQ(std::count(svg.begin(), svg.end(), '\n') > 5, true);
  EXPECT_NE(svg.find("r&lt;2&gt;"), std::string::npos);
  EXPECT_NE(svg.find(" m</text>"), std::string::npos);  // the scale bar
  EXPECT_EQ(svg.find("NaN"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

}  // namespace
}  // namespace cairn::report
