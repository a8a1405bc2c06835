#include "cairn/geometry/se3.hpp"

#include <cmath>
#include <sstream>

namespace cairn::geometry {
namespace {

constexpr double kSmall = 1e-8;

// Q(rho, phi) of the SE(3) left Jacobian (Barfoot eq. 7.86b).
Eigen::Matrix3d Q(const Eigen::Vector3d& rho, const Eigen::Vector3d& phi) {
  const Eigen::Matrix3d P = Hat(phi), R = Hat(rho);
  const double th = phi.norm();
  if (th < 1e-5) {
    // Series up to second order: Q = 1/2 R + 1/6 (P R + R P + P R P) ...
    return 0.5 * R + (1.0 / 6.0) * (P * R + R * P + P * R * P) + (1.0 / 24.0) * (P * P * R + R * P * P - 3 * P * R * P);
  }
  const double th2 = th * th, th3 = th2 * th, th4 = th3 * th, th5 = th4 * th;
  const double s = std::sin(th), c = std::cos(th);
  const double a = (th - s) / th3;
  const double b = (th2 + 2 * c - 2) / (2 * th4);
  const double d = (2 * th - 3 * s + th * c) / (2 * th5);
  return 0.5 * R + a * (P * R + R * P + P * R * P) + b * (P * P * R + R * P * P - 3 * P * R * P) +
         d * (P * R * P * P + P * P * R * P);
}

}  // namespace

Eigen::Matrix3d Hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& phi) {
  const double th = phi.norm();
  if (th < kSmall) return Eigen::Matrix3d::Identity() + Hat(phi);
  return Eigen::AngleAxisd(th, phi / th).toRotationMatrix();
}

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& phi) {
  const double th = phi.norm();
  const Eigen::Matrix3d P = Hat(phi);
  if (th < 1e-5) return Eigen::Matrix3d::Identity() + 0.5 * P + (1.0 / 6.0) * P * P;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(th)) / (th * th) * P + (th - std::sin(th)) / (th * th * th) * P * P;
}

Eigen::Matrix3d LeftJacobianInverseSO3(const Eigen::Vector3d& phi) {
  const double th = phi.norm();
  const Eigen::Matrix3d P = Hat(phi);
  if (th < 1e-5) return Eigen::Matrix3d::Identity() - 0.5 * P + (1.0 / 12.0) * P * P;
  const double half = 0.5 * th;
  return Eigen::Matrix3d::Identity() - 0.5 * P + (1.0 / (th * th)) * (1 - half / std::tan(half)) * P * P;
}

Eigen::Matrix3d RightJacobianSO3(const Eigen::Vector3d& phi) { return LeftJacobianSO3(-phi); }

Eigen::Isometry3d Exp(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), phi = xi.tail<3>();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = ExpSO3(phi);
  T.translation() = LeftJacobianSO3(phi) * rho;
  return T;
}

Vector6d Log(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d phi = LogSO3(T.linear());
  Vector6d xi;
  xi.head<3>() = LeftJacobianInverseSO3(phi) * T.translation();
  xi.tail<3>() = phi;
  return xi;
}

Matrix6d Adjoint(const Eigen::Isometry3d& T) {
  Matrix6d A = Matrix6d::Zero();
  const Eigen::Matrix3d R = T.linear();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = Hat(T.translation()) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

Matrix6d LeftJacobian(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), phi = xi.tail<3>();
  Matrix6d J = Matrix6d::Zero();
  const Eigen::Matrix3d Jl = LeftJacobianSO3(phi);
  J.topLeftCorner<3, 3>() = Jl;
  J.topRightCorner<3, 3>() = Q(rho, phi);
  J.bottomRightCorner<3, 3>() = Jl;
  return J;
}

Matrix6d RightJacobian(const Vector6d& xi) { return LeftJacobian(-xi); }

Eigen::Isometry3d MakePose(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

PoseError Difference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Isometry3d d = a.inverse() * b;
  return {d.translation().norm(), Eigen::AngleAxisd(d.linear()).angle()};
}

Matrix6d FromUpperTriangle(const double* u) {
  Matrix6d m;
  int k = 0;
  for (int r = 0; r < 6; ++r) {
    for (int c = r; c < 6; ++c) m(r, c) = m(c, r) = u[k++];
  }
  return m;
}

void ToUpperTriangle(const Matrix6d& m, double* u) {
  int k = 0;
  for (int r = 0; r < 6; ++r) {
    for (int c = r; c < 6; ++c) u[k++] = 0.5 * (m(r, c) + m(c, r));
  }
}

Eigen::Isometry3d PlanarPose(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

Result<std::vector<Eigen::Vector3d>> ParsePlanarPoses(const std::string& text) {
  std::vector<Eigen::Vector3d> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ';')) {
    Eigen::Vector3d v;
    char c1 = 0, c2 = 0;
    std::stringstream is(item);
    std::string rest;
    if (!(is >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',' || (is >> rest) || !v.allFinite()) {
      return Error{"pose " + std::to_string(out.size() + 1) + " '" + item + "' is not x,y,yaw (three finite numbers)"};
    }
    out.push_back(v);
  }
  if (out.empty()) return Error{"no pose in '" + text + "' (expected x,y,yaw;x,y,yaw;...)"};
  return out;
}

}  // namespace cairn::geometry
