#include "cairn/yaml/strict.hpp"

#include <cmath>

namespace cairn::yaml {

void Fail(const std::string& path, const std::string& what) { throw SchemaError{path + ": " + what}; }

std::string Describe(const YAML::Node& n) {
  if (!n) return "nothing";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}

void OnlyKeys(const YAML::Node& n, const std::string& path, const std::set<std::string>& allowed) {
  if (!n || !n.IsMap()) Fail(path, "expected a mapping, got " + Describe(n));
  for (const auto& kv : n) {
    const std::string key = kv.first.as<std::string>();
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(path.empty() ? key : path + "." + key, "unknown key (allowed: " + list + ")");
    }
  }
}

double Number(const YAML::Node& n, const std::string& path) {
  if (!n || !n.IsScalar()) Fail(path, "expected a number, got " + Describe(n));
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) Fail(path, "expected a finite number, got " + Describe(n));
    return v;
  } catch (const YAML::Exception&) {
    Fail(path, "expected a number, got " + Describe(n));
  }
}

std::vector<double> Numbers(const YAML::Node& n, const std::string& path, std::size_t count) {
  if (!n || !n.IsSequence() || n.size() != count) Fail(path, "expected a list of " + std::to_string(count) + " numbers, got " + Describe(n));
  std::vector<double> v;
  for (std::size_t i = 0; i < count; ++i) v.push_back(Number(n[i], path + "[" + std::to_string(i) + "]"));
  return v;
}

std::uint64_t Unsigned(const YAML::Node& n, const std::string& path) {
  if (!n || !n.IsScalar()) Fail(path, "expected a non-negative integer, got " + Describe(n));
  const std::string s = n.Scalar();
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 19) {
    Fail(path, "expected a non-negative integer, got " + Describe(n));
  }
  return std::stoull(s);
}

bool Bool(const YAML::Node& n, const std::string& path) {
  if (!n || !n.IsScalar()) Fail(path, "expected true or false, got " + Describe(n));
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(path, "expected true or false, got " + Describe(n));
  }
}

std::string String(const YAML::Node& n, const std::string& path) {
  if (!n || !n.IsScalar()) Fail(path, "expected a string, got " + Describe(n));
  return n.Scalar();
}

std::vector<std::string> Strings(const YAML::Node& n, const std::string& path) {
  if (!n || !n.IsSequence()) Fail(path, "expected a list, got " + Describe(n));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) out.push_back(String(n[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace cairn::yaml
