// cairn-loop-selector: stateless cross-robot loop-closure selection (loop_selector.SelectLoops,
// Eq. 15-20, Algorithm 2). Every request carries its whole problem.
#include "cairn/mesh/stateless_main.hpp"
#include "convert.hpp"

int main(int argc, char** argv) {
  using cairn::mesh::Status;
  return cairn::mesh::StatelessServiceMain<cairn_planning_SelectLoopsRequest, cairn_planning_SelectLoopsReply>(
      argc, argv, "loop_selector", "uncertainty-driven loop-closure selection", "SelectLoops",
      [](const cairn_planning_SelectLoopsRequest& q, cairn_planning_SelectLoopsReply& r) {
        auto call = cairn::loop_selector_service::FromRequest(q);
        if (!call) return Status::InvalidArgument(call.error());
        if (auto ok = cairn::loop_selector_service::Serve(*call, r); !ok) return Status::InvalidArgument(ok.error());
        return Status::Ok();
      });
}
