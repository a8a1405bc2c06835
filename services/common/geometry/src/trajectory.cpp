#include "cairn/geometry/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <sstream>

#include <Eigen/SVD>

namespace cairn::geometry {

Result<Eigen::Isometry3d> ReadTransform(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the transform"};
  Eigen::Matrix4d M;
  std::string token;
  for (int k = 0; k < 16; ++k) {
    char* end = nullptr;
    if (!(in >> token) || (M(k / 4, k % 4) = std::strtod(token.c_str(), &end), *end != '\0')) {
      return Error{path + ": expected 16 numbers (a 4 x 4 matrix), value " + std::to_string(k + 1) + " is missing or not a number"};
    }
  }
  if (in >> token) return Error{path + ": more than 16 numbers"};
  if (!M.allFinite()) return Error{path + ": a value is not finite"};
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) return Error{path + ": the last row is not 0 0 0 1"};
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0) {
    return Error{path + ": the rotation part is not a rotation"};
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

Result<std::vector<Eigen::Isometry3d>> ReadKittiPoses(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the KITTI poses file"};
  std::vector<Eigen::Isometry3d> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ss(line);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    std::string token;
    for (int k = 0; k < 12; ++k) {
      char* end = nullptr;
      double x = 0;
      if (!(ss >> token) || (x = std::strtod(token.c_str(), &end), *end != '\0') || !std::isfinite(x)) {
        return Error{path + ":" + std::to_string(n) + ": expected 12 numbers (a 3x4 pose)"};
      }
      T.matrix()(k / 4, k % 4) = x;
    }
    if (ss >> token) return Error{path + ":" + std::to_string(n) + ": expected 12 numbers (a 3x4 pose), found more"};
    // KITTI's files hold R to about 1e-7 (printed to 9 digits); 1e-3 refuses what is no rotation.
    const Eigen::Matrix3d R = T.linear();
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || R.determinant() < 0) {
      return Error{path + ":" + std::to_string(n) + ": the 3x3 part is not a rotation"};
    }
    out.push_back(T);
  }
  if (out.empty()) return Error{path + ": no pose"};
  return out;
}

Result<Trajectory> ReadTum(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the trajectory"};
  Trajectory out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ss(line);
    double v[8];
    std::string token;
    for (double& x : v) {
      char* end = nullptr;
      if (!(ss >> token) || (x = std::strtod(token.c_str(), &end), *end != '\0')) {  // strtod also reads nan, inf
        return Error{path + ":" + std::to_string(n) + ": expected 8 numbers (t x y z qx qy qz qw)"};
      }
    }
    for (double x : v) {
      if (!std::isfinite(x)) return Error{path + ":" + std::to_string(n) + ": a value is not finite"};
    }
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) return Error{path + ":" + std::to_string(n) + ": quaternion is not unit length"};
    if (!out.empty() && v[0] <= out.back().t) {
      return Error{path + ":" + std::to_string(n) + ": timestamps must increase (" + std::to_string(v[0]) + ")"};
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    out.push_back({v[0], T});
  }
  return out;
}

Result<void> WriteTum(const std::string& path, const Trajectory& trajectory) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Error{path + ": cannot create the file"};
  for (const auto& p : trajectory) {
    const Eigen::Quaterniond q(p.T.linear());
    const Eigen::Vector3d t = p.T.translation();
    std::fprintf(f, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.t, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  }
  if (std::fclose(f) != 0) return Error{path + ": write failed"};
  return Ok();
}

Alignment Umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst, bool with_scale) {
  Alignment a;
  const std::size_t n = std::min(src.size(), dst.size());
  if (n < 3) return a;
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), md = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    ms += src[i];
    md += dst[i];
  }
  ms /= static_cast<double>(n);
  md /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var = 0;
  for (std::size_t i = 0; i < n; ++i) {
    cov += (dst[i] - md) * (src[i] - ms).transpose();
    var += (src[i] - ms).squaredNorm();
  }
  cov /= static_cast<double>(n);
  var /= static_cast<double>(n);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;  // a rotation, not a reflection
  a.R = svd.matrixU() * S * svd.matrixV().transpose();
  a.scale = with_scale && var > 0 ? (svd.singularValues().asDiagonal() * S).trace() / var : 1.0;
  a.t = md - a.scale * a.R * ms;
  a.valid = std::isfinite(a.R.sum()) && std::isfinite(a.t.sum());
  return a;
}

Result<AteResult> AbsoluteTrajectoryError(const Trajectory& ref, const Trajectory& est, double max_diff, bool align) {
  // evo's associate_trajectories: each stamp of the shorter trajectory to the nearest stamp of the
  // longer one, if within max_diff (both sorted: a merge walk finds the nearest).
  const bool est_longer = est.size() > ref.size();
  const Trajectory& shorter = est_longer ? ref : est;
  const Trajectory& longer = est_longer ? est : ref;
  std::vector<Eigen::Vector3d> p_ref, p_est;
  std::size_t j = 0;
  for (const auto& s : shorter) {
    while (j + 1 < longer.size() && std::abs(longer[j + 1].t - s.t) < std::abs(longer[j].t - s.t)) ++j;  // ties: the first, as np.argmin
    if (longer.empty() || std::abs(longer[j].t - s.t) > max_diff) continue;
    const Eigen::Vector3d a = s.T.translation(), b = longer[j].T.translation();
    p_ref.push_back(est_longer ? a : b);
    p_est.push_back(est_longer ? b : a);
  }
  AteResult r;
  r.pairs = p_ref.size();
  if (r.pairs < 3) {
    return Error{"only " + std::to_string(r.pairs) + " poses associate within " + std::to_string(max_diff) +
                 " s: are the timestamps of both files in the same clock?"};
  }
  if (align) {
    r.alignment = Umeyama(p_est, p_ref, false);
    if (!r.alignment.valid) return Error{"the trajectories cannot be aligned (degenerate)"};
  } else {
    r.alignment.valid = true;
  }
  std::vector<double> e(r.pairs);
  for (std::size_t i = 0; i < r.pairs; ++i) e[i] = (p_ref[i] - (r.alignment.R * p_est[i] + r.alignment.t)).norm();
  double sum = 0, sum2 = 0;
  for (double x : e) {
    sum += x;
    sum2 += x * x;
  }
  const double n = static_cast<double>(r.pairs);
  r.sse = sum2;
  r.mean = sum / n;
  r.rmse = std::sqrt(sum2 / n);
  r.std = std::sqrt(std::max(0.0, sum2 / n - r.mean * r.mean));  // population std, as numpy
  r.min = *std::min_element(e.begin(), e.end());
  r.max = *std::max_element(e.begin(), e.end());
  std::vector<double> sorted = e;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t m = sorted.size();
  r.median = m % 2 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
  return r;
}

}  // namespace cairn::geometry
