// The main() of a stateless one-method service (the planning services): flags --robot and
// --workers, the host, the method, and counters "<method>.answered" / "<method>.refused".
// `handle` converts the request, makes the core call, fills the reply and returns the status.
#pragma once

#include <CLI/CLI.hpp>

#include <atomic>
#include <functional>
#include <string>

#include "cairn/mesh/names.hpp"
#include "cairn/mesh/service_host.hpp"

namespace cairn::mesh {

template <class Request, class Reply>
int StatelessServiceMain(int argc, char** argv, const std::string& name, const std::string& summary, const std::string& method,
                         const std::function<Status(const Request&, Reply&)>& handle) {
  ShutdownSignals signals;
  CLI::App app{"cairn service " + name + ": " + summary};
  std::string robot;
  unsigned workers = 1;
  app.add_option("--robot", robot, "robot this instance belongs to (empty: mission-wide)");
  app.add_option("--workers", workers, "handler threads")->capture_default_str()->check(CLI::Range(1u, 64u));
  CLI11_PARSE(app, argc, argv);
  return ServiceMain(robot.empty() ? name : robot + "/" + name, [&](Domain& domain) {
    if (!robot.empty()) {
      if (auto ok = ValidateRobotId(robot); !ok) throw ConfigError("--robot: " + ok.error());
    }
    ServiceHost host(domain, {name, robot, "", true}, {.workers = workers});
    std::atomic<std::uint64_t> answered{0}, refused{0};
    host.rpc().template Add<Request, Reply>(method, [&](const Request& q, Reply& r) {
      Status s = handle(q, r);
      ++(s.ok() ? answered : refused);
      return s;
    });
    host.rpc().SetCounterSource([&] {
      return std::vector<std::pair<std::string, double>>{{method + ".answered", static_cast<double>(answered.load())},
                                                         {method + ".refused", static_cast<double>(refused.load())}};
    });
    return host.Run(&signals);
  });
}

}  // namespace cairn::mesh
