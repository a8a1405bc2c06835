// What every service process is made of: a participant, an executor for its own work, an RPC
// server with its methods, and the discovery announcement. A service main() parses its flags,
// adds its methods, and calls Run().
#pragma once

#include <memory>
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

class ServiceHost {
 public:
  ServiceHost(Domain& domain, ServiceIdentity identity, RpcServer::Options rpc = {},
              std::chrono::milliseconds heartbeat = std::chrono::milliseconds(1000));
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

}  // namespace cairn::mesh
