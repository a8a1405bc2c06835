// The services a mission can launch, and how: binary, scope (one per mission or one per robot),
// whether it is stateless (restarted when it dies) and its command line.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "mission/mission.hpp"

namespace cairn::orchestration {

struct ProcessSpec {
  std::string name;       ///< unique in the mission, e.g. "r1/diag"
  std::string instance;   ///< the service instance it announces (for heartbeat watching)
  std::vector<std::string> argv;
  bool restart = false;   ///< stateless: restart when it dies
  bool lockstep_member = false;  ///< joins the lockstep clock: the mission waits for it
};

struct CatalogEntry {
  std::string service;
  std::string binary;
  bool per_robot;
  bool stateless;
  bool lockstep_member;
  std::string summary;
};

/// Every service the orchestrator knows.
const std::vector<CatalogEntry>& Catalog();
const CatalogEntry* FindService(const std::string& service);

/// The robots explore: their mapping service runs the exploration tick (the stack has an allocator).
bool Explores(const MissionSpec& mission);

/// Gives every robot without a start pose its place in the world's deployment area (the world is
/// generated to find it), so that the simulator and the mapping services agree on the starts; an
/// error names a world that cannot be made or has too few places.
Result<void> ResolveStarts(MissionSpec& mission);

/// The processes of a mission, with binaries from `bin_dir`; an unknown or missing service is an
/// error naming it.
Result<std::vector<ProcessSpec>> PlanProcesses(const MissionSpec& mission, const std::string& bin_dir,
                                               const std::string& out_dir);

}  // namespace cairn::orchestration
