// cairn-recorder: collects a mission's results and writes them on Finalize.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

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
  CLI11_PARSE(app, argc, argv);

  cairn::mesh::InitLogging("recorder");
  for (const auto& r : opt.robots) {
    if (auto ok = cairn::mesh::ValidateRobotId(r); !ok) {
      spdlog::error("--robots: {}", ok.error());
      return 2;
    }
  }
  auto config = cairn::mesh::MeshConfig::FromEnvironment();
  if (!config) {
    spdlog::error("{}", config.error());
    return 2;
  }
  try {
    cairn::mesh::Domain domain(*config);
    cairn::mesh::ServiceHost host(domain, {"recorder", "", "", false}, {.serialize_handlers = true});
    cairn::recorder::RecorderNode node(host, opt);
    return host.Run(&signals);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
