#include "cairn/registration/gicp.hpp"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace cairn::registration {
namespace {

// Runs `f` with at most `threads` workers (0: TBB's default, all cores).
template <class F>
auto InArena(int threads, F&& f) {
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  return arena.execute(std::forward<F>(f));
}

// The covariance of a point's neighbourhood with its eigenvalues replaced by (1, 1, epsilon):
// a plane's shape whatever the sampling density (Segal et al., Sec. III-B).
Eigen::Matrix3d PlaneCovariance(const Points& pts, const std::size_t* idx, std::size_t n, double epsilon) {
  if (n < 5) return Eigen::Matrix3d::Identity();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) mean += pts[idx[k]];
  mean /= static_cast<double>(n);
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d d = pts[idx[k]] - mean;
    C += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(C / static_cast<double>(n));
  const Eigen::Vector3d values(epsilon, 1.0, 1.0);  // eigenvalues ascend: the normal first
  return es.eigenvectors() * values.asDiagonal() * es.eigenvectors().transpose();
}

struct Linearization {
  std::vector<std::int64_t> target_of;  ///< per source point: the target index, or -1
  geometry::Matrix6d H = geometry::Matrix6d::Zero();
  geometry::Vector6d b = geometry::Vector6d::Zero();
  double error = 0;
  double sq_distance = 0;  ///< Euclidean, of the correspondences
  std::size_t inliers = 0;

  void Join(const Linearization& o) {
    H += o.H;
    b += o.b;
    error += o.error;
    sq_distance += o.sq_distance;
    inliers += o.inliers;
  }
};

// H, b and the error of all correspondences at T (r = t - T s, J = dr/d(delta) = [-R, R s^]).
Linearization Linearize(const PreparedCloud& target, const PreparedCloud& source, const Eigen::Isometry3d& T, double max_corr) {
  const double max2 = max_corr * max_corr;
  const Eigen::Matrix3d R = T.linear();
  const Points& src = source.points();
  std::vector<std::int64_t> target_of(src.size(), -1);
  Linearization lin = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, src.size(), 256), Linearization{},
      [&](const tbb::blocked_range<std::size_t>& range, Linearization acc) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          const Eigen::Vector3d x = T * src[i];
          std::size_t j;
          double d2;
          if (!target.tree().Nearest(x, &j, &d2) || d2 > max2) continue;
          target_of[i] = static_cast<std::int64_t>(j);
          const Eigen::Matrix3d C = target.covariances()[j] + R * source.covariances()[i] * R.transpose();
          const Eigen::Matrix3d M = C.inverse();
          const Eigen::Vector3d r = target.points()[j] - x;
          Eigen::Matrix<double, 3, 6> J;
          J.leftCols<3>() = -R;
          J.rightCols<3>() = R * geometry::Hat(src[i]);
          const Eigen::Matrix<double, 6, 3> JtM = J.transpose() * M;
          acc.H += JtM * J;
          acc.b += JtM * r;
          acc.error += r.dot(M * r);
          acc.sq_distance += d2;
          ++acc.inliers;
        }
        return acc;
      },
      [](Linearization a, const Linearization& b) {
        a.Join(b);
        return a;
      },
      tbb::simple_partitioner());
  lin.target_of = std::move(target_of);
  return lin;
}

// The objective at T over the correspondences of `lin` (held fixed): what a Gauss-Newton step on
// them must lower.
double FixedError(const PreparedCloud& target, const PreparedCloud& source, const Eigen::Isometry3d& T, const Linearization& lin) {
  const Eigen::Matrix3d R = T.linear();
  const Points& src = source.points();
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, src.size(), 256), 0.0,
      [&](const tbb::blocked_range<std::size_t>& range, double acc) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          const std::int64_t j = lin.target_of[i];
          if (j < 0) continue;
          const Eigen::Matrix3d C = target.covariances()[j] + R * source.covariances()[i] * R.transpose();
          const Eigen::Vector3d r = target.points()[j] - T * src[i];
          acc += r.dot(C.ldlt().solve(r));
        }
        return acc;
      },
      [](double a, double b) { return a + b; }, tbb::simple_partitioner());
}

}  // namespace

PreparedCloud::PreparedCloud(Points points, double voxel_m, int neighbours, double plane_epsilon, int threads)
    : points_(VoxelDownsample(points, voxel_m)) {
  tree_ = std::make_unique<KdTree>(points_);
  covariances_.resize(points_.size());
  const std::size_t k = static_cast<std::size_t>(std::max(neighbours, 5));
  InArena(threads, [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points_.size(), 512), [&](const tbb::blocked_range<std::size_t>& range) {
      std::vector<std::size_t> idx(k);
      std::vector<double> d2(k);
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        const std::size_t n = tree_->Knn(points_[i], k, idx.data(), d2.data());
        covariances_[i] = PlaneCovariance(points_, idx.data(), n, plane_epsilon);
      }
    });
  });
}

RegistrationResult Align(const PreparedCloud& target, const PreparedCloud& source, const Eigen::Isometry3d& T_guess,
                         const GicpOptions& o) {
  RegistrationResult result;
  result.T_target_source = T_guess;
  if (target.size() < 6 || source.size() < 6) return result;
  InArena(o.threads, [&] {
    Eigen::Isometry3d T = T_guess;
    Linearization lin = Linearize(target, source, T, o.max_correspondence_m);
    double lambda = 1e-6;  // Levenberg damping, relative to the diagonal of H
    for (int it = 0; it < o.max_iterations; ++it) {
      result.iterations = it + 1;
      if (lin.inliers < 6) break;
      geometry::Matrix6d A = lin.H;
      A.diagonal() *= 1.0 + lambda;
      const geometry::Vector6d delta = A.ldlt().solve(-lin.b);
      if (!delta.allFinite()) break;
      const Eigen::Isometry3d T_new = T * geometry::Exp(delta);
      // A step is accepted when it lowers the objective over the current correspondences; then
      // the correspondences are searched again at the new pose (ICP's alternation).
      const bool small = delta.head<3>().norm() < o.translation_epsilon_m && delta.tail<3>().norm() < o.rotation_epsilon_rad;
      if (small || FixedError(target, source, T_new, lin) <= lin.error) {
        T = T_new;
        lin = Linearize(target, source, T, o.max_correspondence_m);
        lambda = std::max(lambda / 10.0, 1e-9);
        if (small) {
          result.converged = true;
          break;
        }
      } else {
        lambda *= 10.0;
        if (lambda > 1e6) {
          result.converged = true;  // no step lowers the error: a (local) minimum
          break;
        }
      }
    }
    result.T_target_source = T;
    result.inliers = lin.inliers;
    result.inlier_ratio = static_cast<double>(lin.inliers) / static_cast<double>(source.size());
    result.fitness = lin.inliers ? lin.sq_distance / static_cast<double>(lin.inliers) : 0.0;
    result.error = lin.error;
    // Scaled by the a posteriori variance factor, so the units follow the residuals.
    const double dof = 3.0 * static_cast<double>(lin.inliers) - 6.0;
    const double sigma2 = dof > 0 ? lin.error / dof : 1.0;
    result.information = lin.H / std::max(sigma2, 1e-12);
  });
  return result;
}

PreparedScan::PreparedScan(const Points& points, const GicpOptions& o)
    : fine_(points, o.voxel_m, o.covariance_neighbours, o.plane_epsilon, o.threads) {
  if (o.coarse_voxel_m > o.voxel_m) {
    coarse_ = std::make_unique<PreparedCloud>(points, o.coarse_voxel_m, o.covariance_neighbours, o.plane_epsilon, o.threads);
  }
}

RegistrationResult Align(const PreparedScan& target, const PreparedScan& source, const Eigen::Isometry3d& T_guess,
                         const GicpOptions& o) {
  Eigen::Isometry3d guess = T_guess;
  int coarse_iterations = 0;
  if (target.coarse() && source.coarse()) {
    GicpOptions coarse = o;
    coarse.max_correspondence_m = o.coarse_correspondence_m;
    coarse.translation_epsilon_m = 1e-3;
    coarse.rotation_epsilon_rad = 1e-3;
    const RegistrationResult r = Align(*target.coarse(), *source.coarse(), guess, coarse);
    coarse_iterations = r.iterations;
    if (r.inliers > 0) guess = r.T_target_source;
  }
  RegistrationResult r = Align(target.fine(), source.fine(), guess, o);
  r.iterations += coarse_iterations;
  return r;
}

RegistrationResult Register(const Points& target, const Points& source, const Eigen::Isometry3d& T_guess, const GicpOptions& o) {
  return Align(PreparedScan(target, o), PreparedScan(source, o), T_guess, o);
}

}  // namespace cairn::registration
