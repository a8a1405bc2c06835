// cairn-tsp-refiner: stateless loop-aware local planning (tsp_refiner.Refine, Eq. 21-22).
// Every request carries its whole problem (graph, occupancy, waypoints).
#include "cairn/mesh/stateless_main.hpp"
#include "convert.hpp"

int main(int argc, char** argv) {
  using cairn::mesh::Status;
  return cairn::mesh::StatelessServiceMain<cairn_planning_RefineRequest, cairn_planning_RefineReply>(
      argc, argv, "tsp_refiner", "TSP over V_info, FCL-checked, OMPL-smoothed local paths", "Refine",
      [](const cairn_planning_RefineRequest& q, cairn_planning_RefineReply& r) {
        auto call = cairn::refiner_service::FromRequest(q);
        if (!call) return Status::InvalidArgument(call.error());
        auto result = cairn::refiner::Refine(call->problem, call->options);
        if (!result) return Status::InvalidArgument(result.error());
        cairn::refiner_service::ToReply(*result, r);
        return Status::Ok();
      });
}
