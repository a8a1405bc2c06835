// Clean shutdown on SIGINT / SIGTERM: construct first in main, before any thread exists, so every
// thread inherits the blocked signals and only this object's thread receives them.
#pragma once

#include <atomic>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace cairn::mesh {

class ShutdownSignals {
 public:
  ShutdownSignals();
  ~ShutdownSignals();
  ShutdownSignals(const ShutdownSignals&) = delete;
  ShutdownSignals& operator=(const ShutdownSignals&) = delete;

  /// Called (on the signal thread) when SIGINT or SIGTERM arrives; at once if one already did.
  void OnSignal(std::function<void(int signal)> fn);
  /// The signal received, or 0.
  int received() const { return received_.load(); }

 private:
  void Loop();
  std::atomic<int> received_{0};
  std::mutex mutex_;
  std::vector<std::function<void(int)>> handlers_;
  std::thread thread_;
};

}  // namespace cairn::mesh
