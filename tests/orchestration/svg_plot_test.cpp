#include <gtest/gtest.h>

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

}  // namespace
}  // namespace cairn::report
