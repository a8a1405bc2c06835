// The relative-pose residual of a pose-graph edge and its Jacobians, in closed form.
//
// For a measurement T_ab between poses a and b (g2o's EDGE_SE3:QUAT convention, the tangent of a
// right perturbation T_ab Exp(delta), the frame GICP's Hessian is expressed in):
//   dT = T_ab^-1 (T_a^-1 T_b),  r = sqrt(Omega) [ t(dT) ; 2 vec(q(dT)) ]
// translation first, as the information matrix is ordered; 2 vec(q) is the rotation vector while
// the error is small. Quaternions are Eigen's (x, y, z, w) coefficients on the unit sphere; the
// Jacobians are with respect to those four coefficients (what Ceres' EigenQuaternionManifold
// expects), exact along the sphere (directions off it are the manifold's to discard).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cairn/geometry/se3.hpp"

namespace cairn::pose_graph {

struct BetweenJacobians {
  Eigen::Matrix<double, 6, 3> pa, pb;  ///< d r / d position
  Eigen::Matrix<double, 6, 4> qa, qb;  ///< d r / d quaternion coefficients (x, y, z, w)
};

class BetweenResidual {
 public:
  BetweenResidual(const Eigen::Isometry3d& T_ab, const geometry::Matrix6d& information);

  /// r at (pa, qa, pb, qb); the Jacobians too when `J` is given.
  Eigen::Matrix<double, 6, 1> operator()(const Eigen::Vector3d& pa, const Eigen::Quaterniond& qa, const Eigen::Vector3d& pb,
                                         const Eigen::Quaterniond& qb, BetweenJacobians* J = nullptr) const;

 private:
  Eigen::Vector3d p_ab_;
  Eigen::Quaterniond q_ab_;
  Eigen::Matrix3d R_ab_T_;
  geometry::Matrix6d sqrt_info_;  ///< upper triangular: sqrt_info^T sqrt_info = Omega
};

}  // namespace cairn::pose_graph
