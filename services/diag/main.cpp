// cairn-diag: a stateless echo service for measuring and testing the mesh (RPC latency and
// throughput, deadlines, failures, supervision), on the bench and on real robots alike.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "cairn/diag.reflect.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/mesh/service_host.hpp"

namespace {

using cairn::mesh::Status;

constexpr std::uint32_t kMaxSleepMs = 60000;

}  // namespace

int main(int argc, char** argv) {
  cairn::mesh::ShutdownSignals signals;
  CLI::App app{"cairn-diag: stateless echo service for mesh diagnostics"};
  std::string robot;
  std::string name = "diag";
  unsigned workers = 1;
  int heartbeat_ms = 1000;
  app.add_option("--robot", robot, "robot this instance belongs to (empty: mission-wide)");
  app.add_option("--name", name, "service name")->capture_default_str();
  app.add_option("--workers", workers, "handler threads; 0 answers on the dispatch thread")
      ->capture_default_str()
      ->check(CLI::Range(0u, 64u));
  app.add_option("--heartbeat-ms", heartbeat_ms, "discovery announcement period [ms]")
      ->capture_default_str()
      ->check(CLI::Range(50, 60000));
  CLI11_PARSE(app, argc, argv);

  return cairn::mesh::ServiceMain(robot.empty() ? name : robot + "/" + name, [&](cairn::mesh::Domain& domain) {
    if (!robot.empty()) {
      if (auto ok = cairn::mesh::ValidateRobotId(robot); !ok) throw cairn::mesh::ConfigError("--robot: " + ok.error());
    }
    if (auto ok = cairn::mesh::ValidateServiceName(name); !ok) throw cairn::mesh::ConfigError("--name: " + ok.error());
    cairn::mesh::ServiceHost host(domain, {name, robot, "", true},
                                  {.workers = workers, .heartbeat = std::chrono::milliseconds(heartbeat_ms)});
    std::atomic<std::uint64_t> served{0};
    host.rpc().Add<cairn_diag_EchoRequest, cairn_diag_EchoReply>(
        "Echo", [&](const cairn_diag_EchoRequest& q, cairn_diag_EchoReply& r) {
          if (q.sleep_ms > kMaxSleepMs) {
            return Status::InvalidArgument("sleep_ms: " + std::to_string(q.sleep_ms) + " exceeds " +
                                           std::to_string(kMaxSleepMs));
          }
          if (q.sleep_ms) std::this_thread::sleep_for(std::chrono::milliseconds(q.sleep_ms));
          if (q.fail_with != cairn_rpc_OK) {
            return Status{static_cast<cairn::mesh::StatusCode>(q.fail_with), "failed as asked"};
          }
          r.pid = static_cast<std::int32_t>(getpid());
          r.served = ++served;
          cairn::wire::Assign(r.payload, std::span<const std::uint8_t>(q.payload._buffer, q.payload._length));
          return Status::Ok();
        });
    host.rpc().SetCounterSource([&] {
      return std::vector<std::pair<std::string, double>>{{"echo.served", static_cast<double>(served.load())}};
    });
    return host.Run(&signals);
  });
}
