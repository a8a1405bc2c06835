#include "cairn/tsp/tsplib.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace cairn::tsp {
namespace {

constexpr std::size_t kMaxDimension = 100000;

std::string Trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

bool Number(const std::string& token, double& v) {
  char* end = nullptr;
  v = std::strtod(token.c_str(), &end);
  return !token.empty() && *end == '\0' && std::isfinite(v);
}

// TSPLIB's ATT pseudo-Euclidean distance.
double Att(double dx, double dy) {
  const double r = std::sqrt((dx * dx + dy * dy) / 10.0);
  const double t = std::floor(r + 0.5);
  return t < r ? t + 1 : t;
}

}  // namespace

Result<TsplibProblem> ReadTsplib(const std::string& path, bool exact) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the TSPLIB file"};
  TsplibProblem p;
  std::size_t dim = 0;
  std::string type, format = "FULL_MATRIX", line;
  int n_line = 0;
  auto fail = [&](const std::string& what) { return Error{path + ":" + std::to_string(n_line) + ": " + what}; };
  std::vector<double> weights;
  bool coords = false, explicit_weights = false;
  std::vector<bool> seen;
  while (std::getline(in, line)) {
    ++n_line;
    const std::string t = Trim(line);
    if (t.empty()) continue;
    if (t == "EOF") break;
    if (t == "NODE_COORD_SECTION") {
      if (dim == 0) return fail("NODE_COORD_SECTION before DIMENSION");
      coords = true;
      p.coordinates.assign(dim, {0.0, 0.0});
      seen.assign(dim, false);
      for (std::size_t k = 0; k < dim; ++k) {
        if (!std::getline(in, line)) return fail("the file ends inside NODE_COORD_SECTION");
        ++n_line;
        std::istringstream ss(line);
        std::string a, b, c;
        double id = 0, x = 0, y = 0;
        if (!(ss >> a >> b >> c) || !Number(a, id) || !Number(b, x) || !Number(c, y)) return fail("expected 'id x y'");
        if (id < 1 || id > static_cast<double>(dim) || id != std::floor(id)) return fail("node id " + a + " is not in 1.." + std::to_string(dim));
        const auto i = static_cast<std::size_t>(id) - 1;
        if (seen[i]) return fail("node " + a + " appears twice");
        seen[i] = true;
        p.coordinates[i] = {x, y};
      }
      continue;
    }
    if (t == "EDGE_WEIGHT_SECTION") {
      explicit_weights = true;
      double v = 0;
      std::string token;
      std::size_t want = format == "FULL_MATRIX" ? dim * dim : dim * (dim + 1) / 2 - (format == "UPPER_ROW" ? dim : 0);
      while (weights.size() < want && in >> token) {
        if (!Number(token, v)) return fail("edge weight '" + token + "' is not a number");
        weights.push_back(v);
      }
      if (weights.size() < want) return fail("EDGE_WEIGHT_SECTION has " + std::to_string(weights.size()) + " of " + std::to_string(want) + " weights");
      continue;
    }
    if (t == "DISPLAY_DATA_SECTION" || t == "TOUR_SECTION" || t == "DEMAND_SECTION") break;
    const auto colon = t.find(':');
    if (colon == std::string::npos) return fail("expected 'KEY : value', got '" + t + "'");
    const std::string key = Trim(t.substr(0, colon)), value = Trim(t.substr(colon + 1));
    if (key == "NAME") p.name = value;
    if (key == "TYPE" && value != "TSP") return fail("TYPE " + value + " is not TSP (symmetric problems only)");
    if (key == "EDGE_WEIGHT_TYPE") type = value;
    if (key == "EDGE_WEIGHT_FORMAT") format = value;
    if (key == "DIMENSION") {
      double d = 0;
      if (!Number(value, d) || d < 1 || d != std::floor(d)) return fail("DIMENSION '" + value + "' is not a positive integer");
      if (d > static_cast<double>(kMaxDimension)) return fail("DIMENSION " + value + " is over " + std::to_string(kMaxDimension));
      dim = static_cast<std::size_t>(d);
    }
  }
  if (dim == 0) return Error{path + ": no DIMENSION"};
  p.edge_weight_type = type;
  if (type == "EUC_2D" || type == "CEIL_2D" || type == "ATT") {
    if (!coords) return Error{path + ": EDGE_WEIGHT_TYPE " + type + " needs a NODE_COORD_SECTION"};
    for (std::size_t i = 0; i < dim; ++i) {
      if (!seen[i]) return Error{path + ": node " + std::to_string(i + 1) + " has no coordinates"};
    }
    if (exact || type == "EUC_2D") {
      p.costs = CostMatrix::Euclidean(p.coordinates, !exact);
    } else {
      std::vector<double> c(dim * dim, 0.0);
      for (std::size_t i = 0; i < dim; ++i) {
        for (std::size_t j = i + 1; j < dim; ++j) {
          const double dx = p.coordinates[i].first - p.coordinates[j].first, dy = p.coordinates[i].second - p.coordinates[j].second;
          c[i * dim + j] = c[j * dim + i] = type == "ATT" ? Att(dx, dy) : std::ceil(std::hypot(dx, dy));
        }
      }
      p.costs = *CostMatrix::FromFlat(dim, std::move(c));
    }
    return p;
  }
  if (type == "EXPLICIT") {
    if (!explicit_weights) return Error{path + ": EDGE_WEIGHT_TYPE EXPLICIT needs an EDGE_WEIGHT_SECTION"};
    std::vector<double> c(dim * dim, 0.0);
    std::size_t k = 0;
    if (format == "FULL_MATRIX") {
      c = weights;
    } else if (format == "UPPER_ROW") {
      for (std::size_t i = 0; i < dim; ++i) {
        for (std::size_t j = i + 1; j < dim; ++j) c[i * dim + j] = c[j * dim + i] = weights[k++];
      }
    } else if (format == "LOWER_DIAG_ROW") {
      for (std::size_t i = 0; i < dim; ++i) {
        for (std::size_t j = 0; j <= i; ++j) c[i * dim + j] = c[j * dim + i] = weights[k++];
      }
    } else {
      return Error{path + ": EDGE_WEIGHT_FORMAT " + format + " is not supported (FULL_MATRIX, UPPER_ROW, LOWER_DIAG_ROW)"};
    }
    auto m = CostMatrix::FromFlat(dim, std::move(c));
    if (!m) return Error{path + ": " + m.error()};
    p.costs = std::move(*m);
    return p;
  }
  return Error{path + ": EDGE_WEIGHT_TYPE '" + type + "' is not supported (EUC_2D, CEIL_2D, ATT, EXPLICIT)"};
}

Result<std::vector<int>> ReadTour(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the tour file"};
  std::string line;
  while (std::getline(in, line) && Trim(line) != "TOUR_SECTION") {
  }
  if (!in) return Error{path + ": no TOUR_SECTION"};
  std::vector<int> tour;
  std::string token;
  while (in >> token) {
    double v = 0;
    if (!Number(token, v) || v != std::floor(v)) return Error{path + ": tour entry '" + token + "' is not an integer"};
    if (v == -1) return tour;
    if (v < 1 || v > static_cast<double>(kMaxDimension)) return Error{path + ": tour entry " + token + " is out of range"};
    tour.push_back(static_cast<int>(v) - 1);
  }
  return Error{path + ": the tour does not end with -1"};
}

}  // namespace cairn::tsp
