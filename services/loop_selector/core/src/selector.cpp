#include "cairn/loop_selector/selector.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

namespace cairn::loop_selector {
namespace {

using geometry::Matrix6d;

Result<void> CheckCovariance(const Matrix6d& C, const std::string& what, bool definite) {
  if (!C.allFinite()) return Error{what + " is not finite"};
  if ((C - C.transpose()).norm() > 1e-9 * std::max(1.0, C.norm())) return Error{what + " is not symmetric"};
  const double smallest = Eigen::SelfAdjointEigenSolver<Matrix6d>(C, Eigen::EigenvaluesOnly).eigenvalues()(0);
  if (definite ? !(smallest > 0) : smallest < -1e-12 * std::max(1.0, C.norm())) {
    return Error{what + (definite ? " is not positive definite" : " is not positive semi-definite")};
  }
  return Ok();
}

Result<void> CheckPose(const Eigen::Isometry3d& T, const std::string& what) {
  if (!T.matrix().allFinite()) return Error{what + " is not finite"};
  return Ok();
}

double LogDet(const Matrix6d& A) {
  const Eigen::LDLT<Matrix6d> ldlt(A);
  double s = 0;
  for (int i = 0; i < 6; ++i) s += std::log(ldlt.vectorD()(i));
  return s;
}

}  // namespace

std::vector<Eigen::Vector3d> BoundaryIntersections(const std::vector<Eigen::Vector3d>& path, const Region& region) {
  std::vector<Eigen::Vector3d> out;
  const double h = region.half_size_m;
  const double lo[2] = {region.centre.x() - h, region.centre.y() - h}, hi[2] = {region.centre.x() + h, region.centre.y() + h};
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector3d& a = path[i];
    const Eigen::Vector3d d = path[i + 1] - a;
    std::vector<double> ts;
    for (int axis = 0; axis < 2; ++axis) {
      if (d[axis] == 0) continue;
      for (double wall : {lo[axis], hi[axis]}) {
        const double t = (wall - a[axis]) / d[axis];
        if (t < 0 || t >= 1) continue;  // a crossing at a vertex belongs to the segment that starts there
        const double other = a[1 - axis] + t * d[1 - axis];
        if (other >= lo[1 - axis] - 1e-12 && other <= hi[1 - axis] + 1e-12) ts.push_back(t);
      }
    }
    std::sort(ts.begin(), ts.end());
    for (std::size_t k = 0; k < ts.size(); ++k) {
      if (k > 0 && ts[k] - ts[k - 1] < 1e-12) continue;  // a corner: both walls at once
      out.push_back(a + ts[k] * d);
    }
  }
  return out;
}

Matrix6d InnovationCovariance(const PredictedPose& l, const PeerKeyframe& m, const Matrix6d& R, Eigen::Matrix<double, 6, 12>* H_out) {
  const Eigen::Isometry3d T = m.T_world_body.inverse() * l.T_world_body;
  const Matrix6d Jr_inv = geometry::RightJacobian(geometry::Log(T)).inverse();
  Eigen::Matrix<double, 6, 12> H;
  H.leftCols<6>() = Jr_inv;
  H.rightCols<6>() = -Jr_inv * geometry::Adjoint(T.inverse());
  Eigen::Matrix<double, 12, 12> joint = Eigen::Matrix<double, 12, 12>::Zero();
  joint.topLeftCorner<6, 6>() = l.covariance;
  joint.bottomRightCorner<6, 6>() = m.covariance;
  if (H_out) *H_out = H;
  Matrix6d S = H * joint * H.transpose() + R;
  return 0.5 * (S + S.transpose());
}

Result<Selection> SelectLoops(const std::vector<PredictedPose>& predicted, const std::vector<PeerKeyframe>& peers, const Region& region,
                              const std::vector<RecentLoop>& recent, double now, const SelectorOptions& o) {
  if (!(o.gamma_d > 0) || !std::isfinite(o.gamma_d)) return Error{"gamma_d must be finite and > 0"};
  if (o.top_k == 0) return Error{"top_k must be at least 1"};
  if (!(region.half_size_m > 0) || !region.centre.allFinite()) return Error{"region must have a finite centre and half_size_m > 0"};
  if (auto ok = CheckCovariance(o.measurement_noise, "measurement noise R", true); !ok) return Error{ok.error()};
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    const std::string name = "predicted[" + std::to_string(i) + "]";
    if (auto ok = CheckPose(predicted[i].T_world_body, name + " pose"); !ok) return Error{ok.error()};
    if (auto ok = CheckCovariance(predicted[i].covariance, name + " covariance", false); !ok) return Error{ok.error()};
  }
  for (std::size_t i = 0; i < peers.size(); ++i) {
    const std::string name = "peers[" + std::to_string(i) + "]";
    if (auto ok = CheckPose(peers[i].T_world_body, name + " pose"); !ok) return Error{ok.error()};
    if (auto ok = CheckCovariance(peers[i].covariance, name + " covariance", false); !ok) return Error{ok.error()};
  }
  Selection out;
  std::vector<std::size_t> inside;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    if (region.Contains(predicted[i].T_world_body.translation())) inside.push_back(i);
  }
  const double log_det_r = LogDet(o.measurement_noise);
  std::vector<LoopCandidate> candidates;
  for (const PeerKeyframe& m : peers) {
    const Eigen::Vector3d pm = m.T_world_body.translation();
    if (!region.Contains(pm)) continue;
    ++out.in_region;
    if (inside.empty()) continue;
    // Associate with the nearest predicted pose inside the region.
    std::size_t best = inside[0];
    double best_d = 1e300;
    for (std::size_t i : inside) {
      const double d = (predicted[i].T_world_body.translation() - pm).norm();
      if (d < best_d) best_d = d, best = i;
    }
    const bool closed_gate = std::any_of(recent.begin(), recent.end(), [&](const RecentLoop& r) {
      return now - r.stamp < o.cooldown_s && ((r.robot == m.robot && r.keyframe == m.keyframe) || (r.position - pm).norm() <= o.cooldown_radius_m);
    });
    if (closed_gate) {
      ++out.gated;
      continue;
    }
    LoopCandidate c;
    c.robot = m.robot;
    c.keyframe = m.keyframe;
    c.predicted = best;
    c.distance_m = best_d;
    c.log_det_s = LogDet(InnovationCovariance(predicted[best], m, o.measurement_noise));
    c.log_det_r = log_det_r;
    c.utility = (c.log_det_s - c.log_det_r) * std::exp(-o.gamma_d * best_d);
    if (c.utility < o.min_utility) continue;
    candidates.push_back(c);
  }
  std::sort(candidates.begin(), candidates.end(), [](const LoopCandidate& a, const LoopCandidate& b) {
    if (a.utility != b.utility) return a.utility > b.utility;
    return a.robot != b.robot ? a.robot < b.robot : a.keyframe < b.keyframe;
  });
  if (candidates.size() > o.top_k) candidates.resize(o.top_k);
  out.selected = std::move(candidates);
  return out;
}

}  // namespace cairn::loop_selector
