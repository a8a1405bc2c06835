// Cross-robot loop-closure selection (the paper's Sec. IV-B, Eq. 19-20, Algorithm 2): which peer
// keyframes inside the local planning region R_p are worth driving past to close a loop.
//
// Each peer keyframe m inside R_p is paired with the nearest predicted pose l (by position).
// The pair's prediction-time relative-pose measurement is z = Log(X_m^-1 X_l); with both poses
// perturbed on the right (X Exp(xi)) and independent, to first order
//   z = zbar + J_r(zbar)^-1 (xi_l - Ad(T^-1) xi_m),  T = X_m^-1 X_l,
// so H = J_r(zbar)^-1 [I, -Ad(T^-1)] and S = H diag(Sigma_l, Sigma_m) H^T + R (Eq. 19). The
// utility (Eq. 20) is u = [log det S - log det R] exp(-gamma_d d), d the distance between the
// two positions: how much the loop would tell, discounted by how far off the plan it is.
// A cooldown gate drops keyframes near a loop closed in the last cooldown_s seconds.
#pragma once

#include <cstdint>
#include <vector>

#include "cairn/loop_selector/propagation.hpp"
#include "cairn/result.hpp"

namespace cairn::loop_selector {

struct PeerKeyframe {
  std::uint32_t robot = 0;
  std::uint64_t keyframe = 0;
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  geometry::Matrix6d covariance = geometry::Matrix6d::Zero();  ///< marginal, body frame
};

struct RecentLoop {
  std::uint32_t robot = 0;
  std::uint64_t keyframe = 0;
  double stamp = 0;                         ///< when it was closed [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< of the peer keyframe [m]
};

/// R_p: a square of half_size_m around centre in the x-y plane.
struct Region {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double half_size_m = 20;
  bool Contains(const Eigen::Vector3d& p) const {
    return std::abs(p.x() - centre.x()) <= half_size_m && std::abs(p.y() - centre.y()) <= half_size_m;
  }
};

struct SelectorOptions {
  double gamma_d = 0.1;               ///< distance decay of Eq. 20 [1/m]
  std::size_t top_k = 3;              ///< K of Algorithm 2
  /// Candidates whose utility is below this are dropped (0: Algorithm 2 as published, the top K
  /// whatever they gain). The gain log det S - log det R is > 0 for any drift; a threshold keeps
  /// a well-localized robot from detouring for loops that would teach it little.
  double min_utility = 0;
  double cooldown_s = 30;             ///< a loop closed this recently ...
  double cooldown_radius_m = 5;       ///< ... this close to a keyframe closes its gate
  geometry::Matrix6d measurement_noise = (geometry::Vector6d() << 0.01, 0.01, 0.01, 1e-4, 1e-4, 1e-4).finished().asDiagonal();  ///< R
};

struct LoopCandidate {
  std::uint32_t robot = 0;
  std::uint64_t keyframe = 0;
  std::size_t predicted = 0;  ///< index of the paired predicted pose
  double distance_m = 0;      ///< d of Eq. 20
  double log_det_s = 0, log_det_r = 0;
  double utility = 0;
};

struct Selection {
  std::vector<LoopCandidate> selected;  ///< best first, at most top_k
  std::size_t in_region = 0;            ///< peer keyframes inside R_p
  std::size_t gated = 0;                ///< of those, dropped by the cooldown gate
};

/// Where the global path leaves or enters R_p (Algorithm 2's first step): the crossings of the
/// polyline with the square's boundary in the x-y plane, in path order (z interpolated).
std::vector<Eigen::Vector3d> BoundaryIntersections(const std::vector<Eigen::Vector3d>& path, const Region& region);

/// S of Eq. 19 for one pair, and optionally H (6 x 12, columns xi_l then xi_m).
geometry::Matrix6d InnovationCovariance(const PredictedPose& l, const PeerKeyframe& m, const geometry::Matrix6d& R,
                                        Eigen::Matrix<double, 6, 12>* H = nullptr);

/// Algorithm 2 over predicted poses (those inside the region take part). Errors name the bad
/// input: a non-finite pose, a covariance that is not symmetric positive semi-definite, R not
/// positive definite, gamma_d <= 0, top_k 0.
Result<Selection> SelectLoops(const std::vector<PredictedPose>& predicted, const std::vector<PeerKeyframe>& peers, const Region& region,
                              const std::vector<RecentLoop>& recent, double now, const SelectorOptions& options = {});

}  // namespace cairn::loop_selector
