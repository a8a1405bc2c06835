// Child processes for service-level tests: spawned with the test's run tag, killed and reaped by
// the guard, so a failing test leaves nothing behind.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace cairn::testing {

/// $CAIRN_BIN_DIR/<name>, where CTest puts the project's binaries.
std::string BinaryPath(const std::string& name);

class ChildProcess {
 public:
  /// Starts `argv` with CAIRN_RUN_TAG set to the test's tag; stdout/stderr go to `log_path`
  /// (or are inherited when empty).
  explicit ChildProcess(std::vector<std::string> argv, const std::string& log_path = "",
                        const std::string& err_path = "");
  ~ChildProcess();  ///< SIGKILL + reap if still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  void Signal(int sig);
  /// Waits for exit; the exit status (as waitpid) or -1 on timeout.
  int Wait(std::chrono::milliseconds timeout);
  bool Running();

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

/// True if a process with this pid exists (zombies count as gone).
bool ProcessAlive(pid_t pid);

struct CommandResult {
  int exit_code = -1;  ///< -1: did not finish in time
  std::string out;
  std::string err;
};

/// Runs `argv` to completion (with the test's run tag) and captures its output.
CommandResult RunCommand(std::vector<std::string> argv, std::chrono::milliseconds timeout = std::chrono::seconds(60));

}  // namespace cairn::testing
