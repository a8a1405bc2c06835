// The exploration tick's planners over the mesh: explore::Planners as RPCs to the stateless
// allocator, loop_selector and tsp_refiner services (planning.idl), and the conversions to their
// requests and from their replies (tested against the services' own conversions, without DDS).
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "cairn/explore/explorer.hpp"
#include "cairn/mesh/rpc.hpp"
#include "cairn/planning.reflect.hpp"

namespace cairn::mapping_service {

Result<void> ToRequest(const mdvrp::Problem& problem, const mdvrp::Options& options, const std::vector<std::string>& robots,
                       cairn_planning_AllocateRequest& request);
/// Routes back as task nodes (robots + task index), as the core gives them.
Result<mdvrp::Solution> FromReply(const cairn_planning_AllocateReply& reply, const mdvrp::Problem& problem);

Result<void> ToRequest(const explore::LoopQuery& query, cairn_planning_SelectLoopsRequest& request);
Result<loop_selector::Selection> FromReply(const cairn_planning_SelectLoopsReply& reply, const explore::LoopQuery& query);

/// budget_ms carries repair_ms (the service gives 40 % of a budget to repairs).
Result<void> ToRequest(const std::string& robot, const refiner::RefineProblem& problem, const refiner::RefineOptions& options,
                       cairn_planning_RefineRequest& request);
Result<refiner::RefineResult> FromReply(const cairn_planning_RefineReply& reply);

class RpcPlanners final : public explore::Planners {
 public:
  struct Instances {
    std::string allocator, loop_selector, refiner;  ///< service instance names
  };
  RpcPlanners(mesh::Participant& participant, std::string robot, Instances instances, std::chrono::milliseconds timeout);

  Result<mdvrp::Solution> Allocate(const mdvrp::Problem& problem, const mdvrp::Options& options, const std::vector<std::string>& robots) override;
  Result<loop_selector::Selection> SelectLoops(const explore::LoopQuery& query) override;
  Result<refiner::RefineResult> Refine(const refiner::RefineProblem& problem, const refiner::RefineOptions& options) override;

 private:
  mesh::RpcClient& Client(std::unique_ptr<mesh::RpcClient>& client, const std::string& instance);

  mesh::Participant& participant_;
  std::string robot_;
  Instances instances_;
  std::chrono::milliseconds timeout_;
  std::unique_ptr<mesh::RpcClient> allocator_, selector_, refiner_;
};

}  // namespace cairn::mapping_service
