// cairn-sim: the vehicles, their LiDARs and odometry, on the mission clock.
#include <CLI/CLI.hpp>

#include "cairn/geometry/se3.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/sim/worldgen.hpp"
#include "sim_node.hpp"

namespace {

using cairn::mesh::ConfigError;

std::vector<cairn::sim::Pose2> ParseStarts(const std::string& text) {
  const auto poses = cairn::geometry::ParsePlanarPoses(text);
  if (!poses) throw ConfigError("--starts: " + poses.error());
  std::vector<cairn::sim::Pose2> out;
  for (const Eigen::Vector3d& p : *poses) out.push_back({p.x(), p.y(), p.z()});
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  cairn::mesh::ShutdownSignals signals;
  CLI::App app{"cairn-sim: simulated vehicles with LiDAR and drifting odometry, on the mission clock"};
  cairn::sim::WorldSpec world;
  std::string size = "S";
  std::vector<std::string> robots;
  std::string starts, lidar = "vlp16";
  double scan_hz = 10, drift_scale = 1.0, nav_cell = 0, scale_sigma = -1;
  bool realtime = false, no_noise = false, await_commands = false;
  std::uint64_t seed = 1;
  app.add_option("--world", world.name, "world (cairn sim worlds)")->capture_default_str();
  app.add_option("--size", size, "S, M or L")->capture_default_str();
  app.add_option("--world-seed", world.seed, "world generator seed")->capture_default_str();
  app.add_option("--file", world.file, "kitti: poses file; file: world file");
  app.add_option("--robots", robots, "robot ids (comma separated)")->required()->delimiter(',');
  app.add_option("--starts", starts, "start poses 'x,y,yaw;x,y,yaw;...' (default: the world's deployment area)");
  app.add_option("--seed", seed, "seed of odometry drift and LiDAR noise")->capture_default_str();
  app.add_option("--lidar", lidar, "vlp16, hdl32, hdl64, os0-128, os1-64, os1-128, or rows:fov_up_deg:fov_down_deg[:cols]")->capture_default_str();
  app.add_option("--scan-hz", scan_hz, "scans per second per robot")->capture_default_str()->check(CLI::Range(0.1, 100.0));
  app.add_option("--drift-scale", drift_scale, "odometry drift relative to the default (0 = perfect)")->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--odom-scale-sigma", scale_sigma, "odometry distance scale error, 1 sigma (default: 0.008 x --drift-scale)")
      ->check(CLI::Range(0.0, 0.5));
  app.add_option("--nav-cell", nav_cell, "navigation grid cell [m] (default 0.1, 0.2 for L)")->check(CLI::Range(0.05, 1.0));
  app.add_flag("--no-noise", no_noise, "exact LiDAR ranges");
  app.add_flag("--await-commands", await_commands, "lockstep: step a tick only once every robot's planner marked the last one done (planning robots)");
  app.add_flag("--realtime", realtime, "follow a real-time clock instead of joining the lockstep");
  CLI11_PARSE(app, argc, argv);

  return cairn::mesh::ServiceMain("sim", [&](cairn::mesh::Domain& domain) {
    if (auto ok = cairn::mesh::ValidateRobotIds(robots); !ok) throw ConfigError("--robots: " + ok.error());
    if (size.size() != 1) throw ConfigError("--size '" + size + "': expected S, M or L");
    world.size = size[0];
    auto w = cairn::sim::MakeWorld(world);
    if (!w) throw ConfigError(w.error());
    auto model = cairn::sim::LidarPreset(lidar);
    if (!model) throw ConfigError("--lidar: " + model.error());
    std::vector<cairn::sim::Pose2> poses = starts.empty() ? w->spawns : ParseStarts(starts);
    if (poses.size() < robots.size()) {
      throw ConfigError(std::to_string(robots.size()) + " robots but " + std::to_string(poses.size()) + " start poses");
    }
    std::vector<cairn::sim::SimRobotSpec> specs;
    cairn::sim::DriftParams drift = cairn::sim::DriftParams{}.Scaled(drift_scale);
    if (scale_sigma >= 0) drift.scale_sigma = scale_sigma;  // LiDAR-inertial odometry keeps its scale; its heading drifts
    for (std::size_t i = 0; i < robots.size(); ++i) specs.push_back({robots[i], poses[i], *model, {}, drift});
    cairn::sim::SimConfig config;
    config.seed = seed;
    config.scan_noise = !no_noise;
    config.nav.cell_m = nav_cell > 0 ? nav_cell : (cairn::sim::SizeMetres(world.size) > 250 ? 0.2 : 0.1);
    cairn::sim::Simulator sim(std::move(*w), config, std::move(specs));
    for (std::size_t i = 0; i < sim.robot_count(); ++i) {
      const auto& s = sim.vehicle(i).state();
      if (!sim.nav().Drivable(s.x, s.y)) {
        throw ConfigError(robots[i] + " starts at (" + std::to_string(s.x) + ", " + std::to_string(s.y) +
                          "), which is not drivable");
      }
    }
    cairn::mesh::ServiceHost host(domain, {"sim", "", "", false}, {.serialize_handlers = true});
    cairn::sim::SimNode node(host, sim, {scan_hz, !realtime, await_commands && !realtime});
    return host.Run(&signals);
  });
}
