// Peers that went silent, seen from one robot: when it counted each absent (its silence past the
// timeout), and when its own allocation shared out the tasks that peer had last told the team
// (the dropout goal: within 5 s of the timeout). Fed once per exploration tick, after the plan.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace cairn::explore {

struct TickPlan;

/// One spell of a peer's absence, as this robot saw it.
struct Absence {
  double timeout_s = 0;   ///< when its silence passed the timeout (last heard + timeout) [s]
  double detected_s = 0;  ///< the tick that first counted it absent [s]
  std::size_t tasks = 0;  ///< the tasks it had last told the team then
  /// The first tick whose allocation left the peer out and took at least one of its tasks (or,
  /// with no tasks to share, left it out) [s]; none while that has not happened, and never for a
  /// peer not tied to our frame.
  std::optional<double> shared_s;
  std::optional<double> back_s;  ///< heard again [s]
};

/// A peer absent at a tick, as the caller sees it.
struct AbsentPeer {
  double timeout_s = 0;  ///< when its silence passed the timeout [s]
  /// Its last tasks in our frame; none when it is not tied to our frame (its tasks mean nothing
  /// here and are never ours to share).
  std::optional<std::vector<Eigen::Vector3d>> tasks;
};

class AbsenceWatch {
 public:
  /// `merge_radius_m`: a peer's task counts as taken when an allocated task lies this near it (the
  /// explorer merges tasks this close into one).
  explicit AbsenceWatch(double merge_radius_m = 2.0) : merge_radius_m_(merge_radius_m) {}

  /// At a tick: the peers absent now; `plan` is the tick's (none: planning failed, nothing was shared).
  void Tick(double now_s, const std::map<std::string, AbsentPeer>& absent, const TickPlan* plan);

  /// Every spell per peer, oldest first.
  const std::map<std::string, std::vector<Absence>>& spells() const { return spells_; }

 private:
  double merge_radius_m_;
  std::map<std::string, std::vector<Absence>> spells_;
  std::map<std::string, std::optional<std::vector<Eigen::Vector3d>>> open_tasks_;  ///< the open spell's tasks, per peer
};

}  // namespace cairn::explore
