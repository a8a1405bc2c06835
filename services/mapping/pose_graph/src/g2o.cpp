#include "cairn/pose_graph/g2o.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace cairn::pose_graph {

Result<PoseGraph> ReadG2o(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the g2o file"};
  PoseGraph g;
  std::string line, tag;
  int n = 0;
  auto bad = [&](const std::string& why) { return Error{path + ":" + std::to_string(n) + ": " + why}; };
  while (std::getline(in, line)) {
    ++n;
    std::istringstream ss(line);
    if (!(ss >> tag) || tag[0] == '#') continue;
    if (tag == "VERTEX_SE3:QUAT") {
      long long id;
      double v[7];
      if (!(ss >> id)) return bad("vertex without an id");
      for (double& x : v) {
        if (!(ss >> x) || !std::isfinite(x)) return bad("vertex needs x y z qx qy qz qw");
      }
      if (id < 0) return bad("negative vertex id");
      const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
      if (q.norm() < 1e-6) return bad("zero quaternion");
      if (!g.nodes.emplace(static_cast<NodeId>(id), geometry::MakePose({v[0], v[1], v[2]}, q)).second) {
        return bad("vertex " + std::to_string(id) + " defined twice");
      }
    } else if (tag == "EDGE_SE3:QUAT") {
      long long a, b;
      double v[7], info[21];
      if (!(ss >> a >> b)) return bad("edge needs two vertex ids");
      for (double& x : v) {
        if (!(ss >> x) || !std::isfinite(x)) return bad("edge needs x y z qx qy qz qw");
      }
      for (double& x : info) {
        if (!(ss >> x) || !std::isfinite(x)) return bad("edge needs the 21 values of its information matrix");
      }
      Edge e;
      e.from = static_cast<NodeId>(a);
      e.to = static_cast<NodeId>(b);
      const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
      if (q.norm() < 1e-6) return bad("zero quaternion");
      e.T_from_to = geometry::MakePose({v[0], v[1], v[2]}, q);
      e.information = geometry::FromUpperTriangle(info);
      if (a < 0 || b < 0) return bad("negative vertex id");
      // Consecutive ids are the odometry chain (the convention of these benchmark files).
      e.kind = (b == a + 1) ? EdgeKind::kOdometry : EdgeKind::kLoop;
      if (std::string why = CheckEdge(e); !why.empty()) return bad(why);
      g.edges.push_back(e);
    } else {
      return bad("unsupported line '" + tag + "' (VERTEX_SE3:QUAT and EDGE_SE3:QUAT only)");
    }
  }
  for (const Edge& e : g.edges) {
    if (!g.nodes.count(e.from) || !g.nodes.count(e.to)) {
      return Error{path + ": edge " + std::to_string(e.from) + "-" + std::to_string(e.to) + " names an unknown vertex"};
    }
  }
  if (g.nodes.empty()) return Error{path + ": no vertices"};
  return g;
}

Result<void> WriteG2o(const std::string& path, const PoseGraph& g) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Error{path + ": cannot create the file"};
  auto pose = [&](const Eigen::Isometry3d& T) {
    const Eigen::Quaterniond q(T.linear());
    const Eigen::Vector3d t = T.translation();
    std::fprintf(f, " %.17g %.17g %.17g %.17g %.17g %.17g %.17g", t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  };
  for (const auto& [id, T] : g.nodes) {
    std::fprintf(f, "VERTEX_SE3:QUAT %llu", static_cast<unsigned long long>(id));
    pose(T);
    std::fprintf(f, "\n");
  }
  for (const Edge& e : g.edges) {
    if (e.from == e.to) continue;  // priors, gravity edges: these files have neither
    std::fprintf(f, "EDGE_SE3:QUAT %llu %llu", static_cast<unsigned long long>(e.from), static_cast<unsigned long long>(e.to));
    pose(e.T_from_to);
    double u[21];
    geometry::ToUpperTriangle(e.information, u);
    for (double x : u) std::fprintf(f, " %.17g", x);
    std::fprintf(f, "\n");
  }
  if (std::fclose(f) != 0) return Error{path + ": write failed"};
  return Ok();
}

}  // namespace cairn::pose_graph
