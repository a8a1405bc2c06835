// cairn: the control CLI of the mesh. One verb group per file; this file only wires and reports.
#include <iostream>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "cairn/mesh/participant.hpp"
#include "cairn/mesh/service_host.hpp"
#include "context.hpp"

int main(int argc, char** argv) {
  cairn::mesh::ShutdownSignals signals;  // before any thread
  spdlog::set_level(spdlog::level::warn);
  CLI::App app{"cairn: distributed multi-UGV exploration and mapping over a Cyclone DDS mesh"};
  app.set_version_flag("--version", cairn::mesh::Version());
  app.require_subcommand(1);
  app.fallthrough();
  cairn::cli::Context ctx(signals);
  ctx.AddGlobalOptions(app);
  cairn::cli::AddServicesCommands(app, ctx);
  cairn::cli::AddCallCommand(app, ctx);
  cairn::cli::AddTopicsCommands(app, ctx);
  cairn::cli::AddMissionCommands(app, ctx);
  cairn::cli::AddSimCommands(app, ctx);
  cairn::cli::AddLocalizationCommands(app, ctx);
  cairn::cli::AddBenchCommands(app, ctx);
  cairn::cli::AddPlanCommands(app, ctx);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "cairn: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const cairn::cli::Failure& e) {
    std::cerr << "cairn: " << e.what() << "\n";
    return e.exit_code();
  } catch (const cairn::mesh::MeshError& e) {
    std::cerr << "cairn: mesh: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "cairn: " << e.what() << "\n";
    return 1;
  }
  return signals.received() ? 130 : 0;
}
