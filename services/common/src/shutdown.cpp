#include "cairn/mesh/shutdown.hpp"

#include <pthread.h>
#include <signal.h>

namespace cairn::mesh {
namespace {

sigset_t ShutdownSet() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR2);  // private: wakes the signal thread for destruction
  return set;
}

}  // namespace

ShutdownSignals::ShutdownSignals() {
  const sigset_t set = ShutdownSet();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this] { Loop(); });
}

ShutdownSignals::~ShutdownSignals() {
  pthread_kill(thread_.native_handle(), SIGUSR2);
  thread_.join();
}

void ShutdownSignals::Loop() {
  const sigset_t set = ShutdownSet();
  for (;;) {
    int sig = 0;
    if (sigwait(&set, &sig) != 0) continue;
    if (sig == SIGUSR2) return;
    received_ = sig;
    std::vector<std::function<void(int)>> handlers;
    {
      std::lock_guard lock(mutex_);
      handlers = handlers_;
    }
    for (auto& h : handlers) h(sig);
  }
}

void ShutdownSignals::OnSignal(std::function<void(int)> fn) {
  {
    std::lock_guard lock(mutex_);
    handlers_.push_back(fn);
  }
  if (const int sig = received_.load()) fn(sig);
}

}  // namespace cairn::mesh
