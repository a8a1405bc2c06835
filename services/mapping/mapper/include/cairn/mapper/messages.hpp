// What one robot's mapper says to the others and hears from them (the core side of team.idl:
// the service converts, quantizes and compresses). Frames: every robot's poses are in its own
// odometry frame (the pose of its first keyframe); loop closures tie the frames together.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "cairn/geometry/se3.hpp"
#include "cairn/place_recognition/descriptor.hpp"
#include "cairn/topo/subgraph.hpp"

namespace cairn::mapper {

struct KeyframeOdometry {
  std::string robot;
  std::uint32_t keyframe = 0;
  std::int64_t stamp_ns = 0;
  Eigen::Isometry3d T_odom_keyframe = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_previous_keyframe = Eigen::Isometry3d::Identity();  ///< identity for keyframe 0
  geometry::Matrix6d covariance = geometry::Matrix6d::Identity();          ///< of the increment, (rho, phi)
};

struct KeyframeDescriptor {
  std::string robot;
  std::uint32_t keyframe = 0;
  place_recognition::Descriptor descriptor;
};

struct CloudRequest {
  std::string requester, owner;
  std::uint32_t keyframe = 0;        ///< the owner's
  std::uint32_t query_keyframe = 0;  ///< the requester's keyframe that matched it
  double voxel_m = 0.3;
};

struct KeyframeCloud {
  std::string owner, requester;      ///< requester empty: a broadcast (dense baseline mode)
  std::uint32_t keyframe = 0;
  std::uint32_t query_keyframe = 0;
  double voxel_m = 0;
  std::vector<Eigen::Vector3f> points;  ///< sensor frame of the keyframe
};

struct LoopClosure {
  std::string robot_a, robot_b;
  std::uint32_t keyframe_a = 0, keyframe_b = 0;
  Eigen::Isometry3d T_a_b = Eigen::Isometry3d::Identity();  ///< keyframe b in keyframe a's frame
  geometry::Matrix6d information = geometry::Matrix6d::Identity();
  double fitness = 0, inlier_ratio = 0, similarity = 0;
};

struct SubgraphUpdate {
  std::string robot;
  topo::SubgraphDelta delta;
};

struct SubgraphRequest {
  std::string requester, owner;
  std::uint64_t from_seq = 1, to_seq = 0;  ///< to_seq 0: up to the latest
};

/// Everything the mapper wants sent; `destination` empty: every robot.
using Outgoing = std::variant<KeyframeOdometry, KeyframeDescriptor, CloudRequest, KeyframeCloud, LoopClosure, SubgraphUpdate, SubgraphRequest>;

}  // namespace cairn::mapper
