// Loop-closure verification: a retrieved candidate becomes a loop only when every gate passes,
// cheapest first (the paper's Sec. III-B: descriptor retrieval, GICP verification, consistency).
//   1. descriptor  the candidate's descriptor distance is within the method's gate;
//   2. converged   GICP source -> target converged;
//   3. inliers     enough source points found a correspondence (overlap);
//   4. fitness     the inlier correspondences are close (mean squared distance);
//   5. bidirectional  GICP target -> source, started independently from the inverse guess,
//                  lands on the inverse of the forward result (a wrong basin rarely agrees);
//   6. odometry    when the two frames' relative pose is already predicted (same robot, or robots
//                  whose frames a previous loop tied), the loop agrees with the prediction within
//                  its covariance (chi-square on the 6-d error).
// Inter-robot loops with no prediction still go through pairwise consistency (PCM) in the pose
// graph; these gates take out what a single pair of scans can show to be wrong.
#pragma once

#include <optional>
#include <string>

#include "cairn/registration/gicp.hpp"

namespace cairn::registration {

struct VerificationOptions {
  double max_descriptor_distance = 0.35;  ///< gate 1, in the descriptor's own distance
  double min_inlier_ratio = 0.5;          ///< gate 3
  double max_fitness_m2 = 0.15;           ///< gate 4 [m^2] (at max_correspondence_m = 1 m: RMS 0.39 m)
  double max_disagreement_m = 0.2;        ///< gate 5: translation of T_forward * T_backward [m]
  double max_disagreement_deg = 2.0;      ///< gate 5: its rotation [deg]
  double max_odometry_chi2 = 16.81;       ///< gate 6: chi-square, 6 dof, 99 %
  bool bidirectional = true;              ///< run gate 5 (it doubles the GICP time)
};

/// The relative pose the odometry chain (or the current estimate) predicts for the candidate.
struct LoopPrediction {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  geometry::Matrix6d covariance = geometry::Matrix6d::Identity();  ///< of (rho, phi), right perturbation
};

struct LoopCandidate {
  double descriptor_distance = 0;
  Eigen::Isometry3d T_guess = Eigen::Isometry3d::Identity();  ///< initial T_target_source (e.g. the descriptor's yaw)
  std::optional<LoopPrediction> prediction;                   ///< gate 6 runs only with one
};

enum class Gate { kNone, kDescriptor, kConverged, kInliers, kFitness, kBidirectional, kOdometry };
const char* GateName(Gate gate);

struct LoopVerdict {
  bool accepted = false;
  Gate failed = Gate::kNone;  ///< the first gate that refused, kNone when accepted
  std::string reason;         ///< e.g. "inlier ratio 0.21 < 0.50"; empty when accepted
  RegistrationResult forward;                 ///< source -> target (the loop's measurement)
  std::optional<RegistrationResult> backward; ///< target -> source, when gate 5 ran
  double disagreement_m = 0, disagreement_deg = 0;
  double odometry_chi2 = 0;
};

/// Runs the gates in order and stops at the first that refuses.
LoopVerdict VerifyLoop(const PreparedScan& target, const PreparedScan& source, const LoopCandidate& candidate,
                       const GicpOptions& gicp = {}, const VerificationOptions& options = {});

}  // namespace cairn::registration
