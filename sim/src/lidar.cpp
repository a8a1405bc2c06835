#include "cairn/sim/lidar.hpp"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "cairn/sim/rng.hpp"

namespace cairn::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<double> Linear(double top, double bottom, int n) {
  std::vector<double> e(n);
  for (int i = 0; i < n; ++i) e[i] = top + (bottom - top) * i / (n - 1);
  return e;
}

}  // namespace

double LidarModel::Azimuth(int column) const { return kPi - 2 * kPi * (column + 0.5) / columns; }

std::vector<std::string> LidarPresetNames() { return {"vlp16", "hdl32", "hdl64", "os0-128", "os1-64", "os1-128"}; }

namespace {

// "rows:fov_up_deg:fov_down_deg[:cols]": rows beams spread evenly over the field of view.
Result<LidarModel> GenericLidar(const std::string& spec) {
  std::vector<std::string> parts(1);
  for (const char c : spec) {
    if (c == ':') {
      parts.emplace_back();
    } else {
      parts.back() += c;
    }
  }
  const std::string form = "LiDAR '" + spec + "': expected rows:fov_up_deg:fov_down_deg[:cols]";
  if (parts.size() < 3 || parts.size() > 4) return Error{form};
  std::vector<double> v;
  for (const std::string& p : parts) {
    char* end = nullptr;
    const double x = std::strtod(p.c_str(), &end);
    if (p.empty() || *end != '\0' || !std::isfinite(x)) return Error{form + " ('" + p + "' is not a number)"};
    v.push_back(x);
  }
  const auto whole = [](double x) { return x == std::floor(x); };
  if (!whole(v[0]) || v[0] < 2 || v[0] > 512) return Error{"LiDAR '" + spec + "': rows must be a whole number in [2, 512]"};
  if (v[1] > 90 || v[2] < -90 || v[1] <= v[2]) return Error{"LiDAR '" + spec + "': the field of view must run from up to down within [-90, 90] deg, up above down"};
  if (parts.size() == 4 && (!whole(v[3]) || v[3] < 16 || v[3] > 8192)) return Error{"LiDAR '" + spec + "': cols must be a whole number in [16, 8192]"};
  LidarModel m;
  m.name = spec;
  m.elevation_deg = Linear(v[1], v[2], static_cast<int>(v[0]));
  m.columns = parts.size() == 4 ? static_cast<int>(v[3]) : 1800;
  m.max_range_m = 120;
  return m;
}

}  // namespace

Result<LidarModel> LidarPreset(const std::string& name) {
  if (name.find(':') != std::string::npos) return GenericLidar(name);
  LidarModel m;
  m.name = name;
  if (name == "vlp16") {
    m.elevation_deg = Linear(15, -15, 16);
    m.columns = 1800;
    m.max_range_m = 100;
  } else if (name == "hdl32") {
    m.elevation_deg = Linear(10.67, -30.67, 32);
    m.columns = 1800;
    m.max_range_m = 100;
  } else if (name == "hdl64") {
    m.elevation_deg = Linear(2.0, -24.8, 64);
    m.columns = 900;
    m.max_range_m = 120;
  } else if (name == "os0-128") {  // Ouster OS0: 90 deg vertical field, 1024 columns in 10 Hz mode
    m.elevation_deg = Linear(45, -45, 128);
    m.columns = 1024;
    m.max_range_m = 50;
  } else if (name == "os1-64" || name == "os1-128") {  // Ouster OS1: 45 deg vertical field
    m.elevation_deg = Linear(22.5, -22.5, name == "os1-64" ? 64 : 128);
    m.columns = 1024;
    m.max_range_m = 120;
  } else {
    return Error{"unknown LiDAR '" + name + "' (vlp16, hdl32, hdl64, os0-128, os1-64, os1-128, or rows:fov_up_deg:fov_down_deg[:cols])"};
  }
  return m;
}

std::size_t Scan::returns() const {
  std::size_t n = 0;
  for (float r : range) n += r > 0;
  return n;
}

BeamTable MakeBeamTable(const LidarModel& model) {
  BeamTable t;
  t.rows = model.rows();
  t.cols = model.columns;
  t.dir.resize(static_cast<std::size_t>(t.rows) * t.cols);
  for (int r = 0; r < t.rows; ++r) {
    const double e = model.elevation_deg[r] * kPi / 180;
    for (int c = 0; c < t.cols; ++c) {
      const double a = model.Azimuth(c);
      t.dir[static_cast<std::size_t>(r) * t.cols + c] =
          Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)).cast<float>();
    }
  }
  return t;
}

Scan CastScan(const Scene& scene, const LidarModel& model, const Eigen::Isometry3d& T_world_sensor, int robot,
              std::uint64_t noise_key, bool noise) {
  return CastScan(scene, model, MakeBeamTable(model), T_world_sensor, robot, noise_key, noise);
}

Scan CastScan(const Scene& scene, const LidarModel& model, const BeamTable& beams, const Eigen::Isometry3d& T_world_sensor,
              int robot, std::uint64_t noise_key, bool noise) {
  Scan scan;
  scan.rows = model.rows();
  scan.cols = model.columns;
  const std::size_t n = static_cast<std::size_t>(scan.rows) * scan.cols;
  scan.range.assign(n, 0.0f);
  scan.xyz.assign(n, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  scan.intensity.assign(n, 0.0f);
  scan.robot.assign(n, -1);
  scan.column_time.resize(scan.cols);
  for (int c = 0; c < scan.cols; ++c) scan.column_time[c] = static_cast<float>((c + 0.5) / scan.cols / model.rate_hz);

  const Eigen::Matrix3f R = T_world_sensor.linear().cast<float>();
  const Eigen::Vector3f o = T_world_sensor.translation().cast<float>();
  const float max_range = static_cast<float>(model.max_range_m);
  const float min_range = static_cast<float>(model.min_range_m);
  const float sigma = static_cast<float>(model.range_noise_m);
  const std::uint64_t dropout = static_cast<std::uint64_t>(model.dropout * 18446744073709551615.0);

  // A packet is (up to) 16 beams of one column: coherent rays, one Embree call.
  tbb::parallel_for(tbb::blocked_range<int>(0, scan.cols, 32), [&](const tbb::blocked_range<int>& cols) {
    RayPacket rays;
    HitPacket hits;
    rays.robot = robot;
    for (int c = cols.begin(); c < cols.end(); ++c) {
      for (int r0 = 0; r0 < scan.rows; r0 += RayPacket::kSize) {
        rays.count = std::min(RayPacket::kSize, scan.rows - r0);
        for (int k = 0; k < rays.count; ++k) {
          const Eigen::Vector3f d = R * beams.dir[scan.Index(r0 + k, c)];
          rays.ox[k] = o.x();
          rays.oy[k] = o.y();
          rays.oz[k] = o.z();
          rays.dx[k] = d.x();
          rays.dy[k] = d.y();
          rays.dz[k] = d.z();
          rays.tmax[k] = max_range;
        }
        scene.Cast(rays, hits);
        for (int k = 0; k < rays.count; ++k) {
          float t = hits.t[k];
          if (!(t < max_range) || t < min_range) continue;
          const std::size_t i = scan.Index(r0 + k, c);
          if (noise) {
            const std::uint64_t h1 = Hash(noise_key, i);
            if (Mix64(h1) < dropout) continue;
            // Sum of four 16-bit uniforms: mean 2, variance 1/3 -> scale by sqrt(3) for unit sigma.
            const float u = static_cast<float>((h1 & 0xffff) + ((h1 >> 16) & 0xffff) + ((h1 >> 32) & 0xffff) + (h1 >> 48)) *
                            (1.0f / 65536.0f);
            t += sigma * 1.7320508f * (u - 2.0f);
            if (t < min_range) continue;
          }
          scan.range[i] = t;
          scan.xyz[i] = beams.dir[i] * t;
          scan.intensity[i] = std::clamp(Reflectivity(hits.material[k]) * (0.3f + 0.7f * hits.cos_incidence[k]), 0.0f, 1.0f);
          scan.robot[i] = static_cast<std::int8_t>(hits.robot[k]);
        }
      }
    }
  });
  return scan;
}

}  // namespace cairn::sim
