// What every `cairn` verb shares: the mesh connection (made on first use), output helpers, and
// the one way a verb fails (Failure -> "cairn: <reason>" on stderr and a non-zero exit code).
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cairn/mesh/discovery.hpp"
#include "cairn/mesh/participant.hpp"
#include "cairn/mesh/shutdown.hpp"

namespace cairn::cli {

/// A verb failed; `exit_code` 1 = runtime failure, 2 = bad usage or input.
class Failure : public std::runtime_error {
 public:
  explicit Failure(const std::string& message, int exit_code = 1) : std::runtime_error(message), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

class Context {
 public:
  explicit Context(mesh::ShutdownSignals& signals) : signals_(signals) {}

  /// Global flags (before the verb).
  void AddGlobalOptions(CLI::App& app);

  /// The CLI's participant, created on first use with the environment's mesh settings.
  mesh::Participant& participant();
  mesh::Domain& domain();
  const mesh::MeshConfig& config();

  /// The live instance a user means by `name`: an exact instance ("r1/allocator"), or a service
  /// name when one instance has it (or several stateless ones: any will do).
  mesh::ServiceRecord Resolve(const std::string& name, std::chrono::milliseconds wait);

  /// True once Ctrl-C (or SIGTERM) arrived.
  bool interrupted() const { return signals_.received() != 0; }
  mesh::ShutdownSignals& signals() { return signals_; }

 private:
  mesh::ShutdownSignals& signals_;
  std::optional<std::string> tag_;
  std::optional<mesh::MeshConfig> config_;
  std::unique_ptr<mesh::Domain> domain_;
  std::unique_ptr<mesh::Participant> participant_;
};

/// A --lidar value: a preset or a rows:fov_up_deg:fov_down_deg[:cols] spec (sim::LidarPreset).
CLI::Validator LidarCheck();

/// JSON text for people and programs; invalid UTF-8 from the wire becomes U+FFFD instead of an error.
std::string Dump(const nlohmann::json& j, int indent = 2);

/// Prints rows as aligned columns; the first row is the header.
void PrintTable(const std::vector<std::vector<std::string>>& rows);
/// `v` with `digits` decimals.
std::string Fixed(double v, int digits = 2);
/// The folder of this executable (the service binaries sit beside it).
std::string BinDir();

void AddServicesCommands(CLI::App& app, Context& ctx);
void AddCallCommand(CLI::App& app, Context& ctx);
void AddTopicsCommands(CLI::App& app, Context& ctx);
void AddMissionCommands(CLI::App& app, Context& ctx);
void AddSimCommands(CLI::App& app, Context& ctx);
void AddLocalizationCommands(CLI::App& app, Context& ctx);
void AddBenchCommands(CLI::App& app, Context& ctx);
/// cairn bench faults (faults_cmd.cpp), under `bench`.
void AddBenchFaults(CLI::App& bench, Context& ctx);
void AddPlanCommands(CLI::App& app, Context& ctx);

}  // namespace cairn::cli
