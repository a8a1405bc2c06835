#include "ring_ground.hpp"

#include <cmath>

#include "cairn/mapper/mapper.hpp"
#include "cairn/registration/cloud.hpp"
#include "cairn/sim/lidar.hpp"
#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/rng.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/worldgen.hpp"
#include "table.hpp"

namespace cairn::evaluation {

Result<RingGroundReport> RunRingGround(const RingGroundOptions& options) {
  if (options.config.max_gap_m <= 0) return Error{"ring ground: max_gap_m must be > 0 (0 lays nothing)"};
  if (options.scans < 1) return Error{"ring ground: scans must be at least 1, got " + std::to_string(options.scans)};
  const auto lidar = sim::LidarPreset("vlp16");
  if (!lidar) return Error{"ring ground: no vlp16 preset"};
  // The sensor and the keyframe cloud as the mapper has them.
  const mapper::MapperConfig mapper_config;
  const Eigen::Isometry3d& T_base_sensor = mapper_config.T_base_sensor;
  RingGroundReport report;
  Table table{{"world", "scans", "laid points", "mean distance from the ground [cm]", "> 5 cm off [%]", "> 10 cm off [%]", "in an obstacle's cell [%]"}, {}};
  for (const std::string& name : options.worlds) {
    auto world = sim::MakeWorld({name, options.size, options.world_seed, ""});
    if (!world) return Error{"ring ground: " + world.error()};
    const sim::Scene scene(*world);
    const sim::NavGrid nav(*world, scene, {});
    RingGroundRow row{name};
    double sum_abs = 0;
    std::size_t off5 = 0, off10 = 0, in_obstacle = 0;
    const std::uint64_t stream = sim::Hash(options.seed, sim::HashName(name));
    for (std::uint64_t draw = 0; row.scans < options.scans && draw < 1000u * static_cast<std::uint64_t>(options.scans); ++draw) {
      const double x = world->min.x() + sim::Uniform01(sim::Hash(stream, draw, 0)) * (world->max.x() - world->min.x());
      const double y = world->min.y() + sim::Uniform01(sim::Hash(stream, draw, 1)) * (world->max.y() - world->min.y());
      if (!nav.Explorable(x, y)) continue;
      ++row.scans;
      // A level sensor at the mapper's mount height over the drivable surface, heading random.
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::AngleAxisd(2 * M_PI * sim::Uniform01(sim::Hash(stream, draw, 2)), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      T.translation() = Eigen::Vector3d(x, y, nav.Ground(x, y) + T_base_sensor.translation().z());
      // As the mapper lays it: from the keyframe's cloud (its finite points in range, at the map
      // cloud's voxel).
      const sim::Scan scan = sim::CastScan(scene, *lidar, T, -1, sim::Hash(stream, draw, 3), true);
      std::vector<Eigen::Vector3f> cloud;
      for (const Eigen::Vector3d& p :
           registration::VoxelDownsample(registration::Sanitize(scan.xyz, mapper_config.min_range_m, mapper_config.max_range_m).points, mapper_config.map_cloud_voxel_m)) {
        cloud.push_back(p.cast<float>());
      }
      for (const Eigen::Vector3f& q : topo::GroundBetweenRings(cloud, T_base_sensor, options.config)) {
        const Eigen::Vector3d p = T * q.cast<double>();
        if (!nav.Inside(p.x(), p.y())) continue;
        ++row.laid;
        const double e = std::abs(p.z() - nav.Ground(p.x(), p.y()));
        sum_abs += e;
        off5 += e > 0.05;
        off10 += e > 0.10;
        in_obstacle += nav.State(p.x(), p.y()) == sim::CellState::kObstacle;
      }
    }
    if (row.laid > 0) {
      const double n = static_cast<double>(row.laid);
      row.mean_abs_m = sum_abs / n;
      row.off_5cm = static_cast<double>(off5) / n;
      row.off_10cm = static_cast<double>(off10) / n;
      row.in_obstacle = static_cast<double>(in_obstacle) / n;
    }
    table.rows.push_back({name + "-" + options.size + " " + std::to_string(options.world_seed), std::to_string(row.scans), std::to_string(row.laid),
                          F(100 * row.mean_abs_m), F(100 * row.off_5cm), F(100 * row.off_10cm), F(100 * row.in_obstacle, 3)});
    report.rows.push_back(row);
  }
  report.markdown = table.Markdown();
  return report;
}

}  // namespace cairn::evaluation
