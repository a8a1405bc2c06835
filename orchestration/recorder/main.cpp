// cairn-recorder: collects a mission's results and writes them on Finalize.
#include <CLI/CLI.hpp>

#include "cairn/mesh/names.hpp"
#include "recorder/recorder_node.hpp"

int main(int argc, char** argv) {
  cairn::mesh::ShutdownSignals signals;
  CLI::App app{"cairn-recorder: writes metrics.json, TUM trajectories and plots of a mission"};
  cairn::recorder::RecorderOptions opt;
  app.add_option("--robots", opt.robots, "robot ids (comma separated)")->required()->delimiter(',');
  app.add_option("--out", opt.out_dir, "results directory")->required();
  app.add_option("--sample-s", opt.sample_s, "traffic sampling period [s sim time]")->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  app.add_option("--coverage-goal", opt.coverage_goal, "exploration time: when the explored share first reaches this")->capture_default_str()
      ->check(CLI::Range(0.01, 1.0));
  CLI11_PARSE(app, argc, argv);

  return cairn::mesh::ServiceMain("recorder", [&](cairn::mesh::Domain& domain) {
    if (auto ok = cairn::mesh::ValidateRobotIds(opt.robots); !ok) throw cairn::mesh::ConfigError("--robots: " + ok.error());
    cairn::mesh::ServiceHost host(domain, {"recorder", "", "", false}, {.serialize_handlers = true});
    cairn::recorder::RecorderNode node(host, opt);
    return host.Run(&signals);
  });
}
