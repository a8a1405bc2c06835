#include "cairn/mesh/names.hpp"

namespace cairn::mesh {

namespace {

Result<void> ValidateIdentifier(std::string_view id, const char* what, std::size_t max) {
  const auto bad = [&](const std::string& why) { return Error{std::string(what) + " '" + std::string(id) + "': " + why}; };
  if (id.empty() || id.size() > max) return bad("must have 1 to " + std::to_string(max) + " characters");
  if (!(id[0] >= 'a' && id[0] <= 'z')) return bad("must start with a lowercase letter");
  for (char c : id) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return bad("may only use a-z, 0-9 and '_'");
  }
  return Ok();
}

}  // namespace

Result<void> ValidateRobotId(std::string_view id) { return ValidateIdentifier(id, "robot id", 31); }
Result<void> ValidateRobotIds(const std::vector<std::string>& ids) {
  if (ids.empty()) return Error{"no robot ids"};
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (auto ok = ValidateRobotId(ids[i]); !ok) return ok;
    for (std::size_t j = 0; j < i; ++j) {
      if (ids[j] == ids[i]) return Error{"robot id '" + ids[i] + "' given twice"};
    }
  }
  return Ok();
}

Result<void> ValidateServiceName(std::string_view name) { return ValidateIdentifier(name, "service name", 63); }

std::string RosTopic(std::string_view robot, std::string_view name) {
  return robot.empty() ? "rt/" + std::string(name) : "rt/" + std::string(robot) + "/" + std::string(name);
}

std::string EvalTopic(std::string_view robot, std::string_view name) {
  return "cairn/eval/" + std::string(robot) + "/" + std::string(name);
}

std::string RobotStateTopic(std::string_view robot) { return "cairn/robots/" + std::string(robot) + "/state"; }

}  // namespace cairn::mesh
