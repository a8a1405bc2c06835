// Open-loop pose uncertainty along a planned segment (the paper's Eq. 15-18).
//
// Mean (Eq. 15): X_n = X_{n-1} Exp(Omega_n). Motion (Eq. 16): X_n = X_{n-1} Exp(Omega_n + w_n),
// w_n ~ N(0, Q_n). Error (Eq. 17): X_n = Xbar_n Exp(xi_n), xi_n ~ N(0, Sigma_n), in the body frame
// at step n. Substituting, Exp(xi_n) = Exp(-Omega) Exp(xi_{n-1}) Exp(Omega) Exp(J_r(Omega) w) to
// first order, so (Eq. 18)
//   Sigma_n = F Sigma_{n-1} F^T + Phi Q_n Phi^T,  F = Ad(Exp(-Omega_n)),  Phi = J_r(Omega_n).
// Tangent order (rho, phi) as in cairn_geometry.
#pragma once

#include <vector>

#include "cairn/geometry/se3.hpp"

namespace cairn::loop_selector {

struct PredictedPose {
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  geometry::Matrix6d covariance = geometry::Matrix6d::Zero();  ///< of xi, body frame
};

struct StepJacobians {
  geometry::Matrix6d F;    ///< d xi_n / d xi_{n-1}
  geometry::Matrix6d Phi;  ///< d xi_n / d w_n
};
StepJacobians PropagationJacobians(const geometry::Vector6d& omega);

/// Poses 0..N: the start, then one per increment. `noise` holds one Q for every step or one per
/// increment (the caller checks sizes; see SelectLoops for the checked entry point).
std::vector<PredictedPose> Propagate(const PredictedPose& start, const std::vector<geometry::Vector6d>& increments,
                                     const std::vector<geometry::Matrix6d>& noise);

}  // namespace cairn::loop_selector
