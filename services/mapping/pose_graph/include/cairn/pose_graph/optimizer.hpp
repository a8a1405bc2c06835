// Pose-graph optimization: chordal initialization (rotations by the chordal relaxation, then
// translations, each a sparse linear least-squares problem), then Ceres on SE(3) with the
// quaternion manifold and full information matrices, an optional robust loss on loop closures,
// and the gauge fixed per connected component. Optionally graduated non-convexity with a
// truncated least squares loss (GNC-TLS, Yang et al., RA-L 2020) rejects outlier loop closures.
//
// Gauge: a component's nodes with a kPrior edge stay where they are; a component without one
// keeps its smallest node id fixed. Gravity edges (kGravity) hold a node's tilt to what gravity
// shows, a cost on its rotation alone that neither joins nodes nor fixes the gauge (the yaw and
// position stay free).
#pragma once

#include <map>
#include <set>
#include <vector>

#include "cairn/pose_graph/consistency.hpp"
#include "cairn/pose_graph/pose_graph.hpp"
#include "cairn/result.hpp"

namespace cairn::pose_graph {

enum class Objective {
  kInformation,  ///< full 6x6 information on (translation, 2 vec(dq)): the estimator's cost
  kSeSync,       ///< then refined on SE-Sync's isotropic chordal objective (to compare with its optima)
};

/// How loop closures that disagree with the rest are found and dropped.
enum class OutlierRejection {
  kNone,
  kPcm,     ///< pairwise consistency maximization before the solve (no extra solves; the default)
  kGnc,     ///< graduated non-convexity with TLS during the solve (many solves)
  kPcmGnc,  ///< both
};

struct OptimizeOptions {
  Objective objective = Objective::kInformation;
  bool chordal_initialization = true;  ///< one-shot only: else start from the graph's own poses
  int max_iterations = 100;            ///< Levenberg-Marquardt iterations per solve
  double function_tolerance = 1e-8;    ///< relative cost decrease that ends a solve
  /// Levenberg-Marquardt's first trust-region radius (Ceres damps J'J by its diagonal over this).
  /// Ceres' default, 1e4, damps a long chain's bending modes, whose eigenvalues lie near the
  /// diagonal's over the chain's length squared: a warm-started team graph (1600 keyframes) took
  /// 10 iterations after one new loop where Gauss-Newton needs 2, the radius tripling each time.
  /// This large a radius starts as Gauss-Newton; a step that fails still shrinks it.
  double initial_trust_region_radius = 1e12;
  double loop_huber = 0;               ///< Huber on loop closures at this whitened residual norm; 0 = none
  OutlierRejection outliers = OutlierRejection::kNone;
  ConsistencyOptions pcm;              ///< for kPcm, kPcmGnc
  double outlier_chi2 = 16.81;         ///< GNC's TLS threshold on |r|^2: chi-square(6 dof) at 0.99
  int threads = 1;
};

struct OptimizeResult {
  std::map<NodeId, Eigen::Isometry3d> poses;  ///< every node of the graph (T_world_node)
  double initial_cost = 0;       ///< 1/2 sum of squared whitened residuals of the input poses (all edges)
  double final_cost = 0;         ///< the same at the solution, over the edges kept
  double initial_sesync = 0;     ///< SE-Sync objective of the input poses
  double final_sesync = 0;       ///< ... and of the solution (all edges, rejected ones included)
  int iterations = 0;            ///< Levenberg-Marquardt iterations, all solves together
  bool converged = false;
  double seconds = 0;
  double init_seconds = 0;
  std::size_t solved_nodes = 0;       ///< nodes whose poses were free in this solve
  std::vector<std::size_t> rejected;  ///< indices of loop edges found to be outliers, ascending
};

/// Initial rotations and translations from the chordal relaxation (the gauge as above).
std::map<NodeId, Eigen::Isometry3d> ChordalInitialization(const PoseGraph& graph);

/// Solves the whole graph; an error names the first invalid node or edge.
Result<OptimizeResult> Optimize(const PoseGraph& graph, const OptimizeOptions& options = {});

/// A pose graph that grows: nodes and edges arrive (keyframes, loop closures, other robots'
/// subgraphs) and each Optimize re-solves only the connected components they touched, warm
/// started from the last estimate. When an edge first joins two components, the one that is
/// free to move (no prior, else the larger anchor id) is carried rigidly onto the other by that
/// edge, so the warm start is already aligned. Not thread-safe.
class IncrementalOptimizer {
 public:
  explicit IncrementalOptimizer(OptimizeOptions options = {});

  /// A new node at its initial guess; an error for a known id or an invalid pose.
  Result<void> AddNode(NodeId id, const Eigen::Isometry3d& T_world_node);
  /// A new edge between known nodes; returns its index.
  Result<std::size_t> AddEdge(const Edge& edge);
  /// Re-solves the components touched since the last call (nothing to do: an empty result).
  OptimizeResult Optimize();

  const PoseGraph& graph() const { return graph_; }  ///< nodes hold the current estimate
  bool rejected(std::size_t edge) const { return rejected_.count(edge) != 0; }
  std::size_t rejected_count() const { return rejected_.size(); }

 private:
  NodeId Find(NodeId id);

  OptimizeOptions options_;
  PoseGraph graph_;
  std::map<NodeId, NodeId> parent_;                  ///< union-find over nodes
  std::map<NodeId, std::vector<NodeId>> members_;    ///< root -> nodes of its component
  std::set<NodeId> priors_;                          ///< nodes held fixed
  std::set<NodeId> dirty_;                           ///< roots of components to re-solve
  std::set<std::size_t> rejected_;
};

}  // namespace cairn::pose_graph
