#include "cairn/loop_selector/propagation.hpp"

namespace cairn::loop_selector {

StepJacobians PropagationJacobians(const geometry::Vector6d& omega) {
  return {geometry::Adjoint(geometry::Exp(-omega)), geometry::RightJacobian(omega)};
}

std::vector<PredictedPose> Propagate(const PredictedPose& start, const std::vector<geometry::Vector6d>& increments,
                                     const std::vector<geometry::Matrix6d>& noise) {
  std::vector<PredictedPose> out = {start};
  out.reserve(increments.size() + 1);
  for (std::size_t n = 0; n < increments.size(); ++n) {
    const StepJacobians J = PropagationJacobians(increments[n]);
    const geometry::Matrix6d& Q = noise.size() == 1 ? noise[0] : noise[n];
    PredictedPose next;
    next.T_world_body = out.back().T_world_body * geometry::Exp(increments[n]);
    next.covariance = J.F * out.back().covariance * J.F.transpose() + J.Phi * Q * J.Phi.transpose();
    next.covariance = 0.5 * (next.covariance + next.covariance.transpose());
    out.push_back(next);
  }
  return out;
}

}  // namespace cairn::loop_selector
