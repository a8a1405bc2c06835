// Strict YAML reading for the project's files: every helper checks the node's kind and throws
// SchemaError("<path>: <what>") naming the field; a parser catches it at its boundary and turns
// it into a Result error.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace cairn::yaml {

struct SchemaError {
  std::string message;
};

[[noreturn]] void Fail(const std::string& path, const std::string& what);
/// "'text'", "a list", "a mapping" or "nothing", for messages.
std::string Describe(const YAML::Node& n);
/// A mapping whose keys are all in `allowed`.
void OnlyKeys(const YAML::Node& n, const std::string& path, const std::set<std::string>& allowed);
double Number(const YAML::Node& n, const std::string& path);
/// Exactly `count` numbers.
std::vector<double> Numbers(const YAML::Node& n, const std::string& path, std::size_t count);
std::uint64_t Unsigned(const YAML::Node& n, const std::string& path);
bool Bool(const YAML::Node& n, const std::string& path);
std::string String(const YAML::Node& n, const std::string& path);
std::vector<std::string> Strings(const YAML::Node& n, const std::string& path);

}  // namespace cairn::yaml
