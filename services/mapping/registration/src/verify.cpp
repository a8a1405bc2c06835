#include "cairn/registration/verify.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace cairn::registration {
namespace {

__attribute__((format(printf, 1, 2))) std::string Format(const char* fmt, ...) {
  char buf[128];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

LoopVerdict Refuse(LoopVerdict v, Gate gate, std::string reason) {
  v.accepted = false;
  v.failed = gate;
  v.reason = std::move(reason);
  return v;
}

// Gates 2-4 on one registration; empty when it passes.
std::optional<std::pair<Gate, std::string>> CheckRegistration(const RegistrationResult& r, const VerificationOptions& o,
                                                              const char* direction) {
  const std::string dir = direction;
  if (!r.converged) return std::pair{Gate::kConverged, dir + " GICP did not converge (" + std::to_string(r.iterations) + " iterations)"};
  if (!(r.inlier_ratio >= o.min_inlier_ratio)) {
    return std::pair{Gate::kInliers, dir + Format(" inlier ratio %.2f < %.2f", r.inlier_ratio, o.min_inlier_ratio)};
  }
  if (!(r.fitness <= o.max_fitness_m2)) {
    return std::pair{Gate::kFitness, dir + Format(" fitness %.3f m^2 > %.3f m^2", r.fitness, o.max_fitness_m2)};
  }
  return std::nullopt;
}

}  // namespace

const char* GateName(Gate g) {
  switch (g) {
    case Gate::kNone: return "none";
    case Gate::kDescriptor: return "descriptor";
    case Gate::kConverged: return "converged";
    case Gate::kInliers: return "inliers";
    case Gate::kFitness: return "fitness";
    case Gate::kBidirectional: return "bidirectional";
    case Gate::kOdometry: return "odometry";
  }
  return "?";
}

LoopVerdict VerifyLoop(const PreparedScan& target, const PreparedScan& source, const LoopCandidate& c, const GicpOptions& gicp,
                       const VerificationOptions& o) {
  LoopVerdict v;
  // 1. Descriptor similarity (NaN refuses).
  if (!(c.descriptor_distance <= o.max_descriptor_distance)) {
    return Refuse(v, Gate::kDescriptor, Format("descriptor distance %.3f > %.3f", c.descriptor_distance, o.max_descriptor_distance));
  }
  if (source.fine().size() < 6) return Refuse(v, Gate::kConverged, "source scan has too few points to register");
  if (target.fine().size() < 6) return Refuse(v, Gate::kConverged, "target scan has too few points to register");
  // 2-4. Forward registration.
  v.forward = Align(target, source, c.T_guess, gicp);
  if (auto bad = CheckRegistration(v.forward, o, "forward")) return Refuse(v, bad->first, bad->second);
  // 5. Backward registration from the inverse guess, independently of the forward result.
  if (o.bidirectional) {
    v.backward = Align(source, target, c.T_guess.inverse(), gicp);
    if (auto bad = CheckRegistration(*v.backward, o, "backward")) return Refuse(v, bad->first, bad->second);
    const geometry::Vector6d d = geometry::Log(v.forward.T_target_source * v.backward->T_target_source);
    v.disagreement_m = d.head<3>().norm();
    v.disagreement_deg = d.tail<3>().norm() * 180 / M_PI;
    if (v.disagreement_m > o.max_disagreement_m || v.disagreement_deg > o.max_disagreement_deg) {
      return Refuse(v, Gate::kBidirectional,
                    Format("forward and backward GICP disagree by %.3f m, %.2f deg", v.disagreement_m, v.disagreement_deg));
    }
  }
  // 6. Agreement with the predicted relative pose: e = Log(T_pred^-1 T_loop), covariance of the
  // prediction plus that of the measurement.
  if (c.prediction) {
    const geometry::Vector6d e = geometry::Log(c.prediction->T_target_source.inverse() * v.forward.T_target_source);
    geometry::Matrix6d S = c.prediction->covariance;
    const Eigen::LDLT<geometry::Matrix6d> info(v.forward.information);
    if (info.info() == Eigen::Success && info.isPositive() && v.forward.information.determinant() > 0) {
      S += v.forward.information.inverse();
    }
    const Eigen::LDLT<geometry::Matrix6d> ldlt(S);
    v.odometry_chi2 = (ldlt.info() == Eigen::Success && ldlt.isPositive()) ? e.dot(ldlt.solve(e)) : INFINITY;
    if (!(v.odometry_chi2 <= o.max_odometry_chi2)) {
      return Refuse(v, Gate::kOdometry,
                    Format("loop disagrees with the predicted relative pose: chi2 %.1f > %.1f", v.odometry_chi2, o.max_odometry_chi2));
    }
  }
  v.accepted = true;
  return v;
}

}  // namespace cairn::registration
