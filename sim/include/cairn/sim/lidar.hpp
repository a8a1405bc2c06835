// Spinning LiDAR models and organized scans: a range image of rows (elevation, row 0 the highest
// beam) by columns (azimuth), so that range images are exact, not re-projected.
//
// Column c looks along azimuth pi - 2 pi (c + 0.5) / W in the sensor frame (x forward, y left,
// z up): the sweep runs clockwise seen from above, column 0 looks backwards, column W/2 forward.
// Scans are delivered motion-compensated to the pose of their time stamp, as a LiDAR-inertial
// front end would give them; each column carries its time offset within the sweep.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/sim/scene.hpp"

namespace cairn::sim {

struct LidarModel {
  std::string name;
  std::vector<double> elevation_deg;  ///< per row, row 0 the highest
  int columns = 1800;
  double rate_hz = 10;
  double min_range_m = 0.4;
  double max_range_m = 100;
  double range_noise_m = 0.02;  ///< Gaussian range noise (1 sigma)
  double dropout = 0.005;       ///< probability that a beam that hit returns nothing

  int rows() const { return static_cast<int>(elevation_deg.size()); }
  double Azimuth(int column) const;
};

/// "vlp16" (16 beams, +-15 deg, 1800 columns, 10 Hz, like VLP-16 / Helios-16), "hdl32" (32 beams,
/// +10.67 / -30.67 deg, 1800 columns), "hdl64" (64 beams, +2 / -24.8 deg, 900 columns), "os0-128"
/// (128 beams, +-45 deg, 1024 columns), "os1-64" and "os1-128" (64 / 128 beams, +-22.5 deg, 1024
/// columns), or any spinning LiDAR as "rows:fov_up_deg:fov_down_deg[:cols]" (beams evenly spaced,
/// 1800 columns by default). Beams are taken as evenly spaced in elevation; a real sensor's own
/// table differs by fractions of a degree, which a projection by the points' elevation absorbs.
Result<LidarModel> LidarPreset(const std::string& name);
std::vector<std::string> LidarPresetNames();

struct Scan {
  int rows = 0, cols = 0;
  std::vector<float> range;           ///< rows * cols, row-major; 0 where nothing returned
  std::vector<Eigen::Vector3f> xyz;   ///< sensor frame; NaN where nothing returned
  std::vector<float> intensity;       ///< [0, 1]
  std::vector<float> column_time;     ///< per column, time within the sweep [s]
  std::vector<std::int8_t> robot;     ///< per point: robot body hit, -1 otherwise

  std::size_t Index(int row, int col) const { return static_cast<std::size_t>(row) * cols + col; }
  std::size_t returns() const;
};

/// Unit beam directions in the sensor frame, row-major like the scan; computed once per model.
struct BeamTable {
  int rows = 0, cols = 0;
  std::vector<Eigen::Vector3f> dir;
};
BeamTable MakeBeamTable(const LidarModel& model);

/// Casts one scan from `T_world_sensor`; `robot` is the scanning robot (its body is not seen) and
/// `noise_key` makes the noise of this scan (same key, same scan). The range noise is the sum of
/// four uniforms scaled to the configured sigma: Gaussian to the eye, bounded at 3.5 sigma, and
/// without a logarithm per ray.
Scan CastScan(const Scene& scene, const LidarModel& model, const BeamTable& beams, const Eigen::Isometry3d& T_world_sensor,
              int robot, std::uint64_t noise_key, bool noise = true);
Scan CastScan(const Scene& scene, const LidarModel& model, const Eigen::Isometry3d& T_world_sensor, int robot,
              std::uint64_t noise_key, bool noise = true);

}  // namespace cairn::sim
