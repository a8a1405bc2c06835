#include "cairn/mesh/names.hpp"

namespace cairn::mesh {

Result<void> ValidateRobotId(std::string_view id) {
  const auto bad = [&](const char* why) { return Error{"robot id '" + std::string(id) + "': " + why}; };
  if (id.empty() || id.size() > 31) return bad("must have 1 to 31 characters");
  if (!(id[0] >= 'a' && id[0] <= 'z')) return bad("must start with a lowercase letter");
  for (char c : id) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return bad("may only use a-z, 0-9 and '_'");
  }
  return Ok();
}

std::string RosTopic(std::string_view robot, std::string_view name) {
  return robot.empty() ? "rt/" + std::string(name) : "rt/" + std::string(robot) + "/" + std::string(name);
}

std::string EvalTopic(std::string_view robot, std::string_view name) {
  return "cairn/eval/" + std::string(robot) + "/" + std::string(name);
}

}  // namespace cairn::mesh
