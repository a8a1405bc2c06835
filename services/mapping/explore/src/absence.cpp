#include "cairn/explore/absence.hpp"

#include <algorithm>

#include "cairn/explore/explorer.hpp"

namespace cairn::explore {

void AbsenceWatch::Tick(double now_s, const std::map<std::string, AbsentPeer>& absent, const TickPlan* plan) {
  // Spells that ended: the peer was heard again.
  for (auto& [robot, spells] : spells_) {
    if (spells.empty() || spells.back().back_s || absent.count(robot)) continue;
    spells.back().back_s = now_s;
    open_tasks_.erase(robot);
  }
  for (const auto& [robot, silence] : absent) {
    auto& spells = spells_[robot];
    if (spells.empty() || spells.back().back_s) {
      Absence a;
      a.timeout_s = silence.timeout_s;
      a.detected_s = now_s;
      a.tasks = silence.tasks ? silence.tasks->size() : 0;
      spells.push_back(a);
      open_tasks_[robot] = silence.tasks;
    }
    Absence& open = spells.back();
    const auto& tasks = open_tasks_[robot];
    if (open.shared_s || plan == nullptr || !tasks) continue;
    if (std::find(plan->depots.begin(), plan->depots.end(), robot) != plan->depots.end()) continue;
    const bool taken = tasks->empty() || std::any_of(tasks->begin(), tasks->end(), [&](const Eigen::Vector3d& t) {
                         return std::any_of(plan->tasks.begin(), plan->tasks.end(),
                                            [&](const Eigen::Vector3d& p) { return (p - t).head<2>().norm() <= merge_radius_m_; });
                       });
    if (taken) open.shared_s = now_s;
  }
}

}  // namespace cairn::explore
