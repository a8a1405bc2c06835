// Runs a mission end to end: results directory, processes (supervised), the mission clock, the
// "mission" service that `cairn mission status|stop` talk to, and the final results.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "cairn/mesh/participant.hpp"
#include "mission/mission.hpp"

namespace cairn::orchestration {

struct Progress {
  std::uint64_t tick = 0;
  double sim_time_s = 0;
  double limit_s = 0;
  double wall_time_s = 0;
  int processes_running = 0;
  int processes_total = 0;
  std::string state;  ///< starting, running, stopping
  std::string note;   ///< a stall or a restart, when there is one
};

struct RunOptions {
  std::string bin_dir;                         ///< where the service binaries are
  std::function<void(const Progress&)> on_progress;  ///< called about twice a second
  const std::atomic<bool>* interrupt = nullptr;      ///< set by Ctrl-C
  std::chrono::milliseconds stall_timeout{60000};    ///< a lockstep tick may take this long
};

struct MissionResult {
  int exit_code = 0;       ///< 0 = reached its end; otherwise why not is in `error`
  std::string error;
  std::string out_dir;
  nlohmann::json summary;  ///< what `cairn mission report` prints
};

/// Runs `mission` on `domain` (its run tag isolates it); blocks until it ends.
MissionResult RunMission(const MissionSpec& mission, mesh::Domain& domain, const RunOptions& options);

}  // namespace cairn::orchestration
