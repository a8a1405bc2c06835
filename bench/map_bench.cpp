// cairn-bench-map: the robot's map work per keyframe, stage by stage, on scans of urban-M (world
// seed 101, VLP-16, the mapper's 0.1 m map cloud), a keyframe a metre along the first spawn's
// heading wherever the simulated vehicle could stand:
//   Integrate      one keyframe's rays into a map that holds the keyframes before it
//   Reintegrate    a keyframe's rays removed and placed again 3 cm off (a pose-graph correction)
//   Traversability the 45 m box the mapper labels around the robot
// Google Benchmark: `cairn-bench-map --benchmark_filter=Integrate` and the library's other flags.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "cairn/registration/cloud.hpp"
#include "cairn/sim/lidar.hpp"
#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/worldgen.hpp"
#include "cairn/topo/traversability.hpp"
#include "cairn/topo/voxel_map.hpp"

namespace {

using namespace cairn;

struct Drive {
  std::vector<Eigen::Isometry3d> poses;  ///< sensor in the world
  std::vector<std::vector<Eigen::Vector3f>> clouds;
};

std::vector<Eigen::Vector3f> AsFloat(const registration::Points& points) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points.size());
  for (const Eigen::Vector3d& p : points) out.push_back(p.cast<float>());
  return out;
}

const Drive& UrbanDrive() {
  static const Drive drive = [] {
    const auto world = sim::MakeWorld({"urban", 'M', 101, ""});
    if (!world) {
      std::fprintf(stderr, "cairn-bench-map: %s\n", world.error().c_str());
      std::exit(1);
    }
    const sim::Scene scene(*world);
    const sim::NavGrid nav(*world, scene, {});
    const sim::LidarModel lidar = *sim::LidarPreset("vlp16");
    const sim::Pose2 s = world->spawns.front();
    Drive d;
    for (int i = 0; d.poses.size() < 40 && i < 200; ++i) {
      const double x = s.x + i * std::cos(s.yaw), y = s.y + i * std::sin(s.yaw);
      if (!nav.Drivable(x, y)) continue;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(x, y, 0.75);
      T.linear() = Eigen::AngleAxisd(s.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const sim::Scan scan = sim::CastScan(scene, lidar, T, -1, static_cast<std::uint64_t>(i), true);
      registration::Points points;
      for (const Eigen::Vector3f& p : scan.xyz) {
        if (p.allFinite()) points.push_back(p.cast<double>());
      }
      d.poses.push_back(T);
      d.clouds.push_back(AsFloat(registration::VoxelDownsample(points, 0.1)));
    }
    return d;
  }();
  return drive;
}

// A map of the drive's keyframes but the last.
topo::VoxelMap MapBefore(const Drive& d) {
  topo::VoxelMap map;
  for (std::size_t i = 0; i + 1 < d.poses.size(); ++i) map.Integrate(d.clouds[i], d.poses[i]);
  return map;
}

void BM_Integrate(benchmark::State& state) {
  const Drive& d = UrbanDrive();
  topo::VoxelMap map = MapBefore(d);
  std::size_t rays = 0;
  for (auto _ : state) {
    rays += map.Integrate(d.clouds.back(), d.poses.back(), +1).rays;
    state.PauseTiming();
    map.Integrate(d.clouds.back(), d.poses.back(), -1);
    state.ResumeTiming();
  }
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
  state.counters["points"] = static_cast<double>(d.clouds.back().size());
}
BENCHMARK(BM_Integrate)->Unit(benchmark::kMillisecond);

void BM_Reintegrate(benchmark::State& state) {
  const Drive& d = UrbanDrive();
  topo::VoxelMap map = MapBefore(d);
  map.Integrate(d.clouds.back(), d.poses.back());
  Eigen::Isometry3d moved = d.poses.back();
  moved.translation() += Eigen::Vector3d(0.03, 0.0, 0.0);
  bool there = false;
  for (auto _ : state) {
    map.Integrate(d.clouds.back(), there ? moved : d.poses.back(), -1);
    map.Integrate(d.clouds.back(), there ? d.poses.back() : moved, +1);
    there = !there;
  }
}
BENCHMARK(BM_Reintegrate)->Unit(benchmark::kMillisecond);

void BM_Traversability(benchmark::State& state) {
  const Drive& d = UrbanDrive();
  topo::VoxelMap map = MapBefore(d);
  const Eigen::Vector2d c = d.poses[d.poses.size() / 2].translation().head<2>();
  const Eigen::Vector2d half = Eigen::Vector2d::Constant(22.5);
  for (auto _ : state) benchmark::DoNotOptimize(topo::ComputeTraversability(map, c - half, c + half, 0.0, {}, {c}));
}
BENCHMARK(BM_Traversability)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
