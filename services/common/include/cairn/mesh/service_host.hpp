// What every service process is made of: a participant, an executor for its own work, an RPC
// server with its methods, and the discovery announcement. A service main() parses its flags,
// adds its methods, and calls Run().
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <optional>
#include <string>

#include "cairn/mesh/discovery.hpp"
#include "cairn/mesh/executor.hpp"
#include "cairn/mesh/participant.hpp"
#include "cairn/mesh/rpc.hpp"
#include "cairn/mesh/shutdown.hpp"

namespace cairn::mesh {

/// The project version all services announce.
const char* Version();

struct HostOptions {
  /// Handler threads of the RPC server (0: the dispatch thread), unless `serialize_handlers`.
  unsigned workers = 1;
  /// Run RPC handlers on the host's executor, one at a time with everything else the service
  /// does (stateful services: no locks needed).
  bool serialize_handlers = false;
  std::chrono::milliseconds heartbeat{1000};
};

class ServiceHost {
 public:
  ServiceHost(Domain& domain, ServiceIdentity identity, HostOptions options = {});
  ~ServiceHost();

  Participant& participant() { return participant_; }
  Executor& executor() { return executor_; }
  RpcServer& rpc() { return rpc_; }
  const ServiceIdentity& identity() const { return rpc_.identity(); }

  /// Serves and announces until Stop() (or a shutdown signal, when `signals` is given); returns
  /// the process exit code.
  int Run(ShutdownSignals* signals = nullptr);
  /// Thread-safe.
  void Stop() { executor_.Stop(); }

 private:
  Participant participant_;
  Executor executor_;
  RpcServer rpc_;
  std::chrono::milliseconds heartbeat_;
};

/// Logs to stderr as "<time> <level> [<name>] message"; level from $CAIRN_LOG (info by default).
void InitLogging(const std::string& name);

/// The frame of every service main after its flags are parsed: logging, the mesh settings from
/// the environment, the domain, and failures as exit codes (2: bad configuration, 1: runtime).
/// `serve` builds the service on the domain and returns ServiceHost::Run's code.
int ServiceMain(const std::string& log_name, const std::function<int(Domain& domain)>& serve);

/// Thrown by a service's setup for a bad flag or setting: ServiceMain logs it and exits with 2.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace cairn::mesh
