// SE(3) and SO(3): exponential and logarithm maps, adjoint, Jacobians.
//
// Tangent vectors are xi = (rho, phi): translation part first, rotation second, the order of ROS
// covariances (x, y, z, rot x, rot y, rot z). xi^ = [phi^ rho; 0 0], T = Exp(xi) = exp(xi^)
// (Barfoot, State Estimation for Robotics, 2017, ch. 7, with his (rho, phi) order).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::geometry {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// phi^: the skew-symmetric matrix with phi^ v = phi x v.
Eigen::Matrix3d Hat(const Eigen::Vector3d& phi);

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& phi);
/// The rotation vector of R, |phi| <= pi.
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R);
/// Left Jacobian of SO(3): Exp(phi + d) ~= Exp(J_l(phi) d) Exp(phi).
Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& phi);
Eigen::Matrix3d LeftJacobianInverseSO3(const Eigen::Vector3d& phi);
/// Right Jacobian of SO(3): Exp(phi + d) ~= Exp(phi) Exp(J_r(phi) d); J_r(phi) = J_l(-phi).
Eigen::Matrix3d RightJacobianSO3(const Eigen::Vector3d& phi);

Eigen::Isometry3d Exp(const Vector6d& xi);
Vector6d Log(const Eigen::Isometry3d& T);

/// Ad(T), with Ad(T) xi = (T xi^ T^-1)^v: [R t^R; 0 R] in (rho, phi) order.
Matrix6d Adjoint(const Eigen::Isometry3d& T);

/// Left Jacobian of SE(3): Exp(xi + d) ~= Exp(J_l(xi) d) Exp(xi) (Barfoot eq. 7.85, 7.86).
Matrix6d LeftJacobian(const Vector6d& xi);
/// Right Jacobian of SE(3): Exp(xi + d) ~= Exp(xi) Exp(J_r(xi) d); J_r(xi) = J_l(-xi).
Matrix6d RightJacobian(const Vector6d& xi);

/// A pose from a translation and a quaternion (x, y, z, w order in `q`).
Eigen::Isometry3d MakePose(const Eigen::Vector3d& t, const Eigen::Quaterniond& q);

/// Translation distance and rotation angle between two poses [m, rad].
struct PoseError {
  double translation;
  double rotation;
};
PoseError Difference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

/// A ground robot's pose on the plane z = 0: (x, y) [m] and heading `yaw` [rad] about z.
Eigen::Isometry3d PlanarPose(double x, double y, double yaw);

/// Planar poses written "x,y,yaw;x,y,yaw;..." (as on command lines: start poses). Each is an
/// (x, y, yaw) vector; an error names the item that is not three finite numbers.
Result<std::vector<Eigen::Vector3d>> ParsePlanarPoses(const std::string& text);

/// Upper triangle (row-major, 21 values) <-> symmetric 6x6.
Matrix6d FromUpperTriangle(const double* upper21);
void ToUpperTriangle(const Matrix6d& m, double* upper21);

}  // namespace cairn::geometry
