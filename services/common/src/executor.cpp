#include "cairn/mesh/executor.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace cairn::mesh {

Executor::Executor(Participant& participant) {
  waitset_ = Check(dds_create_waitset(participant.handle()), "dds_create_waitset");
  guard_ = Check(dds_create_guardcondition(participant.handle()), "dds_create_guardcondition");
  Check(dds_waitset_attach(waitset_, guard_, guard_), "dds_waitset_attach(guard)");
}

Executor::~Executor() {
  dds_delete(guard_);
  dds_delete(waitset_);
}

void Executor::Watch(RawReader& reader, std::function<void()> on_data) {
  const dds_entity_t cond = reader.read_condition();
  Check(dds_waitset_attach(waitset_, cond, cond), "dds_waitset_attach(" + reader.topic() + ")");
  watched_[cond] = Watched{std::move(on_data), reader.topic()};
}

void Executor::Unwatch(RawReader& reader) {
  const dds_entity_t cond = reader.read_condition();
  if (watched_.erase(cond)) dds_waitset_detach(waitset_, cond);
}

Executor::TimerId Executor::Every(std::chrono::nanoseconds period, std::function<void()> fn) {
  const TimerId id = next_timer_++;
  timers_[id] = Timer{Clock::now() + period, period, std::move(fn)};
  return id;
}

void Executor::Cancel(TimerId id) { timers_.erase(id); }

void Executor::Post(std::function<void()> fn) {
  {
    std::lock_guard lock(mutex_);
    posted_.push_back(std::move(fn));
  }
  dds_set_guardcondition(guard_, true);
}

void Executor::Stop() {
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  dds_set_guardcondition(guard_, true);
}

bool Executor::stopped() const {
  std::lock_guard lock(mutex_);
  return stopped_;
}

void Executor::RunPosted() {
  std::deque<std::function<void()>> batch;
  {
    std::lock_guard lock(mutex_);
    batch.swap(posted_);
  }
  for (auto& fn : batch) fn();
}

void Executor::RunDueTimers() {
  const auto now = Clock::now();
  std::vector<TimerId> due;
  for (const auto& [id, t] : timers_) {
    if (t.next <= now) due.push_back(id);
  }
  for (TimerId id : due) {
    auto it = timers_.find(id);
    if (it == timers_.end()) continue;  // cancelled by an earlier timer
    // Fixed-rate schedule without catching up on missed periods.
    it->second.next = std::max(it->second.next + it->second.period, now);
    auto fn = it->second.fn;  // the timer may cancel itself
    fn();
  }
}

void Executor::SpinOnce(std::chrono::nanoseconds timeout) {
  auto wait = timeout;
  for (const auto& [id, t] : timers_) {
    wait = std::min(wait, std::chrono::duration_cast<std::chrono::nanoseconds>(t.next - Clock::now()));
  }
  wait = std::max(wait, std::chrono::nanoseconds(0));
  dds_attach_t triggered[64];
  const dds_return_t n = dds_waitset_wait(waitset_, triggered, 64, wait.count());
  Check(n, "dds_waitset_wait");
  bool guard = false;
  for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 64); ++i) {
    const auto cond = static_cast<dds_entity_t>(triggered[i]);
    if (cond == guard_) {
      guard = true;
      continue;
    }
    if (auto it = watched_.find(cond); it != watched_.end()) {
      auto fn = it->second.on_data;  // the callback may Unwatch
      fn();
      it = watched_.find(cond);
      if (it == watched_.end()) continue;
      if (dds_triggered(cond) > 0) {
        ++unread_wakeups_;
        if (++it->second.unread_in_a_row >= 1000 && !it->second.warned) {
          it->second.warned = true;
          spdlog::warn("executor: the callback of '{}' returned 1000 times in a row with samples left in the reader; "
                       "the wait returns at once while they stay (a busy loop): take them as they come",
                       it->second.topic);
        }
      } else {
        it->second.unread_in_a_row = 0;
      }
    }
  }
  if (guard) {
    bool triggered_guard = false;
    dds_take_guardcondition(guard_, &triggered_guard);
    RunPosted();
  }
  RunDueTimers();
}

void Executor::Run() {
  while (!stopped()) SpinOnce(std::chrono::seconds(1));
}

}  // namespace cairn::mesh
