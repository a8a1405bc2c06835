#include "cairn/pose_graph/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace cairn::pose_graph {
namespace {

geometry::Vector6d Noise(std::mt19937_64& rng, double sigma_t, double sigma_r) {
  std::normal_distribution<double> n(0.0, 1.0);
  geometry::Vector6d xi;
  for (int i = 0; i < 3; ++i) xi(i) = sigma_t * n(rng);
  for (int i = 3; i < 6; ++i) xi(i) = sigma_r * n(rng);
  return xi;
}

geometry::Matrix6d Information(double sigma_t, double sigma_r) {
  geometry::Vector6d d;
  d << 1 / (sigma_t * sigma_t), 1 / (sigma_t * sigma_t), 1 / (sigma_t * sigma_t), 1 / (sigma_r * sigma_r),
      1 / (sigma_r * sigma_r), 1 / (sigma_r * sigma_r);
  return d.asDiagonal();
}

double Terrain(double x, double y) { return 1.5 * std::sin(x / 30.0) * std::cos(y / 40.0); }

// One robot's keyframes along the streets: positions on grid lines, a new direction at each
// intersection (never straight back unless it must).
std::vector<Eigen::Isometry3d> Walk(const SyntheticOptions& o, std::mt19937_64& rng) {
  const int steps_per_block = std::max(1, static_cast<int>(std::lround(o.block_m / o.keyframe_spacing_m)));
  std::uniform_int_distribution<int> cell(0, o.grid_blocks);
  std::uniform_int_distribution<int> dir4(0, 3);
  const int dx[4] = {1, 0, -1, 0}, dy[4] = {0, 1, 0, -1};
  int gx = cell(rng), gy = cell(rng), dir = dir4(rng), along = 0;
  auto valid = [&](int d) {
    const int nx = gx + dx[d], ny = gy + dy[d];
    return nx >= 0 && ny >= 0 && nx <= o.grid_blocks && ny <= o.grid_blocks;
  };
  while (!valid(dir)) dir = (dir + 1) % 4;
  std::vector<Eigen::Isometry3d> out;
  for (int k = 0; k < o.keyframes; ++k) {
    const double x = (gx + dx[dir] * static_cast<double>(along) / steps_per_block) * o.block_m;
    const double y = (gy + dy[dir] * static_cast<double>(along) / steps_per_block) * o.block_m;
    const double yaw = std::atan2(dy[dir], dx[dir]);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, Terrain(x, y));
    out.push_back(T);
    if (++along == steps_per_block) {
      gx += dx[dir];
      gy += dy[dir];
      along = 0;
      std::vector<int> options;
      for (int d = 0; d < 4; ++d) {
        if (valid(d) && d != (dir + 2) % 4) options.push_back(d);
      }
      if (options.empty()) options.push_back((dir + 2) % 4);
      dir = options[std::uniform_int_distribution<std::size_t>(0, options.size() - 1)(rng)];
    }
  }
  return out;
}

}  // namespace

SyntheticGraph MakeSyntheticGraph(const SyntheticOptions& o) {
  std::mt19937_64 rng(o.seed);
  SyntheticGraph out;
  const geometry::Matrix6d odom_info = Information(o.odom_sigma_t, o.odom_sigma_r);
  const geometry::Matrix6d loop_info = Information(o.loop_sigma_t, o.loop_sigma_r);

  std::vector<std::vector<Eigen::Isometry3d>> truth(o.robots);
  for (int r = 0; r < o.robots; ++r) {
    truth[r] = Walk(o, rng);
    Eigen::Isometry3d guess = r == 0 ? truth[r][0] : Eigen::Isometry3d::Identity();
    for (int k = 0; k < o.keyframes; ++k) {
      const NodeId id = SyntheticNodeId(r, k);
      out.truth[id] = truth[r][k];
      if (k > 0) {
        Edge e;
        e.from = SyntheticNodeId(r, k - 1);
        e.to = id;
        e.T_from_to = truth[r][k - 1].inverse() * truth[r][k] * geometry::Exp(Noise(rng, o.odom_sigma_t, o.odom_sigma_r));
        e.information = odom_info;
        e.kind = EdgeKind::kOdometry;
        guess = guess * e.T_from_to;
        out.graph.edges.push_back(e);
      }
      out.graph.nodes[id] = guess;
    }
  }
  Edge prior;
  prior.from = prior.to = SyntheticNodeId(0, 0);
  prior.kind = EdgeKind::kPrior;
  out.graph.edges.push_back(prior);

  // True loops among nearby keyframes (not the robot's own recent ones).
  std::vector<std::pair<NodeId, NodeId>> near, far;
  for (int ra = 0; ra < o.robots; ++ra) {
    for (int ka = 0; ka < o.keyframes; ++ka) {
      for (int rb = ra; rb < o.robots; ++rb) {
        for (int kb = (rb == ra ? ka + 15 : 0); kb < o.keyframes; ++kb) {
          const double d = (truth[ra][ka].translation() - truth[rb][kb].translation()).norm();
          if (d < o.loop_radius_m) near.emplace_back(SyntheticNodeId(ra, ka), SyntheticNodeId(rb, kb));
          if (d > 30.0) far.emplace_back(SyntheticNodeId(ra, ka), SyntheticNodeId(rb, kb));
        }
      }
    }
  }
  std::shuffle(near.begin(), near.end(), rng);
  std::shuffle(far.begin(), far.end(), rng);
  near.resize(std::min<std::size_t>(near.size(), static_cast<std::size_t>(o.loops)));
  const std::size_t n_false = o.false_fraction > 0 && o.false_fraction < 1
                                  ? static_cast<std::size_t>(std::lround(near.size() * o.false_fraction / (1 - o.false_fraction)))
                                  : 0;
  far.resize(std::min(far.size(), n_false));

  std::vector<std::pair<Edge, bool>> loops;
  for (const auto& [a, b] : near) {
    Edge e;
    e.from = a;
    e.to = b;
    e.T_from_to = out.truth[a].inverse() * out.truth[b] * geometry::Exp(Noise(rng, o.loop_sigma_t, o.loop_sigma_r));
    e.information = loop_info;
    e.kind = EdgeKind::kLoop;
    loops.emplace_back(e, false);
  }
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const auto& [a, b] : far) {
    // A plausible-looking match between places that do not overlap (descriptor aliasing).
    geometry::Vector6d xi;
    xi << 2.0 * u(rng), 2.0 * u(rng), 0.1 * u(rng), 0.02 * u(rng), 0.02 * u(rng), 0.5 * u(rng);
    Edge e;
    e.from = a;
    e.to = b;
    e.T_from_to = geometry::Exp(xi);
    e.information = loop_info;
    e.kind = EdgeKind::kLoop;
    loops.emplace_back(e, true);
  }
  std::shuffle(loops.begin(), loops.end(), rng);
  for (const auto& [e, is_false] : loops) {
    if (is_false) out.false_loops.push_back(out.graph.edges.size());
    out.graph.edges.push_back(e);
  }
  return out;
}

}  // namespace cairn::pose_graph
