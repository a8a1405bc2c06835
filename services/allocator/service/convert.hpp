// allocator.Allocate <-> cairn_mdvrp: the request checked field by field (the error names the
// field), the problem built, the solution written back.
#pragma once

#include "cairn/mdvrp/mdvrp.hpp"
#include "cairn/planning.reflect.hpp"
#include "cairn/result.hpp"

namespace cairn::allocator {

constexpr std::uint32_t kMaxBudgetMs = 10000;
constexpr std::uint32_t kMaxNodes = 2000;  ///< robots + tasks (construction is quadratic in the tasks)
constexpr std::uint32_t kMaxRobots = 64;
constexpr double kMaxCoordinate = 1e7, kMaxCost = 1e9;

struct Call {
  mdvrp::Problem problem;
  mdvrp::Options options;
  std::uint32_t robots = 0;  ///< depots are nodes 0..robots-1, task t is node robots + t
};

Result<Call> FromRequest(const cairn_planning_AllocateRequest& request);
void ToReply(const Call& call, const mdvrp::Solution& solution, cairn_planning_AllocateReply& reply);

}  // namespace cairn::allocator
