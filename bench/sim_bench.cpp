// cairn-bench-sim: simulator speed. (1) LiDAR rays per second on one core in urban-M (VLP-16
// scans from drivable poses across the world); (2) the whole simulation of 6 robots with 16-beam
// LiDARs at 10 Hz driving around, as a multiple of real time, on all cores, no consumers.
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <fstream>

#include "cairn/sim/rng.hpp"
#include "cairn/sim/simulator.hpp"
#include "cairn/sim/worldgen.hpp"

namespace {

using Steady = std::chrono::steady_clock;
using namespace cairn::sim;

double Seconds(Steady::time_point t0) { return std::chrono::duration<double>(Steady::now() - t0).count(); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cairn-bench-sim: LiDAR rays per second per core, and simulation speed vs real time"};
  std::string world_name = "urban";
  std::string size = "M";
  int robots = 6;
  double sim_seconds = 60;
  std::string json_path;
  app.add_option("--world", world_name, "world")->capture_default_str();
  app.add_option("--size", size, "S, M or L")->capture_default_str();
  app.add_option("--robots", robots, "robots in the whole-simulation case")->capture_default_str()->check(CLI::Range(1, 30));
  app.add_option("--sim-seconds", sim_seconds, "sim time of the whole-simulation case")->capture_default_str();
  app.add_option("--json", json_path, "also write the figures as JSON");
  CLI11_PARSE(app, argc, argv);

  auto world = MakeWorld({world_name, size.empty() ? 'M' : size[0], 1, ""});
  if (!world) {
    std::fprintf(stderr, "cairn-bench-sim: %s\n", world.error().c_str());
    return 2;
  }
  const auto lidar = *LidarPreset("vlp16");
  SimConfig config;
  config.nav.cell_m = size == "L" ? 0.2 : 0.1;

  // (1) rays per second per core.
  double rays_per_s = 0;
  std::size_t returns = 0;
  {
    tbb::global_control one_core(tbb::global_control::max_allowed_parallelism, 1);
    Scene scene(*world);
    const auto t_nav = Steady::now();
    NavGrid nav(*world, scene, config.nav);
    const double nav_s = Seconds(t_nav);
    std::vector<Eigen::Isometry3d> poses;
    Stream rng(7, 1);
    while (poses.size() < 200) {
      const double x = rng.Uniform(world->min.x(), world->max.x()), y = rng.Uniform(world->min.y(), world->max.y());
      if (!nav.Explorable(x, y)) continue;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::AngleAxisd(rng.Uniform(-3.14, 3.14), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      T.translation() = Eigen::Vector3d(x, y, nav.Ground(x, y) + 0.75);
      poses.push_back(T);
    }
    const BeamTable beams = MakeBeamTable(lidar);
    for (int i = 0; i < 20; ++i) returns += CastScan(scene, lidar, beams, poses[i], -1, i).returns();  // warm-up
    returns = 0;
    const auto t0 = Steady::now();
    std::size_t rays = 0;
    int rounds = 0;
    while (Seconds(t0) < 3.0) {
      for (std::size_t i = 0; i < poses.size(); ++i) {
        returns += CastScan(scene, lidar, beams, poses[i], -1, i).returns();
        rays += static_cast<std::size_t>(lidar.rows()) * lidar.columns;
      }
      ++rounds;
    }
    rays_per_s = static_cast<double>(rays) / Seconds(t0);
    std::printf("%s-%s: %zu triangles; navigation grid %.2f s on one core\n", world_name.c_str(), size.c_str(),
                scene.triangle_count(), nav_s);
    std::printf("LiDAR (VLP-16, 16 x 1800), one core: %.2f M rays/s (%.0f scans/s, %.0f%% returns)   goal >= 10 M rays/s\n",
                rays_per_s / 1e6, rays_per_s / (lidar.rows() * lidar.columns),
                100.0 * static_cast<double>(returns) / static_cast<double>(rays));
  }

  // (2) the whole simulation: 6 robots driving loops, a scan each per 0.1 s tick.
  double realtime_factor = 0;
  {
    std::vector<SimRobotSpec> specs;
    for (int i = 0; i < robots; ++i) specs.push_back({"r" + std::to_string(i + 1), world->spawns[i % world->spawns.size()], lidar, {}, {}});
    const auto t_build = Steady::now();
    Simulator sim(*world, config, specs);
    const double build_s = Seconds(t_build);
    // Each robot drives to random explorable goals (straight lines; blocked ones get a new goal).
    Stream rng(11, 2);
    auto new_goal = [&](std::size_t i) {
      for (int tries = 0; tries < 1000; ++tries) {
        const auto& s = sim.vehicle(i).state();
        const double x = s.x + rng.Uniform(-25, 25), y = s.y + rng.Uniform(-25, 25);
        if (sim.nav().Explorable(x, y)) {
          sim.SetPath(i, {{s.x, s.y}, {x, y}}, static_cast<std::uint64_t>(tries + 1));
          return;
        }
      }
    };
    for (int i = 0; i < robots; ++i) new_goal(static_cast<std::size_t>(i));
    const double dt = 0.1;
    const int ticks = static_cast<int>(sim_seconds / dt);
    const auto t0 = Steady::now();
    for (int k = 0; k < ticks; ++k) {
      sim.Step(dt);
      for (int i = 0; i < robots; ++i) {
        const auto mode = sim.vehicle(static_cast<std::size_t>(i)).state().mode;
        if (mode == DriveMode::kArrived || mode == DriveMode::kBlocked) new_goal(static_cast<std::size_t>(i));
        (void)sim.TakeScan(static_cast<std::size_t>(i));
      }
    }
    const double wall = Seconds(t0);
    realtime_factor = sim_seconds / wall;
    double driven = 0;
    for (int i = 0; i < robots; ++i) driven += sim.vehicle(static_cast<std::size_t>(i)).state().odometer_m;
    std::printf("simulation: %d robots, VLP-16 at 10 Hz, %.0f s sim in %.2f s wall on %d cores: %.1fx real time "
                "(set-up %.2f s, %.0f m driven, coverage %.0f%%)   goal >= 10x\n",
                robots, sim_seconds, wall, static_cast<int>(std::thread::hardware_concurrency()), realtime_factor, build_s,
                driven, 100 * sim.Coverage());
  }
  if (!json_path.empty()) {
    std::ofstream(json_path) << nlohmann::json{{"rays_per_s_one_core", rays_per_s}, {"realtime_factor", realtime_factor},
                                               {"robots", robots}}
                                    .dump(2)
                             << "\n";
  }
  return 0;
}
