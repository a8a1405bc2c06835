#include "cairn/pose_graph/optimizer.hpp"

#include <ceres/ceres.h>

#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <unordered_map>
#include <utility>

#include "cairn/pose_graph/between.hpp"

namespace cairn::pose_graph {
namespace {

using Steady = std::chrono::steady_clock;
constexpr double kCeresDefaultRadius = 1e4;  ///< ceres::Solver::Options' initial_trust_region_radius

// The between factor (between.hpp) for Ceres, with its Jacobians in closed form. Automatic
// differentiation (14 dual numbers through two quaternion products) gave the same costs and
// iterations with solves 5-45 % slower (cairn pgo on 7 mapper graphs and 3 benchmark files).
class BetweenCost final : public ceres::SizedCostFunction<6, 3, 4, 3, 4> {
 public:
  BetweenCost(const Eigen::Isometry3d& T_ab, const geometry::Matrix6d& information) : residual_(T_ab, information) {}

  bool Evaluate(double const* const* x, double* r, double** jacobians) const override {
    using RowMajor63 = Eigen::Matrix<double, 6, 3, Eigen::RowMajor>;
    using RowMajor64 = Eigen::Matrix<double, 6, 4, Eigen::RowMajor>;
    const Eigen::Map<const Eigen::Vector3d> pa(x[0]), pb(x[2]);
    const Eigen::Map<const Eigen::Quaterniond> qa(x[1]), qb(x[3]);
    Eigen::Map<Eigen::Matrix<double, 6, 1>> out(r);
    if (!jacobians) {
      out = residual_(pa, qa, pb, qb);
      return true;
    }
    BetweenJacobians J;
    out = residual_(pa, qa, pb, qb, &J);
    if (jacobians[0]) Eigen::Map<RowMajor63>{jacobians[0]} = J.pa;
    if (jacobians[1]) Eigen::Map<RowMajor64>{jacobians[1]} = J.qa;
    if (jacobians[2]) Eigen::Map<RowMajor63>{jacobians[2]} = J.pb;
    if (jacobians[3]) Eigen::Map<RowMajor64>{jacobians[3]} = J.qb;
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Isometry3d& T_ab, const geometry::Matrix6d& info) { return new BetweenCost(T_ab, info); }

 private:
  BetweenResidual residual_;
};

// A gravity edge's residual: the world's up in the node's frame against the edge's,
//   r = sqrt(w) (q^-1 e_z - u),
// whose norm is the tilt error in radians while it is small (its component along u is of second
// order); the node's yaw and position do not enter.
struct GravityCost {
  explicit GravityCost(const Edge& e) : u(GravityUp(e)), s(std::sqrt(e.information(3, 3))) {}

  template <class T>
  bool operator()(const T* q_, T* r_) const {
    Eigen::Map<const Eigen::Quaternion<T>> q(q_);
    const Eigen::Matrix<T, 3, 1> up = q.conjugate() * Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1));
    for (int i = 0; i < 3; ++i) r_[i] = T(s) * (up(i) - T(u(i)));
    return true;
  }

  static ceres::CostFunction* Create(const Edge& e) {
    return new ceres::AutoDiffCostFunction<GravityCost, 3, 4>(new GravityCost(e));
  }

  Eigen::Vector3d u;
  double s;
};

// The SE-Sync objective's terms as a residual: sqrt(kappa) vec(R_j - R_i R_ij) (9) and
// sqrt(tau) (t_j - t_i - R_i t_ij) (3), so that 2 x Ceres' cost equals the SE-Sync objective.
struct ChordalCost {
  ChordalCost(const Eigen::Isometry3d& T_ab, double kappa, double tau)
      : R_ab(T_ab.linear()), t_ab(T_ab.translation()), sk(std::sqrt(kappa)), st(std::sqrt(tau)) {}

  template <class T>
  bool operator()(const T* pa_, const T* qa_, const T* pb_, const T* qb_, T* r_) const {
    Eigen::Map<const Eigen::Matrix<T, 3, 1>> pa(pa_), pb(pb_);
    Eigen::Map<const Eigen::Quaternion<T>> qa(qa_), qb(qb_);
    const Eigen::Matrix<T, 3, 3> Ra = qa.toRotationMatrix(), Rb = qb.toRotationMatrix();
    const Eigen::Matrix<T, 3, 3> dR = Rb - Ra * R_ab.template cast<T>();
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) r_[3 * c + r] = T(sk) * dR(r, c);
    }
    const Eigen::Matrix<T, 3, 1> dt = pb - pa - Ra * t_ab.template cast<T>();
    for (int i = 0; i < 3; ++i) r_[9 + i] = T(st) * dt(i);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Isometry3d& T_ab, const geometry::Matrix6d& info) {
    double kappa, tau;
    SeSyncWeights(info, &kappa, &tau);
    return new ceres::AutoDiffCostFunction<ChordalCost, 12, 3, 4, 3, 4>(new ChordalCost(T_ab, kappa, tau));
  }

  Eigen::Matrix3d R_ab;
  Eigen::Vector3d t_ab;
  double sk, st;
};

Eigen::Matrix3d ProjectToSO3(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  return svd.matrixU() * S * svd.matrixV().transpose();
}

// The nodes held fixed: each component's priors, else its smallest id.
std::set<NodeId> GaugeNodes(const PoseGraph& graph) {
  std::set<NodeId> priors, out;
  for (const Edge& e : graph.edges) {
    if (e.kind == EdgeKind::kPrior) priors.insert(e.from);
  }
  for (const auto& comp : graph.Components()) {
    bool any = false;
    for (NodeId id : comp) {
      if (priors.count(id)) {
        out.insert(id);
        any = true;
      }
    }
    if (!any) out.insert(comp.front());
  }
  return out;
}

// 1/2 r^T r of one edge's whitened residual at poses a, b (the Ceres cost of a BetweenCost, of a
// GravityCost for a gravity edge at a).
double EdgeCost(const Edge& e, const Eigen::Isometry3d& Ta, const Eigen::Isometry3d& Tb) {
  if (e.kind == EdgeKind::kGravity) {
    const GravityCost cost(e);
    const Eigen::Quaterniond qa(Ta.linear());
    Eigen::Vector3d r;
    cost(qa.coeffs().data(), r.data());
    return 0.5 * r.squaredNorm();
  }
  const BetweenResidual residual(e.T_from_to, e.information);
  return 0.5 * residual(Ta.translation(), Eigen::Quaterniond(Ta.linear()), Tb.translation(), Eigen::Quaterniond(Tb.linear())).squaredNorm();
}

double GraphCost(const PoseGraph& graph, const std::map<NodeId, Eigen::Isometry3d>& poses) {
  double c = 0;
  for (const Edge& e : graph.edges) {
    if (e.kind != EdgeKind::kPrior) c += EdgeCost(e, poses.at(e.from), poses.at(e.to));
  }
  return c;
}

struct SolveStats {
  double final_cost = 0;
  int iterations = 0;
  bool converged = false;
  std::size_t free_nodes = 0;
  std::vector<std::size_t> rejected;
};

// Solves the edges `edge_ids` of `graph` for the poses in `poses` (the start; the solution on
// return), holding the nodes in `fixed`.
SolveStats Solve(const PoseGraph& graph, const std::vector<std::size_t>& edge_ids, const std::set<NodeId>& fixed,
                 const OptimizeOptions& options, std::map<NodeId, Eigen::Isometry3d>& poses) {
  SolveStats stats;
  std::unordered_map<NodeId, std::size_t> slot;
  std::vector<NodeId> ids;
  for (std::size_t i : edge_ids) {
    for (NodeId id : {graph.edges[i].from, graph.edges[i].to}) {
      if (slot.emplace(id, ids.size()).second) ids.push_back(id);
    }
  }
  if (ids.empty()) {
    stats.converged = true;
    return stats;
  }
  stats.free_nodes = static_cast<std::size_t>(std::count_if(ids.begin(), ids.end(), [&](NodeId id) { return !fixed.count(id); }));
  // Parameters: position and quaternion (x, y, z, w) per node; Ceres holds pointers into these.
  std::vector<std::array<double, 3>> p(ids.size());
  std::vector<std::array<double, 4>> q(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const Eigen::Isometry3d& S = poses.at(ids[k]);
    const Eigen::Quaterniond qq(S.linear());
    p[k] = {S.translation().x(), S.translation().y(), S.translation().z()};
    q[k] = {qq.x(), qq.y(), qq.z(), qq.w()};
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.num_threads = options.threads;
  so.logging_type = ceres::SILENT;

  auto make_problem = [&](ceres::Problem& problem) {
    for (std::size_t k = 0; k < ids.size(); ++k) {
      problem.AddParameterBlock(p[k].data(), 3);
      problem.AddParameterBlock(q[k].data(), 4, new ceres::EigenQuaternionManifold);
      if (fixed.count(ids[k])) {
        problem.SetParameterBlockConstant(p[k].data());
        problem.SetParameterBlockConstant(q[k].data());
      }
    }
  };
  auto solve = [&](ceres::Problem& problem, int max_iterations, double radius) {
    so.max_num_iterations = max_iterations;
    so.initial_trust_region_radius = radius;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    stats.iterations += std::max(0, static_cast<int>(summary.iterations.size()) - 1);
    stats.converged = summary.termination_type == ceres::CONVERGENCE;
    stats.final_cost = summary.final_cost;
  };
  // A gravity edge's cost, the same in either objective (SE-Sync has none of its own).
  const auto add_gravity = [&](ceres::Problem& problem, const Edge& e, std::size_t a) {
    problem.AddResidualBlock(GravityCost::Create(e), nullptr, q[a].data());
  };
  auto huber = [&]() -> ceres::LossFunction* { return options.loop_huber > 0 ? new ceres::HuberLoss(options.loop_huber) : nullptr; };

  std::vector<bool> kept(graph.edges.size(), false);
  const bool gnc = options.outliers == OutlierRejection::kGnc || options.outliers == OutlierRejection::kPcmGnc;
  {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    make_problem(problem);
    std::vector<std::pair<std::size_t, ceres::ResidualBlockId>> loops;  // edge index, block
    std::vector<ceres::LossFunctionWrapper*> loop_losses;
    for (std::size_t i : edge_ids) {
      const Edge& e = graph.edges[i];
      const std::size_t a = slot.at(e.from), b = slot.at(e.to);
      kept[i] = true;
      ceres::LossFunctionWrapper* wrapper = nullptr;
      if (e.kind == EdgeKind::kLoop && (options.loop_huber > 0 || gnc)) {
        wrapper = new ceres::LossFunctionWrapper(new ceres::ScaledLoss(huber(), 1.0, ceres::TAKE_OWNERSHIP), ceres::TAKE_OWNERSHIP);
      }
      if (e.kind == EdgeKind::kGravity) {
        add_gravity(problem, e, a);
        continue;
      }
      const ceres::ResidualBlockId block = problem.AddResidualBlock(BetweenCost::Create(e.T_from_to, e.information), wrapper,
                                                                     p[a].data(), q[a].data(), p[b].data(), q[b].data());
      if (e.kind == EdgeKind::kLoop) {
        loops.emplace_back(i, block);
        loop_losses.push_back(wrapper);
      }
    }
    solve(problem, options.max_iterations, options.initial_trust_region_radius);

    if (gnc && !loops.empty()) {
      // GNC-TLS: weights w_i in [0, 1] on the loop closures; the surrogate starts convex (mu
      // small) and becomes the truncated quadratic as mu grows (Yang et al., Eq. 14 and Prop. 5).
      const double c2 = options.outlier_chi2;
      auto squared_residual = [&](ceres::ResidualBlockId block) {
        double cost = 0;
        problem.EvaluateResidualBlockAssumingParametersUnchanged(block, false, &cost, nullptr, nullptr);
        return 2.0 * cost;  // Ceres' cost before the loss is 1/2 |r|^2
      };
      double max_r2 = 0;
      for (const auto& [edge, block] : loops) max_r2 = std::max(max_r2, squared_residual(block));
      std::vector<double> w(loops.size(), 1.0);
      if (max_r2 > c2) {
        double mu = c2 / (2 * max_r2 - c2);
        for (int round = 0; round < 100 && mu < 1e6; ++round) {
          bool changed = false;
          for (std::size_t i = 0; i < loops.size(); ++i) {
            const double r2 = squared_residual(loops[i].second);
            double wi;
            if (r2 >= (mu + 1) / mu * c2) {
              wi = 0;
            } else if (r2 <= mu / (mu + 1) * c2) {
              wi = 1;
            } else {
              wi = std::sqrt(c2 * mu * (mu + 1) / r2) - mu;
            }
            changed = changed || std::abs(wi - w[i]) > 1e-3;
            w[i] = wi;
            loop_losses[i]->Reset(new ceres::ScaledLoss(huber(), std::max(wi, 1e-9), ceres::TAKE_OWNERSHIP), ceres::TAKE_OWNERSHIP);
          }
          // Each round moves on from the last weights' solution, damped as Ceres damps by default:
          // with Gauss-Newton steps (the large first radius) a round jumps to a basin the weights
          // of the next do not lead out of (in the Outliers test, seed 7: an ATE of 16.2 m against
          // 0.50 m without false loops, 57 loops rejected where 35 were false).
          solve(problem, 20, kCeresDefaultRadius);
          const bool binary = std::all_of(w.begin(), w.end(), [](double x) { return x < 1e-3 || x > 1 - 1e-3; });
          if (binary && !changed) break;
          mu *= 1.4;
        }
      }
      for (std::size_t i = 0; i < loops.size(); ++i) {
        if (w[i] < 0.5) {
          stats.rejected.push_back(loops[i].first);
          kept[loops[i].first] = false;
          problem.RemoveResidualBlock(loops[i].second);
        } else {
          loop_losses[i]->Reset(huber(), ceres::TAKE_OWNERSHIP);
        }
      }
      if (!stats.rejected.empty() || max_r2 > c2) solve(problem, options.max_iterations, options.initial_trust_region_radius);
    }
  }

  if (options.objective == Objective::kSeSync) {
    ceres::Problem problem;
    make_problem(problem);
    for (std::size_t i : edge_ids) {
      if (!kept[i]) continue;
      const Edge& e = graph.edges[i];
      const std::size_t a = slot.at(e.from), b = slot.at(e.to);
      if (e.kind == EdgeKind::kGravity) {
        add_gravity(problem, e, a);
        continue;
      }
      problem.AddResidualBlock(ChordalCost::Create(e.T_from_to, e.information), nullptr, p[a].data(), q[a].data(), p[b].data(),
                               q[b].data());
    }
    solve(problem, options.max_iterations, options.initial_trust_region_radius);
  }

  for (std::size_t k = 0; k < ids.size(); ++k) {
    poses[ids[k]] = geometry::MakePose({p[k][0], p[k][1], p[k][2]}, Eigen::Quaterniond(q[k][3], q[k][0], q[k][1], q[k][2]));
  }
  if (options.objective == Objective::kSeSync) {
    // Report the estimator's cost at the refined poses, like the information-only path.
    stats.final_cost = 0;
    for (std::size_t i : edge_ids) {
      if (kept[i]) stats.final_cost += EdgeCost(graph.edges[i], poses.at(graph.edges[i].from), poses.at(graph.edges[i].to));
    }
  }
  return stats;
}

// PCM on the graph's loops when asked: drops the inconsistent ones from `edge_ids`, returns them.
std::vector<std::size_t> PcmFilter(const PoseGraph& graph, const OptimizeOptions& options, std::vector<std::size_t>& edge_ids) {
  if (options.outliers != OutlierRejection::kPcm && options.outliers != OutlierRejection::kPcmGnc) return {};
  const ConsistencyResult c = ConsistentLoops(graph, options.pcm);
  std::vector<std::size_t> dropped;
  std::vector<std::size_t> kept_ids;
  for (std::size_t i : edge_ids) {
    (std::binary_search(c.rejected.begin(), c.rejected.end(), i) ? dropped : kept_ids).push_back(i);
  }
  edge_ids = std::move(kept_ids);
  return dropped;
}

std::vector<std::size_t> Merge(std::vector<std::size_t> a, const std::vector<std::size_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  std::sort(a.begin(), a.end());
  return a;
}

}  // namespace

std::map<NodeId, Eigen::Isometry3d> ChordalInitialization(const PoseGraph& graph) {
  std::map<NodeId, Eigen::Isometry3d> out = graph.nodes;
  std::unordered_map<NodeId, int> index;
  std::vector<NodeId> free_ids;
  const std::set<NodeId> anchors = GaugeNodes(graph);
  for (const auto& [id, T] : graph.nodes) {
    if (!anchors.count(id)) {
      index[id] = static_cast<int>(free_ids.size());
      free_ids.push_back(id);
    }
  }
  const int n = static_cast<int>(free_ids.size());
  if (n == 0) return out;

  // Rotations: per row r of R, the unknowns y_i = R_i(r, :)^T solve y_j - R_ij^T y_i = 0 for
  // every edge, weighted by kappa; the three rows share the normal matrix (3n x 3n).
  {
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(3 * n, 3);
    auto add_block = [&](int bi, int bj, const Eigen::Matrix3d& B) {
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          if (B(r, c) != 0) trip.emplace_back(3 * bi + r, 3 * bj + c, B(r, c));
        }
      }
    };
    for (const Edge& e : graph.edges) {
      if (e.kind == EdgeKind::kPrior || e.from == e.to) continue;
      double kappa, tau;
      SeSyncWeights(e.information, &kappa, &tau);
      const Eigen::Matrix3d M = e.T_from_to.linear().transpose();  // residual y_j - M y_i
      const auto ii = index.find(e.from), jj = index.find(e.to);
      const bool fi = ii == index.end(), fj = jj == index.end();
      if (!fj) add_block(jj->second, jj->second, kappa * Eigen::Matrix3d::Identity());
      if (!fi) add_block(ii->second, ii->second, kappa * Eigen::Matrix3d::Identity());
      if (!fi && !fj) {
        add_block(jj->second, ii->second, -kappa * M);
        add_block(ii->second, jj->second, -kappa * M.transpose());
      } else if (!fj) {
        // y_i known: rows of R_i (anchor). Residual y_j - M y_i -> rhs_j += kappa M y_i.
        const Eigen::Matrix3d Ri = out.at(e.from).linear();
        for (int r = 0; r < 3; ++r) rhs.block<3, 1>(3 * jj->second, r) += kappa * M * Ri.row(r).transpose();
      } else if (!fi) {
        const Eigen::Matrix3d Rj = out.at(e.to).linear();
        for (int r = 0; r < 3; ++r) rhs.block<3, 1>(3 * ii->second, r) += kappa * M.transpose() * Rj.row(r).transpose();
      }
    }
    Eigen::SparseMatrix<double> H(3 * n, 3 * n);
    H.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
    if (ldlt.info() == Eigen::Success) {
      const Eigen::MatrixXd Y = ldlt.solve(rhs);
      for (int k = 0; k < n; ++k) {
        Eigen::Matrix3d R;
        for (int r = 0; r < 3; ++r) R.row(r) = Y.block<3, 1>(3 * k, r).transpose();
        out[free_ids[k]].linear() = ProjectToSO3(R);
      }
    }
  }
  // Translations with the rotations fixed: t_j - t_i = R_i t_ij, weighted by tau; the three
  // coordinates share the (weighted Laplacian) normal matrix.
  {
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
    for (const Edge& e : graph.edges) {
      if (e.kind == EdgeKind::kPrior || e.from == e.to) continue;
      double kappa, tau;
      SeSyncWeights(e.information, &kappa, &tau);
      const Eigen::Vector3d d = out.at(e.from).linear() * e.T_from_to.translation();
      const auto ii = index.find(e.from), jj = index.find(e.to);
      const bool fi = ii == index.end(), fj = jj == index.end();
      if (!fj) {
        trip.emplace_back(jj->second, jj->second, tau);
        const Eigen::Vector3d ti = fi ? Eigen::Vector3d(out.at(e.from).translation()) : Eigen::Vector3d::Zero();
        rhs.row(jj->second) += tau * (d + ti).transpose();
      }
      if (!fi) {
        trip.emplace_back(ii->second, ii->second, tau);
        const Eigen::Vector3d tj = fj ? Eigen::Vector3d(out.at(e.to).translation()) : Eigen::Vector3d::Zero();
        rhs.row(ii->second) -= tau * (d - tj).transpose();
      }
      if (!fi && !fj) {
        trip.emplace_back(jj->second, ii->second, -tau);
        trip.emplace_back(ii->second, jj->second, -tau);
      }
    }
    Eigen::SparseMatrix<double> H(n, n);
    H.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
    if (ldlt.info() == Eigen::Success) {
      const Eigen::MatrixXd X = ldlt.solve(rhs);
      for (int k = 0; k < n; ++k) out[free_ids[k]].translation() = X.row(k).transpose();
    }
  }
  return out;
}


Result<OptimizeResult> Optimize(const PoseGraph& graph, const OptimizeOptions& options) {
  if (auto ok = Validate(graph); !ok) return Error{ok.error()};
  OptimizeResult result;
  const auto t0 = Steady::now();
  result.initial_sesync = SeSyncObjective(graph, graph.nodes);
  result.initial_cost = GraphCost(graph, graph.nodes);
  std::vector<std::size_t> edge_ids;
  for (std::size_t i = 0; i < graph.edges.size(); ++i) {
    if (graph.edges[i].kind != EdgeKind::kPrior) edge_ids.push_back(i);
  }
  const std::vector<std::size_t> pcm_rejected = PcmFilter(graph, options, edge_ids);
  // Initialization and gauge on the edges that survived PCM (a dropped loop may have been the
  // only link between two robots).
  PoseGraph kept = graph;
  if (!pcm_rejected.empty()) {
    kept.edges.clear();
    for (std::size_t i = 0; i < graph.edges.size(); ++i) {
      if (!std::binary_search(pcm_rejected.begin(), pcm_rejected.end(), i)) kept.edges.push_back(graph.edges[i]);
    }
  }
  result.poses = options.chordal_initialization ? ChordalInitialization(kept) : graph.nodes;
  result.init_seconds = std::chrono::duration<double>(Steady::now() - t0).count();

  const SolveStats stats = Solve(graph, edge_ids, GaugeNodes(kept), options, result.poses);
  result.final_cost = stats.final_cost;
  result.iterations = stats.iterations;
  result.converged = stats.converged;
  result.solved_nodes = stats.free_nodes;
  result.rejected = Merge(pcm_rejected, stats.rejected);
  result.final_sesync = SeSyncObjective(graph, result.poses);
  result.seconds = std::chrono::duration<double>(Steady::now() - t0).count();
  return result;
}

IncrementalOptimizer::IncrementalOptimizer(OptimizeOptions options) : options_(options) {}

NodeId IncrementalOptimizer::Find(NodeId id) {
  NodeId root = id;
  while (parent_.at(root) != root) root = parent_.at(root);
  while (parent_.at(id) != root) id = std::exchange(parent_.at(id), root);
  return root;
}

Result<void> IncrementalOptimizer::AddNode(NodeId id, const Eigen::Isometry3d& T_world_node) {
  if (graph_.nodes.count(id)) return Error{"node " + std::to_string(id) + " already exists"};
  if (std::string why = CheckPose(T_world_node); !why.empty()) return Error{"node " + std::to_string(id) + ": " + why};
  graph_.nodes.emplace(id, T_world_node);
  parent_[id] = id;
  members_[id] = {id};
  return Ok();
}

Result<std::size_t> IncrementalOptimizer::AddEdge(const Edge& edge) {
  const std::string name = "edge " + std::to_string(edge.from) + "-" + std::to_string(edge.to);
  for (NodeId id : {edge.from, edge.to}) {
    if (!graph_.nodes.count(id)) return Error{name + ": unknown node " + std::to_string(id)};
  }
  if (std::string why = CheckEdge(edge); !why.empty()) return Error{name + ": " + why};
  const std::size_t index = graph_.edges.size();
  graph_.edges.push_back(edge);
  auto anchored = [&](NodeId root) {
    return std::any_of(members_.at(root).begin(), members_.at(root).end(), [&](NodeId n) { return priors_.count(n) != 0; });
  };
  if (edge.kind == EdgeKind::kPrior) {
    priors_.insert(edge.from);
    dirty_.insert(Find(edge.from));
    return index;
  }
  const NodeId ra = Find(edge.from), rb = Find(edge.to);
  if (ra != rb) {
    // Carry the free component onto the other through this edge: T_a T_ab = T_b.
    const bool fa = anchored(ra), fb = anchored(rb);
    const Eigen::Isometry3d& Ta = graph_.nodes.at(edge.from);
    const Eigen::Isometry3d& Tb = graph_.nodes.at(edge.to);
    if (!(fa && fb)) {
      const bool move_b = fa || (!fb && rb > ra);
      Eigen::Isometry3d T_fix = move_b ? Eigen::Isometry3d(Ta * edge.T_from_to * Tb.inverse())
                                       : Eigen::Isometry3d(Tb * edge.T_from_to.inverse() * Ta.inverse());
      T_fix.linear() = Eigen::Quaterniond(T_fix.linear()).normalized().toRotationMatrix();  // keep carried poses exact rotations
      for (NodeId n : members_.at(move_b ? rb : ra)) graph_.nodes[n] = T_fix * graph_.nodes[n];
    }
    const NodeId root = std::min(ra, rb), other = std::max(ra, rb);
    parent_[other] = root;
    auto& into = members_[root];
    auto& from = members_[other];
    into.insert(into.end(), from.begin(), from.end());
    members_.erase(other);
    dirty_.erase(other);
    dirty_.insert(root);
  } else {
    dirty_.insert(ra);
  }
  return index;
}

OptimizeResult IncrementalOptimizer::Optimize() {
  OptimizeResult result;
  const auto t0 = Steady::now();
  std::vector<std::size_t> edge_ids;
  std::set<NodeId> fixed;
  std::set<NodeId> roots;
  for (NodeId r : dirty_) roots.insert(Find(r));
  for (NodeId root : roots) {
    const auto& nodes = members_.at(root);
    bool any = false;
    for (NodeId n : nodes) {
      if (priors_.count(n)) {
        fixed.insert(n);
        any = true;
      }
    }
    if (!any) fixed.insert(root);  // the smallest id: roots are always the component minimum
  }
  for (std::size_t i = 0; i < graph_.edges.size(); ++i) {
    const Edge& e = graph_.edges[i];
    if (e.kind != EdgeKind::kPrior && roots.count(Find(e.from))) {
      edge_ids.push_back(i);
      rejected_.erase(i);
    }
  }
  for (std::size_t i : edge_ids) {
    const Edge& e = graph_.edges[i];
    result.initial_cost += EdgeCost(e, graph_.nodes.at(e.from), graph_.nodes.at(e.to));
  }
  std::vector<std::size_t> pcm_rejected = PcmFilter(graph_, options_, edge_ids);
  const SolveStats stats = Solve(graph_, edge_ids, fixed, options_, graph_.nodes);
  result.final_cost = stats.final_cost;
  result.iterations = stats.iterations;
  result.converged = stats.converged;
  result.solved_nodes = stats.free_nodes;
  result.rejected = Merge(pcm_rejected, stats.rejected);
  rejected_.insert(result.rejected.begin(), result.rejected.end());
  dirty_.clear();
  result.poses = graph_.nodes;
  result.seconds = std::chrono::duration<double>(Steady::now() - t0).count();
  return result;
}

}  // namespace cairn::pose_graph
