#include "cairn/frontier/frontier.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <unordered_map>

namespace cairn::frontier {

using topo::CellLabel;

std::vector<char> OpenUnknown(const topo::TraversabilityGrid& grid, const FrontierConfig& config) {
  const int nx = grid.nx, ny = grid.ny;
  std::vector<char> open(grid.labels.size(), 0);
  if (config.max_shadow_m2 <= 0) {  // no shadows: every unknown cell is open
    for (std::size_t i = 0; i < open.size(); ++i) open[i] = grid.labels[i] == CellLabel::kUnknown;
    return open;
  }
  std::vector<int> region(grid.labels.size(), -1);
  const auto max_cells = static_cast<std::size_t>(std::ceil(config.max_shadow_m2 / (grid.resolution_m * grid.resolution_m)));
  std::vector<std::size_t> cells, stack;
  int next = 0;
  for (std::size_t start = 0; start < grid.labels.size(); ++start) {
    if (grid.labels[start] != CellLabel::kUnknown || region[start] >= 0) continue;
    // One 4-connected unknown region: open when it reaches the border or is large.
    cells.clear();
    stack.assign(1, start);
    region[start] = next;
    bool border = false;
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      cells.push_back(i);
      const int x = static_cast<int>(i % static_cast<std::size_t>(nx)), y = static_cast<int>(i / static_cast<std::size_t>(nx));
      border = border || x == 0 || y == 0 || x == nx - 1 || y == ny - 1;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        if (!grid.Inside(x + dx, y + dy)) continue;
        const std::size_t j = grid.Index(x + dx, y + dy);
        if (grid.labels[j] != CellLabel::kUnknown || region[j] >= 0) continue;
        region[j] = next;
        stack.push_back(j);
      }
    }
    ++next;
    if (border || cells.size() >= max_cells) {
      for (std::size_t i : cells) open[i] = 1;
    }
  }
  return open;
}

std::vector<char> OpenSpace(const topo::TraversabilityGrid& grid, const FrontierConfig& config, const std::vector<char>* explored) {
  std::vector<char> open = OpenUnknown(grid, config);
  if (!explored || explored->size() != open.size()) return open;
  for (std::size_t i = 0; i < open.size(); ++i) {
    const CellLabel l = grid.labels[i];
    const char e = (*explored)[i];
    if ((l == CellLabel::kTraversable || l == CellLabel::kUnreachable) && e == kUnexplored) open[i] = 1;
    if (l == CellLabel::kUnknown && e == kSeenByPeer && !config.peer_explored_unknown_open) open[i] = 0;
  }
  return open;
}

namespace {

// No obstacle cell on the segment from a to b (sampled every half cell), as the gain rays see.
bool InSight(const topo::TraversabilityGrid& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / (0.5 * grid.resolution_m))));
  for (int i = 0; i <= n; ++i) {
    if (grid.LabelAt(a + (b - a) * (static_cast<double>(i) / n)) == CellLabel::kObstacle) return false;
  }
  return true;
}

}  // namespace

double VisibleUnknownVolume(const topo::TraversabilityGrid& grid, const Eigen::Vector2d& from, const FrontierConfig& config, const std::vector<char>* open) {
  std::vector<char> counted(grid.labels.size(), 0);
  std::size_t unknown = 0;
  const double step = 0.5 * grid.resolution_m;
  const int steps = static_cast<int>(config.sensor_range_m / step);
  for (int r = 0; r < config.gain_rays; ++r) {
    const double a = 2 * M_PI * r / config.gain_rays;
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    for (int i = 1; i <= steps; ++i) {
      const Eigen::Vector2i c = grid.CellOf(from + dir * (i * step));
      if (!grid.Inside(c.x(), c.y())) break;
      const std::size_t idx = grid.Index(c.x(), c.y());
      const CellLabel l = grid.labels[idx];
      if (l == CellLabel::kObstacle) break;
      if (!counted[idx] && (open ? (*open)[idx] != 0 : l == CellLabel::kUnknown)) {
        counted[idx] = 1;
        ++unknown;
      }
    }
  }
  return static_cast<double>(unknown) * grid.resolution_m * grid.resolution_m * config.gain_height_m;
}

FrontierResult FindFrontiers(const topo::TraversabilityGrid& grid, const topo::FusedGraph& graph, const FrontierConfig& config,
                             const std::vector<char>* explored) {
  FrontierResult out;
  const int nx = grid.nx, ny = grid.ny;
  if (explored && explored->size() != grid.labels.size()) explored = nullptr;
  // Frontier cells; the grid's border is not a frontier (beyond it is another horizon's business).
  const std::vector<char> open = OpenSpace(grid, config, explored);
  const auto open_at = [&](int x, int y) { return open[grid.Index(x, y)] != 0; };
  std::vector<char> frontier(grid.labels.size(), 0);
  for (int y = 1; y + 1 < ny; ++y) {
    for (int x = 1; x + 1 < nx; ++x) {
      if (grid.Label(x, y) != CellLabel::kTraversable || open_at(x, y)) continue;
      if (open_at(x + 1, y) || open_at(x - 1, y) || open_at(x, y + 1) || open_at(x, y - 1)) {
        frontier[grid.Index(x, y)] = 1;
        ++out.frontier_cells;
      }
    }
  }
  const double r2 = std::pow(config.cluster_radius_m / grid.resolution_m, 2);
  std::vector<char> taken(grid.labels.size(), 0);
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) {
      if (!frontier[grid.Index(x, y)] || taken[grid.Index(x, y)]) continue;
      Frontier f;
      std::deque<Eigen::Vector2i> queue{{x, y}};
      taken[grid.Index(x, y)] = 1;
      while (!queue.empty()) {
        const Eigen::Vector2i c = queue.front();
        queue.pop_front();
        f.cells.push_back(c);
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const Eigen::Vector2i n(c.x() + dx, c.y() + dy);
            if (!grid.Inside(n.x(), n.y()) || !frontier[grid.Index(n.x(), n.y())] || taken[grid.Index(n.x(), n.y())]) continue;
            if ((n - Eigen::Vector2i(x, y)).cast<double>().squaredNorm() > r2) continue;
            taken[grid.Index(n.x(), n.y())] = 1;
            queue.push_back(n);
          }
        }
      }
      if (static_cast<int>(f.cells.size()) < config.min_cluster_cells) continue;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const auto& c : f.cells) mean += grid.Centre(c.x(), c.y());
      mean /= static_cast<double>(f.cells.size());
      const Eigen::Vector2i* nearest = &f.cells.front();
      for (const auto& c : f.cells) {
        if ((grid.Centre(c.x(), c.y()) - mean).squaredNorm() < (grid.Centre(nearest->x(), nearest->y()) - mean).squaredNorm()) nearest = &c;
      }
      f.centroid = {mean.x(), mean.y(), grid.ground_z[grid.Index(nearest->x(), nearest->y())]};
      out.clusters.push_back(std::move(f));
    }
  }
  // A node's gain, once per call: the shell samples of a cluster, and clusters near each other,
  // mostly project onto the same few nodes.
  std::unordered_map<int, double> gain_of_node;
  const auto gain_at = [&](int node) {
    const auto [it, fresh] = gain_of_node.try_emplace(node, 0.0);
    if (fresh) it->second = VisibleUnknownVolume(grid, graph.Position(node).head<2>(), config, &open);
    return it->second;
  };
  // The candidates around a centroid, circle by circle (the same for every cluster).
  std::vector<Eigen::Vector2d> shell;
  for (int ring = 0; ring < std::max(1, config.shell_rings); ++ring) {
    for (int s = 0; s < config.shell_samples; ++s) {
      const double a = 2 * M_PI * s / config.shell_samples;
      shell.push_back(config.shell_radius_m * (ring + 1) * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
  }
  for (std::size_t k = 0; k < out.clusters.size(); ++k) {
    const Frontier& f = out.clusters[k];
    Viewpoint best;
    for (const Eigen::Vector2d& offset : shell) {
      const Eigen::Vector2d p = f.centroid.head<2>() + offset;
      const Eigen::Vector2i c = grid.CellOf(p);
      if (grid.Label(c.x(), c.y()) != CellLabel::kTraversable) continue;
      const int node = graph.Nearest({p.x(), p.y(), grid.ground_z[grid.Index(c.x(), c.y())]}, config.max_projection_m);
      if (node < 0) continue;
      const Eigen::Vector3d& q = graph.Position(node);
      const double gain = gain_at(node);
      if (gain > best.gain_m3 || (gain == best.gain_m3 && best.node >= 0 && node < best.node)) {
        const Eigen::Vector2d to = f.centroid.head<2>() - q.head<2>();
        best = {q, std::atan2(to.y(), to.x()), gain, node, static_cast<int>(k)};
      }
    }
    if (best.node < 0 && config.max_reach_m > 0) {
      // The graph ends short of the frontier: the nearest connected node that sees the centroid.
      const Eigen::Vector2d c = f.centroid.head<2>();
      int nearest = -1;
      double nearest2 = config.max_reach_m * config.max_reach_m;
      for (const int n : graph.ConnectedWithinXy(f.centroid, config.max_reach_m)) {
        const double d2 = (graph.Position(n).head<2>() - c).squaredNorm();
        // Ties to the lower node, as a scan in node order would.
        if ((d2 < nearest2 || (d2 == nearest2 && nearest >= 0 && n < nearest)) && InSight(grid, graph.Position(n).head<2>(), c)) {
          nearest2 = d2;
          nearest = n;
        }
      }
      if (nearest >= 0) {
        const Eigen::Vector3d& q = graph.Position(nearest);
        const Eigen::Vector2d to = c - q.head<2>();
        best = {q, std::atan2(to.y(), to.x()), gain_at(nearest), nearest, static_cast<int>(k)};
        if (best.gain_m3 >= config.min_gain_m3) ++out.reached_back;
      }
    }
    if (best.node < 0) ++out.unplaced;
    if (best.node >= 0 && best.gain_m3 >= config.min_gain_m3) out.viewpoints.push_back(best);
  }
  return out;
}

}  // namespace cairn::frontier
