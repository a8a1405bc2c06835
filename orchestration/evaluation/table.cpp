#include "table.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>

namespace cairn::evaluation {

std::string Table::Markdown() const {
  std::ostringstream s;
  for (const auto& h : header) s << "| " << h << " ";
  s << "|\n";
  for (std::size_t i = 0; i < header.size(); ++i) s << "|---";
  s << "|\n";
  for (const auto& r : rows) {
    for (const auto& c : r) s << "| " << c << " ";
    s << "|\n";
  }
  return s.str();
}

std::string Table::Csv() const {
  std::ostringstream s;
  for (std::size_t i = 0; i < header.size(); ++i) s << (i ? "," : "") << header[i];
  s << "\n";
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) s << (i ? "," : "") << r[i];
    s << "\n";
  }
  return s.str();
}

std::string F(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

Result<void> WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) return Error{"cannot write " + path};
  return Ok();
}

double Mean(const std::vector<double>& v) {
  double sum = 0;
  std::size_t n = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    sum += x;
    ++n;
  }
  return n ? sum / static_cast<double>(n) : std::nan("");
}

double Std(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  std::size_t n = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    s += (x - m) * (x - m);
    ++n;
  }
  return n > 1 ? std::sqrt(s / static_cast<double>(n - 1)) : 0.0;
}

}  // namespace cairn::evaluation
