// g2o files with VERTEX_SE3:QUAT and EDGE_SE3:QUAT lines (translation, quaternion x y z w, the
// upper triangle of the 6x6 information row-major). Other lines are rejected, naming them. Priors
// and gravity edges are not written: the format has neither.
#pragma once

#include <string>

#include "cairn/pose_graph/pose_graph.hpp"
#include "cairn/result.hpp"

namespace cairn::pose_graph {

Result<PoseGraph> ReadG2o(const std::string& path);
Result<void> WriteG2o(const std::string& path, const PoseGraph& graph);

}  // namespace cairn::pose_graph
