// loop_selector.SelectLoops <-> cairn_loop_selector: the request checked (errors name the field),
// the segment propagated (Eq. 15-18), Algorithm 2 run, the reply filled.
#pragma once

#include <string>
#include <vector>

#include "cairn/loop_selector/selector.hpp"
#include "cairn/planning.reflect.hpp"
#include "cairn/result.hpp"

namespace cairn::loop_selector_service {

constexpr std::size_t kMaxIncrements = 10000, kMaxPeers = 100000;

struct Call {
  std::vector<loop_selector::PredictedPose> predicted;
  std::vector<loop_selector::PeerKeyframe> peers;
  std::vector<std::string> robot_names;  ///< PeerKeyframe::robot indexes this
  std::vector<loop_selector::RecentLoop> recent;
  std::vector<Eigen::Vector3d> global_path;
  loop_selector::Region region;
  loop_selector::SelectorOptions options;
  double now_s = 0;
};

Result<Call> FromRequest(const cairn_planning_SelectLoopsRequest& request);
/// Runs the selection and fills the reply; an error names what the core refused.
Result<void> Serve(const Call& call, cairn_planning_SelectLoopsReply& reply);

}  // namespace cairn::loop_selector_service
