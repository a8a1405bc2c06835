// cairn-loop-selector: stateless cross-robot loop-closure selection (loop_selector.SelectLoops, Eq. 15-20, Algorithm 2).
// Every request carries its whole problem; instances can be restarted or replicated freely.
#include <CLI/CLI.hpp>

#include <atomic>

#include "cairn/mesh/names.hpp"
#include "cairn/mesh/service_host.hpp"
#include "convert.hpp"

int main(int argc, char** argv) {
  cairn::mesh::ShutdownSignals signals;
  CLI::App app{"cairn-loop-selector: uncertainty-driven loop-closure selection"};
  std::string robot;
  unsigned workers = 1;
  app.add_option("--robot", robot, "robot this instance belongs to (empty: mission-wide)");
  app.add_option("--workers", workers, "handler threads")->capture_default_str()->check(CLI::Range(1u, 64u));
  CLI11_PARSE(app, argc, argv);
  const std::string name = "loop_selector";
  return cairn::mesh::ServiceMain(robot.empty() ? name : robot + "/" + name, [&](cairn::mesh::Domain& domain) {
    if (!robot.empty()) {
      if (auto ok = cairn::mesh::ValidateRobotId(robot); !ok) throw cairn::mesh::ConfigError("--robot: " + ok.error());
    }
    cairn::mesh::ServiceHost host(domain, {name, robot, "", true}, {.workers = workers});
    std::atomic<std::uint64_t> solved{0}, refused{0};
    host.rpc().Add<cairn_planning_SelectLoopsRequest, cairn_planning_SelectLoopsReply>(
        "SelectLoops", [&](const cairn_planning_SelectLoopsRequest& q, cairn_planning_SelectLoopsReply& r) {
          auto call = cairn::loop_selector_service::FromRequest(q);
          if (!call) {
            ++refused;
            return cairn::mesh::Status::InvalidArgument(call.error());
          }
          if (auto ok = cairn::loop_selector_service::Serve(*call, r); !ok) {
            ++refused;
            return cairn::mesh::Status::InvalidArgument(ok.error());
          }
          ++solved;
          return cairn::mesh::Status::Ok();
        });
    host.rpc().SetCounterSource([&] {
      return std::vector<std::pair<std::string, double>>{{"select.solved", static_cast<double>(solved.load())},
                                                         {"select.refused", static_cast<double>(refused.load())}};
    });
    return host.Run(&signals);
  });
}
