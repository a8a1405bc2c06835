// Scans for the descriptor tests: real simulated ones (urban world, VLP-16) and rotations of them.
#pragma once

#include <Eigen/Geometry>

#include "cairn/place_recognition/scan.hpp"
#include "cairn/sim/lidar.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/worldgen.hpp"

namespace cairn::place_recognition::testing {

class UrbanScans {
 public:
  UrbanScans() : world_(*sim::MakeWorld({"urban", 'S', 4, ""})), scene_(world_), model_(*sim::LidarPreset("vlp16")) {}

  /// A scan from (x, y) with heading yaw, the sensor 0.75 m above the ground.
  OrganizedScan At(double x, double y, double yaw, std::uint64_t noise_key = 1) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, world_.terrain.Height(x, y) + 0.75);
    return ToOrganizedScan(sim::CastScan(scene_, model_, T, -1, noise_key));
  }
  const sim::World& world() const { return world_; }

 private:
  sim::World world_;
  sim::Scene scene_;
  sim::LidarModel model_;
};

/// The same scan seen by a sensor turned by `k` columns (points rotated about z accordingly).
inline OrganizedScan RotateColumns(const OrganizedScan& s, int k) {
  OrganizedScan o = s;
  // Column c looks along pi - 2 pi (c + 0.5) / W: moving content from column c to c + k turns the
  // world by -2 pi k / W about z in the sensor frame.
  const Eigen::Matrix3f R = Eigen::AngleAxisf(static_cast<float>(-2 * M_PI * k / s.cols), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  for (int y = 0; y < s.rows; ++y) {
    for (int c = 0; c < s.cols; ++c) {
      const std::size_t from = static_cast<std::size_t>(y) * s.cols + c, to = static_cast<std::size_t>(y) * s.cols + (c + k) % s.cols;
      o.range[to] = s.range[from];
      o.xyz[to] = s.range[from] > 0 ? Eigen::Vector3f(R * s.xyz[from]) : s.xyz[from];
    }
  }
  return o;
}

}  // namespace cairn::place_recognition::testing
