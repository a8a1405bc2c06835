// The loop pipeline on two scans from anywhere (files, a log): both kept as the mapper keeps a
// keyframe, described, the descriptors' distance and relative yaw (SGA's alignment), GICP from
// that yaw and every verification gate, as the mapper runs them for a candidate between two
// robots whose frames nothing ties yet (no prediction: the odometry gate does not run). Nothing
// is guessed by the caller: a reverse revisit is closed from the descriptors' yaw alone (with
// flip_untied_yaw, also where the alignment took front for back).
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "cairn/mapper/mapper.hpp"
#include "cairn/place_recognition/scan.hpp"
#include "cairn/registration/verify.hpp"
#include "cairn/result.hpp"

namespace cairn::mapper {

struct LoopCheck {
  double descriptor_distance = 0;
  std::optional<double> yaw_rad;  ///< the yaw of T_query_candidate the descriptors imply (SGA methods; none for the others)
  Eigen::Isometry3d T_guess = Eigen::Isometry3d::Identity();  ///< where the last registration started (UntiedGuesses)
  int tries = 0;  ///< registrations from UntiedGuesses run (the second: the yaw turned by 180 deg, with flip_untied_yaw)
  registration::LoopVerdict verdict;  ///< forward = candidate -> query: T_target_source is T_query_candidate
  std::size_t query_points = 0, candidate_points = 0;  ///< in the loop clouds (cloud_voxel_m)
};

/// The cloud a keyframe of `scan` would register with (its returns within range, at the map then
/// the loop voxel); an error when fewer than 100 returns lie within range (the mapper's floor).
Result<registration::Points> ScanLoopCloud(const place_recognition::OrganizedScan& scan, const MapperConfig& config);

/// `config.descriptor` names the method; its gicp and verify options are the gates'. An error
/// names a scan that is invalid or has fewer than 100 returns within range (the mapper's floor).
Result<LoopCheck> CheckLoop(const place_recognition::OrganizedScan& query, const place_recognition::OrganizedScan& candidate,
                            const MapperConfig& config = {});

}  // namespace cairn::mapper
