// What the bench tables share: a table written as markdown and CSV, numbers with a fixed number
// of digits ("n/a" for NaN), a text file written, and the mean and sample standard deviation of
// the finite values.
#pragma once

#include <string>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::evaluation {

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string Markdown() const;
  std::string Csv() const;
};

/// `v` with `digits` decimals; "n/a" when it is not finite.
std::string F(double v, int digits = 2);

/// Writes `text` to `path` (replacing it); an error names the path.
Result<void> WriteText(const std::string& path, const std::string& text);

/// Of the finite values: the mean (NaN when there are none) and the sample std (0 below two).
double Mean(const std::vector<double>& v);
double Std(const std::vector<double>& v);

}  // namespace cairn::evaluation
