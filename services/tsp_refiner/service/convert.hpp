// tsp_refiner.Refine <-> cairn_refiner: the request checked (errors name the field), the local
// plan computed, the reply filled (path poses face along the path).
#pragma once

#include "cairn/planning.reflect.hpp"
#include "cairn/refiner/refiner.hpp"
#include "cairn/result.hpp"

namespace cairn::refiner_service {

constexpr std::uint32_t kMaxBudgetMs = 5000;
constexpr std::size_t kMaxVertices = 200000, kMaxWaypoints = 5000;

struct Call {
  refiner::RefineProblem problem;
  refiner::RefineOptions options;
};

Result<Call> FromRequest(const cairn_planning_RefineRequest& request);
void ToReply(const refiner::RefineResult& result, cairn_planning_RefineReply& reply);

}  // namespace cairn::refiner_service
