// A single-threaded event loop over a DDS waitset: reader callbacks, timers and posted tasks all
// run on the thread that calls Run(), one at a time, so a service's state needs no locks.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "cairn/mesh/endpoint.hpp"

namespace cairn::mesh {

class Executor {
 public:
  using Clock = std::chrono::steady_clock;
  using TimerId = std::uint64_t;

  explicit Executor(Participant& participant);
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  /// Calls `on_data` whenever `reader` has samples; `on_data` should Take them. The reader must
  /// outlive the executor or be Unwatch()ed first.
  void Watch(RawReader& reader, std::function<void()> on_data);
  void Unwatch(RawReader& reader);

  /// Calls `fn` every `period`, first one period from now.
  TimerId Every(std::chrono::nanoseconds period, std::function<void()> fn);
  void Cancel(TimerId id);

  /// Runs `fn` on the executor thread soon. Thread-safe.
  void Post(std::function<void()> fn);

  /// Dispatches until Stop(); exceptions from callbacks propagate out of Run.
  void Run();
  /// Dispatches what is ready, waiting at most `timeout` for something to become ready.
  void SpinOnce(std::chrono::nanoseconds timeout);
  /// Makes Run() return after the current callback. Thread-safe, idempotent.
  void Stop();
  bool stopped() const;

  /// Reader callbacks that returned with samples still in their reader: each such callback makes
  /// the next wait return at once (a busy loop while the samples stay). Logged once per reader
  /// after 1000 in a row.
  std::uint64_t unread_wakeups() const { return unread_wakeups_; }

 private:
  struct Timer {
    Clock::time_point next;
    std::chrono::nanoseconds period;
    std::function<void()> fn;
  };

  void RunPosted();
  void RunDueTimers();

  dds_entity_t waitset_;
  dds_entity_t guard_;
  struct Watched {
    std::function<void()> on_data;
    std::string topic;
    std::uint64_t unread_in_a_row = 0;
    bool warned = false;
  };
  std::map<dds_entity_t, Watched> watched_;  // read condition -> callback
  std::uint64_t unread_wakeups_ = 0;
  std::map<TimerId, Timer> timers_;
  TimerId next_timer_ = 1;
  mutable std::mutex mutex_;  // guards posted_ and stopped_
  std::deque<std::function<void()>> posted_;
  bool stopped_ = false;
};

}  // namespace cairn::mesh
