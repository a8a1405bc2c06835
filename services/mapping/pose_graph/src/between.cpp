#include "cairn/pose_graph/between.hpp"

#include <Eigen/Cholesky>

namespace cairn::pose_graph {
namespace {

// p (x) q = Left(p) q = Right(q) p, on coefficients (x, y, z, w).
Eigen::Matrix4d Left(const Eigen::Quaterniond& p) {
  Eigen::Matrix4d L;
  L.topLeftCorner<3, 3>() = p.w() * Eigen::Matrix3d::Identity() + geometry::Hat(p.vec());
  L.topRightCorner<3, 1>() = p.vec();
  L.bottomLeftCorner<1, 3>() = -p.vec().transpose();
  L(3, 3) = p.w();
  return L;
}

Eigen::Matrix4d Right(const Eigen::Quaterniond& q) {
  Eigen::Matrix4d R;
  R.topLeftCorner<3, 3>() = q.w() * Eigen::Matrix3d::Identity() - geometry::Hat(q.vec());
  R.topRightCorner<3, 1>() = q.vec();
  R.bottomLeftCorner<1, 3>() = -q.vec().transpose();
  R(3, 3) = q.w();
  return R;
}

}  // namespace

BetweenResidual::BetweenResidual(const Eigen::Isometry3d& T_ab, const geometry::Matrix6d& information)
    : p_ab_(T_ab.translation()),
      q_ab_(T_ab.linear()),
      R_ab_T_(q_ab_.toRotationMatrix().transpose()),
      sqrt_info_(information.llt().matrixL().transpose()) {}

Eigen::Matrix<double, 6, 1> BetweenResidual::operator()(const Eigen::Vector3d& pa, const Eigen::Quaterniond& qa, const Eigen::Vector3d& pb,
                                                        const Eigen::Quaterniond& qb, BetweenJacobians* J) const {
  const Eigen::Quaterniond qa_inv = qa.conjugate();
  const Eigen::Quaterniond q_ab_inv = q_ab_.conjugate();
  const Eigen::Matrix3d Ra_T = qa_inv.toRotationMatrix();
  const Eigen::Vector3d v = pb - pa;
  const Eigen::Quaterniond left = q_ab_inv * qa_inv;
  const Eigen::Quaterniond dq = left * qb;
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = R_ab_T_ * (Ra_T * v - p_ab_);
  r.tail<3>() = 2.0 * dq.vec();
  r.applyOnTheLeft(sqrt_info_);
  if (!J) return r;

  // Translation: R_ab^T (R_a^T (pb - pa) - p_ab). On the sphere R(q)^T v is
  //   (w^2 - u.u) v + 2 (u.v) u - 2 w (u x v),   q = (u, w),
  // whose derivative is d/du = 2 (u v^T - v u^T + (u.v) I + w [v]x), d/dw = 2 (w v - u x v).
  const Eigen::Vector3d u = qa.vec();
  const double w = qa.w();
  Eigen::Matrix<double, 3, 4> d_rot_v;
  d_rot_v.leftCols<3>() = 2.0 * (u * v.transpose() - v * u.transpose() + u.dot(v) * Eigen::Matrix3d::Identity() + w * geometry::Hat(v));
  d_rot_v.col(3) = 2.0 * (w * v - u.cross(v));
  const Eigen::Matrix3d dt_dpb = R_ab_T_ * Ra_T;

  // Rotation: 2 vec(q_ab^-1 qa^-1 qb); d/dqb = Left(q_ab^-1 qa^-1), d/dqa = Left(q_ab^-1) Right(qb) C,
  // C = diag(-1, -1, -1, 1) the conjugation.
  Eigen::Matrix4d d_dq_dqa = Left(q_ab_inv) * Right(qb);
  d_dq_dqa.leftCols<3>() *= -1.0;
  const Eigen::Matrix4d d_dq_dqb = Left(left);

  J->pa.topRows<3>() = -dt_dpb;
  J->pa.bottomRows<3>().setZero();
  J->pb.topRows<3>() = dt_dpb;
  J->pb.bottomRows<3>().setZero();
  J->qa.topRows<3>() = R_ab_T_ * d_rot_v;
  J->qa.bottomRows<3>() = 2.0 * d_dq_dqa.topRows<3>();
  J->qb.topRows<3>().setZero();
  J->qb.bottomRows<3>() = 2.0 * d_dq_dqb.topRows<3>();
  J->pa.applyOnTheLeft(sqrt_info_);
  J->pb.applyOnTheLeft(sqrt_info_);
  J->qa.applyOnTheLeft(sqrt_info_);
  J->qb.applyOnTheLeft(sqrt_info_);
  return r;
}

}  // namespace cairn::pose_graph
