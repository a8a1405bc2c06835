// Faults injected on purpose during a mission (FaultSpec: `kill:r2/mapping@25`,
// `stop:r1/allocator@10+5`) and what became of each: when it was injected, when the supervisor saw
// it (the process gone or silent) and when the process was back (a new instance announced). Times
// are sim seconds; in lockstep a dead member holds the clock, so the sim time between injection and
// recovery is what the team lost, and none passes while it is restarted.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mission/mission.hpp"
#include "mission/supervisor.hpp"

namespace cairn::orchestration {

struct FaultRecord {
  FaultSpec spec;
  bool injected = false, continued = false;
  int pid = -1;                ///< the process it hit
  unsigned restarts_before = 0;
  double injected_s = -1, detected_s = -1, recovered_s = -1;  ///< [s] sim time; -1: not (yet)
  std::string error;           ///< why it could not be injected
};

class FaultInjector {
 public:
  /// Sets the radio's links and the robots cut off (the radio service's Configure call).
  using ConfigureRadio = std::function<Result<void>(const radio::LinkConfig&, const std::vector<std::string>& cut)>;

  /// `radio`: the mission's link settings, what a radio fault departs from and returns to.
  FaultInjector(std::vector<FaultSpec> faults, radio::LinkConfig radio);
  /// The first fault whose target is not among `instances`, as an error; none when all are.
  /// (A radio fault needs the "radio" process.)
  static Result<void> CheckTargets(const std::vector<FaultSpec>& faults, const std::vector<std::string>& instances);

  /// At sim time `sim_s`: injects what is due, continues what was stopped long enough, and notes
  /// detections and recoveries from the supervisor's view. Call after every tick and while a
  /// tick waits.
  void Step(double sim_s, Supervisor& supervisor, const ConfigureRadio& configure);
  /// True while a process fault injected has not been recovered from.
  bool Pending() const;
  const std::vector<FaultRecord>& records() const { return records_; }
  nlohmann::json ToJson() const;

 private:
  /// The links with every radio fault in force at sim_s applied over the mission's.
  radio::LinkConfig LinksAt(double sim_s) const;
  std::vector<std::string> CutAt(double sim_s) const;

  std::vector<FaultRecord> records_;
  radio::LinkConfig radio_;
};

/// What the team's mapping services do not hold at a mission's end, from their counters (`services`:
/// metrics.json's, instance name -> {"counters": {...}}), per robot of `robots`:
///   keyframes_not_held  its keyframes (`keyframes`) less the fewest any peer holds (`keyframes_held_<r>`);
///   own_keyframes_lost  the most a peer holds of its keyframes less its own count (a store that lost some);
///   deltas_not_held     its subgraph deltas (`subgraph_deltas`) less the fewest a peer applied (`deltas_applied_<r>`);
///   loops_missing       the most loops any robot's graph holds (`loops_held`) less its own.
/// Totals beside. The last tick's messages may still be on their way at the end (a few per robot).
/// A robot without a mapping service's counters is left out and named in "unknown".
nlohmann::json DataLost(const nlohmann::json& services, const std::vector<std::string>& robots);

/// How the peers of a robot whose radio was cut saw it go (`faults`: FaultInjector::ToJson's, filled
/// in place; `services` as for DataLost): per "cut" fault on a robot, from the other robots'
/// counters of their latest spell of its absence (`absent_detected_s_<r>`, `absent_shared_s_<r>`,
/// `absent_timeout_s_<r>`) where it began within the cut:
///   detected_s      the first peer's tick that counted it absent;
///   timeout_s       the earliest time its silence passed a peer's timeout;
///   tasks_shared_s  the last of the peers' ticks that shared its tasks out (null while one has not);
///   noticed_by      the peers that counted it absent.
void PeersNoticed(nlohmann::json& faults, const nlohmann::json& services, const std::vector<std::string>& robots);

}  // namespace cairn::orchestration
