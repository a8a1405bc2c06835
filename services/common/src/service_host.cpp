#include "cairn/mesh/service_host.hpp"

#include <cstdlib>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#ifndef CAIRN_VERSION
#define CAIRN_VERSION "0.0.0"
#endif

namespace cairn::mesh {

const char* Version() { return CAIRN_VERSION; }

namespace {
ServiceIdentity WithVersion(ServiceIdentity identity) {
  if (identity.version.empty()) identity.version = Version();
  return identity;
}
}  // namespace

ServiceHost::ServiceHost(Domain& domain, ServiceIdentity identity, HostOptions options)
    : participant_(domain, identity.instance()),
      executor_(participant_),
      rpc_(participant_, WithVersion(std::move(identity)),
           RpcServer::Options{options.workers, options.serialize_handlers ? &executor_ : nullptr}),
      heartbeat_(options.heartbeat) {}

ServiceHost::~ServiceHost() { rpc_.Stop(); }

int ServiceHost::Run(ShutdownSignals* signals) {
  rpc_.Start();
  if (signals) {
    signals->OnSignal([this](int sig) {
      spdlog::info("signal {} received: stopping", sig);
      Stop();
    });
  }
  {
    Announcer announcer(participant_, rpc_.identity(), rpc_.Methods(), heartbeat_);
    spdlog::info("{} serving ({} methods)", rpc_.identity().instance(), rpc_.Methods().size());
    executor_.Run();
    rpc_.SetState("stopping");
  }
  rpc_.Stop();
  spdlog::info("{} stopped", rpc_.identity().instance());
  return 0;
}

int ServiceMain(const std::string& log_name, const std::function<int(Domain&)>& serve) {
  InitLogging(log_name);
  auto config = MeshConfig::FromEnvironment();
  if (!config) {
    spdlog::error("{}", config.error());
    return 2;
  }
  try {
    Domain domain(*config);
    return serve(domain);
  } catch (const ConfigError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

void InitLogging(const std::string& name) {
  auto logger = spdlog::stderr_logger_mt(name);
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ [%n] %v");
  const char* level = std::getenv("CAIRN_LOG");
  logger->set_level(level ? spdlog::level::from_str(level) : spdlog::level::info);
  spdlog::set_default_logger(logger);
}

}  // namespace cairn::mesh
