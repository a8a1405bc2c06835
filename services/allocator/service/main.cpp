// cairn-allocator: stateless global task allocation (allocator.Allocate, the paper's Eq. 8-14).
// Every request carries its whole problem; instances can be restarted or replicated freely.
#include <CLI/CLI.hpp>

#include <atomic>

#include "cairn/mesh/names.hpp"
#include "cairn/mesh/service_host.hpp"
#include "convert.hpp"

int main(int argc, char** argv) {
  cairn::mesh::ShutdownSignals signals;
  CLI::App app{"cairn-allocator: MDVRP / mTSP task allocation"};
  std::string robot;
  unsigned workers = 1;
  app.add_option("--robot", robot, "robot this instance belongs to (empty: mission-wide)");
  app.add_option("--workers", workers, "handler threads")->capture_default_str()->check(CLI::Range(1u, 64u));
  CLI11_PARSE(app, argc, argv);
  const std::string name = "allocator";
  return cairn::mesh::ServiceMain(robot.empty() ? name : robot + "/" + name, [&](cairn::mesh::Domain& domain) {
    if (!robot.empty()) {
      if (auto ok = cairn::mesh::ValidateRobotId(robot); !ok) throw cairn::mesh::ConfigError("--robot: " + ok.error());
    }
    cairn::mesh::ServiceHost host(domain, {name, robot, "", true}, {.workers = workers});
    std::atomic<std::uint64_t> solved{0}, refused{0};
    host.rpc().Add<cairn_planning_AllocateRequest, cairn_planning_AllocateReply>(
        "Allocate", [&](const cairn_planning_AllocateRequest& q, cairn_planning_AllocateReply& r) {
          auto call = cairn::allocator::FromRequest(q);
          if (!call) {
            ++refused;
            return cairn::mesh::Status::InvalidArgument(call.error());
          }
          auto solution = cairn::mdvrp::Solve(call->problem, call->options);
          if (!solution) {
            ++refused;
            return cairn::mesh::Status::InvalidArgument(solution.error());
          }
          cairn::allocator::ToReply(*call, *solution, r);
          ++solved;
          return cairn::mesh::Status::Ok();
        });
    host.rpc().SetCounterSource([&] {
      return std::vector<std::pair<std::string, double>>{{"allocate.solved", static_cast<double>(solved.load())},
                                                         {"allocate.refused", static_cast<double>(refused.load())}};
    });
    return host.Run(&signals);
  });
}
