// cairn-allocator: stateless global task allocation (allocator.Allocate, the paper's Eq. 8-14).
// Every request carries its whole problem; instances can be restarted or replicated freely.
#include "cairn/mesh/stateless_main.hpp"
#include "convert.hpp"

int main(int argc, char** argv) {
  using cairn::mesh::Status;
  return cairn::mesh::StatelessServiceMain<cairn_planning_AllocateRequest, cairn_planning_AllocateReply>(
      argc, argv, "allocator", "MDVRP / mTSP task allocation", "Allocate",
      [](const cairn_planning_AllocateRequest& q, cairn_planning_AllocateReply& r) {
        auto call = cairn::allocator::FromRequest(q);
        if (!call) return Status::InvalidArgument(call.error());
        auto solution = cairn::mdvrp::Solve(call->problem, call->options);
        if (!solution) return Status::InvalidArgument(solution.error());
        cairn::allocator::ToReply(*call, *solution, r);
        return Status::Ok();
      });
}
