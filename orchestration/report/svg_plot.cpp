#include "report/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace cairn::report {
namespace {

const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Format(double v) {
  char buf[32];
  if (v != 0 && (std::fabs(v) >= 1e5 || std::fabs(v) < 1e-3)) {
    std::snprintf(buf, sizeof(buf), "%.2g", v);
  } else {
    const double r = std::round(v * 1000) / 1000;
    std::snprintf(buf, sizeof(buf), "%g", r == 0 ? 0.0 : r);  // a tick at zero (ceil(-1e-9) * step) is -0: print 0
  }
  return buf;
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!(hi > lo)) hi = lo + 1;
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) ticks.push_back(t);
  return ticks;
}

std::string LineChart(const std::vector<Series>& series, const ChartOptions& o) {
  const double left = 80, right = 170, top = 40, bottom = 55;
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  bool first = true;
  for (const auto& s : series) {
    for (const auto& [x, y] : s.points) {
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      if (first) {
        x0 = x1 = x;
        y1 = y;
        first = false;
      }
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  }
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  const auto xt = NiceTicks(x0, x1), yt = NiceTicks(y0, y1);
  x0 = std::min(x0, xt.front());
  x1 = std::max(x1, xt.back());
  y0 = std::min(y0, yt.front());
  y1 = std::max(y1, yt.back());
  auto X = [&](double x) { return left + (x - x0) / (x1 - x0) * pw; };
  auto Y = [&](double y) { return top + ph - (y - y0) / (y1 - y0) * ph; };

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width << "\" height=\"" << o.height
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg << "<text x=\"" << o.width / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"16\">" << Escape(o.title) << "</text>\n";
  for (double t : xt) {
    svg << "<line x1=\"" << X(t) << "\" y1=\"" << top << "\" x2=\"" << X(t) << "\" y2=\"" << top + ph
        << "\" stroke=\"#e5e5e5\"/>\n<text x=\"" << X(t) << "\" y=\"" << top + ph + 18 << "\" text-anchor=\"middle\">"
        << Format(t) << "</text>\n";
  }
  for (double t : yt) {
    svg << "<line x1=\"" << left << "\" y1=\"" << Y(t) << "\" x2=\"" << left + pw << "\" y2=\"" << Y(t)
        << "\" stroke=\"#e5e5e5\"/>\n<text x=\"" << left - 8 << "\" y=\"" << Y(t) + 4 << "\" text-anchor=\"end\">"
        << Format(t) << "</text>\n";
  }
  svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
      << "\" fill=\"none\" stroke=\"#333\"/>\n";
  svg << "<text x=\"" << left + pw / 2 << "\" y=\"" << o.height - 12 << "\" text-anchor=\"middle\">" << Escape(o.x_label) << "</text>\n";
  svg << "<text transform=\"translate(18," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">" << Escape(o.y_label) << "</text>\n";
  for (std::size_t i = 0; i < series.size(); ++i) {
    const char* color = kColors[i % 8];
    std::string pts;
    for (const auto& [x, y] : series[i].points) {
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      pts += Format(X(x)) + "," + Format(Y(y)) + " ";
    }
    if (!pts.empty()) svg << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"2\" points=\"" << pts << "\"/>\n";
    const double ly = top + 14 + 20.0 * static_cast<double>(i);
    svg << "<line x1=\"" << left + pw + 15 << "\" y1=\"" << ly << "\" x2=\"" << left + pw + 40 << "\" y2=\"" << ly
        << "\" stroke=\"" << color << "\" stroke-width=\"3\"/>\n<text x=\"" << left + pw + 46 << "\" y=\"" << ly + 4
        << "\">" << Escape(series[i].name) << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

std::string BarChart(const std::vector<std::string>& categories, const std::vector<BarSeries>& series, const ChartOptions& o) {
  const double left = 80, right = 170, top = 40, bottom = 75;
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  double y1 = 0;
  for (const auto& s : series) {
    for (double v : s.values) {
      if (std::isfinite(v)) y1 = std::max(y1, v);
    }
  }
  if (y1 <= 0) y1 = 1;
  const auto yt = NiceTicks(0, y1);
  y1 = std::max(y1, yt.back());
  auto Y = [&](double y) { return top + ph - y / y1 * ph; };
  const double group = categories.empty() ? pw : pw / static_cast<double>(categories.size());
  const double bar = series.empty() ? 0 : 0.8 * group / static_cast<double>(series.size());

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width << "\" height=\"" << o.height
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg << "<text x=\"" << o.width / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"16\">" << Escape(o.title) << "</text>\n";
  for (double t : yt) {
    svg << "<line x1=\"" << left << "\" y1=\"" << Y(t) << "\" x2=\"" << left + pw << "\" y2=\"" << Y(t)
        << "\" stroke=\"#e5e5e5\"/>\n<text x=\"" << left - 8 << "\" y=\"" << Y(t) + 4 << "\" text-anchor=\"end\">"
        << Format(t) << "</text>\n";
  }
  for (std::size_t c = 0; c < categories.size(); ++c) {
    const double gx = left + group * static_cast<double>(c);
    for (std::size_t i = 0; i < series.size(); ++i) {
      if (c >= series[i].values.size() || !std::isfinite(series[i].values[c])) continue;
      const double v = std::max(0.0, series[i].values[c]);
      svg << "<rect x=\"" << Format(gx + 0.1 * group + bar * static_cast<double>(i)) << "\" y=\"" << Format(Y(v)) << "\" width=\""
          << Format(bar) << "\" height=\"" << Format(top + ph - Y(v)) << "\" fill=\"" << kColors[i % 8] << "\"><title>"
          << Escape(series[i].name + " " + categories[c] + ": " + Format(v)) << "</title></rect>\n";
    }
    svg << "<text x=\"" << Format(gx + group / 2) << "\" y=\"" << top + ph + 16 << "\" text-anchor=\"middle\" font-size=\"11\">"
        << Escape(categories[c]) << "</text>\n";
  }
  svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
      << "\" fill=\"none\" stroke=\"#333\"/>\n";
  svg << "<text x=\"" << left + pw / 2 << "\" y=\"" << o.height - 12 << "\" text-anchor=\"middle\">" << Escape(o.x_label) << "</text>\n";
  svg << "<text transform=\"translate(18," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">" << Escape(o.y_label) << "</text>\n";
  for (std::size_t i = 0; i < series.size(); ++i) {
    const double ly = top + 14 + 20.0 * static_cast<double>(i);
    svg << "<rect x=\"" << left + pw + 15 << "\" y=\"" << ly - 6 << "\" width=\"25\" height=\"12\" fill=\"" << kColors[i % 8]
        << "\"/>\n<text x=\"" << left + pw + 46 << "\" y=\"" << ly + 4 << "\">" << Escape(series[i].name) << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

std::string HeatMap(const std::vector<Cell>& cells, double cell_m, const std::vector<Series>& tracks, const ChartOptions& o,
                    const std::string& value_label) {
  const double left = 60, right = 170, top = 40, bottom = 50;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, vmax = 0;
  auto grow = [&](double x, double y) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  };
  for (const auto& c : cells) {
    grow(c.x, c.y);
    grow(c.x + cell_m, c.y + cell_m);
    vmax = std::max(vmax, c.value);
  }
  for (const auto& t : tracks) {
    for (const auto& [x, y] : t.points) grow(x, y);
  }
  if (!(x1 > x0) || !(y1 > y0)) x0 = y0 = 0, x1 = y1 = 1;
  // One scale for both axes (a map), fitted into the plot area.
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  const double k = std::min(pw / (x1 - x0), ph / (y1 - y0));
  auto X = [&](double x) { return left + (x - x0) * k; };
  auto Y = [&](double y) { return top + ph - (y - y0) * k; };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width << "\" height=\"" << o.height << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text x=\"" << o.width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" << Escape(o.title) << "</text>\n";
  s << "<rect x=\"" << X(x0) << "\" y=\"" << Y(y1) << "\" width=\"" << (x1 - x0) * k << "\" height=\"" << (y1 - y0) * k
    << "\" fill=\"none\" stroke=\"#999\"/>\n";
  for (const auto& c : cells) {
    if (c.value <= 0 || vmax <= 0) continue;
    const double f = std::clamp(c.value / vmax, 0.0, 1.0);
    const int g = static_cast<int>(std::lround(255 * (1 - f)));
    s << "<rect x=\"" << X(c.x) << "\" y=\"" << Y(c.y + cell_m) << "\" width=\"" << cell_m * k << "\" height=\"" << cell_m * k
      << "\" fill=\"rgb(255," << g << "," << g << ")\"/>\n";
  }
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const char* colour = kColors[i % (sizeof(kColors) / sizeof(kColors[0]))];
    s << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1.2\" points=\"";
    for (const auto& [x, y] : tracks[i].points) s << X(x) << "," << Y(y) << " ";
    s << "\"/>\n";
    const double ly = top + 18 * static_cast<double>(i);
    s << "<line x1=\"" << o.width - right + 15 << "\" y1=\"" << ly << "\" x2=\"" << o.width - right + 35 << "\" y2=\"" << ly << "\" stroke=\"" << colour
      << "\" stroke-width=\"2\"/>\n<text x=\"" << o.width - right + 40 << "\" y=\"" << ly + 4 << "\">" << Escape(tracks[i].name) << "</text>\n";
  }
  const double ly = top + 18 * static_cast<double>(tracks.size()) + 10;
  s << "<rect x=\"" << o.width - right + 15 << "\" y=\"" << ly << "\" width=\"20\" height=\"12\" fill=\"rgb(255,0,0)\"/>\n<text x=\""
    << o.width - right + 40 << "\" y=\"" << ly + 10 << "\">" << Escape(value_label) << " " << Format(vmax) << "</text>\n";
  // Scale bar: a nice length near a fifth of the width.
  const double bar = NiceTicks(0, (x1 - x0) / 5, 1).size() > 1 ? NiceTicks(0, (x1 - x0) / 5, 1)[1] : (x1 - x0) / 5;
  s << "<line x1=\"" << left << "\" y1=\"" << o.height - 20 << "\" x2=\"" << left + bar * k << "\" y2=\"" << o.height - 20
    << "\" stroke=\"black\" stroke-width=\"3\"/>\n<text x=\"" << left + bar * k + 6 << "\" y=\"" << o.height - 16 << "\">" << Format(bar) << " m</text>\n";
  s << "</svg>\n";
  return s.str();
}

}  // namespace cairn::report
