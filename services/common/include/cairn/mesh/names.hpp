// Topic and instance naming. ROS-facing topics are "rt/<robot>/<name>" (rmw_cyclonedds maps the
// ROS topic /<robot>/<name> to that DDS topic); the mesh's own topics live under "cairn/".
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::mesh {

/// Robot ids: 1-31 characters of [a-z0-9_], starting with a letter (they are ROS namespaces).
Result<void> ValidateRobotId(std::string_view id);

/// Every id of a list (as given to --robots), and no id twice.
Result<void> ValidateRobotIds(const std::vector<std::string>& ids);

/// Service names: 1-63 characters of [a-z0-9_], starting with a letter (they become parts of DDS
/// topic names, which allow neither '-' nor '.').
Result<void> ValidateServiceName(std::string_view name);

/// "rt/<robot>/<name>"; an empty robot gives "rt/<name>".
std::string RosTopic(std::string_view robot, std::string_view name);

/// "cairn/eval/<robot>/<name>": evaluation-only topics (ground truth) no robot service may read.
std::string EvalTopic(std::string_view robot, std::string_view name);

/// "cairn/robots/<robot>/state": a robot's RobotState (team.idl), every tick of its mapping
/// service, for the operator and the orchestrator.
std::string RobotStateTopic(std::string_view robot);

}  // namespace cairn::mesh
