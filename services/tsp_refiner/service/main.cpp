// cairn-tsp-refiner: stateless loop-aware local planning (tsp_refiner.Refine, Eq. 21-22).
// Every request carries its whole problem; instances can be restarted or replicated freely.
#include <CLI/CLI.hpp>

#include <atomic>

#include "cairn/mesh/names.hpp"
#include "cairn/mesh/service_host.hpp"
#include "convert.hpp"

int main(int argc, char** argv) {
  cairn::mesh::ShutdownSignals signals;
  CLI::App app{"cairn-tsp-refiner: TSP over V_info, FCL-checked, OMPL-smoothed local paths"};
  std::string robot;
  unsigned workers = 1;
  app.add_option("--robot", robot, "robot this instance belongs to (empty: mission-wide)");
  app.add_option("--workers", workers, "handler threads")->capture_default_str()->check(CLI::Range(1u, 64u));
  CLI11_PARSE(app, argc, argv);
  const std::string name = "tsp_refiner";
  return cairn::mesh::ServiceMain(robot.empty() ? name : robot + "/" + name, [&](cairn::mesh::Domain& domain) {
    if (!robot.empty()) {
      if (auto ok = cairn::mesh::ValidateRobotId(robot); !ok) throw cairn::mesh::ConfigError("--robot: " + ok.error());
    }
    cairn::mesh::ServiceHost host(domain, {name, robot, "", true}, {.workers = workers});
    std::atomic<std::uint64_t> solved{0}, refused{0};
    host.rpc().Add<cairn_planning_RefineRequest, cairn_planning_RefineReply>(
        "Refine", [&](const cairn_planning_RefineRequest& q, cairn_planning_RefineReply& r) {
          auto call = cairn::refiner_service::FromRequest(q);
          if (!call) {
            ++refused;
            return cairn::mesh::Status::InvalidArgument(call.error());
          }
          auto result = cairn::refiner::Refine(call->problem, call->options);
          if (!result) {
            ++refused;
            return cairn::mesh::Status::InvalidArgument(result.error());
          }
          cairn::refiner_service::ToReply(*result, r);
          ++solved;
          return cairn::mesh::Status::Ok();
        });
    host.rpc().SetCounterSource([&] {
      return std::vector<std::pair<std::string, double>>{{"refine.solved", static_cast<double>(solved.load())},
                                                         {"refine.refused", static_cast<double>(refused.load())}};
    });
    return host.Run(&signals);
  });
}
