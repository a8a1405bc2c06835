// Generalized ICP (Segal, Haehnel, Thrun, RSS 2009): each point carries the covariance of its
// k nearest neighbours, regularized to a plane (eigenvalues 1, 1, epsilon), and the transform
// minimizes sum_i r_i^T (C_t,i + R C_s,i R^T)^-1 r_i with r_i = t_i - T s_i over nearest-neighbour
// correspondences. Solved by Gauss-Newton with Levenberg damping on the right perturbation
// T <- T Exp(delta), delta = (rho, phi). Linearization is a deterministic parallel reduction
// (the same answer for any thread count).
#pragma once

#include <Eigen/Geometry>
#include <memory>

#include "cairn/geometry/se3.hpp"
#include "cairn/registration/cloud.hpp"
#include "cairn/registration/kdtree.hpp"

namespace cairn::registration {

struct GicpOptions {
  double voxel_m = 0.25;                ///< downsampling of both clouds [m]
  int covariance_neighbours = 10;       ///< k of the k-NN covariances (10: 0.33 deg on the real pair at 0.25 m, 20: 0.68)
  double plane_epsilon = 1e-3;          ///< smallest regularized eigenvalue (Segal et al.)
  double max_correspondence_m = 1.0;    ///< pairs farther apart are not correspondences [m]
  int max_iterations = 64;
  double translation_epsilon_m = 1e-4;  ///< converged when a step moves less than this [m]
  double rotation_epsilon_rad = 1e-4;   ///< ... and turns less than this [rad]
  double coarse_voxel_m = 1.0;          ///< a first pass at this voxel (0: none) for far initial guesses [m]
  double coarse_correspondence_m = 3.0; ///< ... with this correspondence distance [m]
  int threads = 0;                      ///< 0: all cores
};

/// A cloud ready to register: downsampled, with per-point covariances and a KD-tree. Build once
/// per keyframe, register against many.
class PreparedCloud {
 public:
  PreparedCloud(Points points, double voxel_m, int neighbours, double plane_epsilon, int threads = 0);
  const Points& points() const { return points_; }
  const std::vector<Eigen::Matrix3d>& covariances() const { return covariances_; }
  const KdTree& tree() const { return *tree_; }
  std::size_t size() const { return points_.size(); }

 private:
  Points points_;
  std::vector<Eigen::Matrix3d> covariances_;
  std::unique_ptr<KdTree> tree_;
};

struct RegistrationResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();  ///< maps source points into the target frame
  bool converged = false;
  int iterations = 0;
  std::size_t inliers = 0;    ///< source points with a correspondence within max_correspondence_m
  double inlier_ratio = 0;    ///< inliers / source points
  double fitness = 0;         ///< mean squared distance of the inlier correspondences [m^2] (PCL's fitness score)
  double error = 0;           ///< final GICP objective (sum of Mahalanobis terms)
  geometry::Matrix6d information = geometry::Matrix6d::Zero();  ///< Gauss-Newton information of (rho, phi), right perturbation
};

/// Aligns `source` to `target` from the guess; an empty cloud gives converged = false.
RegistrationResult Align(const PreparedCloud& target, const PreparedCloud& source, const Eigen::Isometry3d& T_guess,
                         const GicpOptions& options = {});

/// One scan prepared at the fine voxel and, when options.coarse_voxel_m > voxel_m, at the coarse
/// one: what a keyframe keeps to be registered against many others.
class PreparedScan {
 public:
  PreparedScan(const Points& points, const GicpOptions& options);
  const PreparedCloud& fine() const { return fine_; }
  const PreparedCloud* coarse() const { return coarse_.get(); }

 private:
  PreparedCloud fine_;
  std::unique_ptr<PreparedCloud> coarse_;
};

/// Coarse (when both scans have it) then fine alignment; iterations count both passes.
RegistrationResult Align(const PreparedScan& target, const PreparedScan& source, const Eigen::Isometry3d& T_guess,
                         const GicpOptions& options = {});

/// The whole pipeline on raw points: prepares both scans, aligns coarse then fine.
RegistrationResult Register(const Points& target, const Points& source, const Eigen::Isometry3d& T_guess,
                            const GicpOptions& options = {});

}  // namespace cairn::registration
