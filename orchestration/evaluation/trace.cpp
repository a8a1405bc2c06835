#include "trace.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "cairn/sim/render.hpp"
#include "report/svg_plot.hpp"
#include "table.hpp"

namespace cairn::evaluation {
namespace {

nlohmann::json Xy(const Eigen::Vector3d& p) { return {std::round(p.x() * 100) / 100, std::round(p.y() * 100) / 100}; }

nlohmann::json Polyline(const Eigen::Isometry3d& T, const std::vector<Eigen::Vector3d>& points) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& p : points) out.push_back(Xy(T * p));
  return out;
}

// What the fused graph did so far, cumulative: a count that moves between two ticks says which
// path (a peer's delta, a refused edge, a cut) changed the graph there.
nlohmann::json FusionCounts(const topo::FusionStats& f) {
  return {{"vertices_removed", f.vertices_removed}, {"edges_removed", f.edges_removed}, {"edges_blocked", f.edges_blocked},
          {"edges_cut", f.edges_cut}, {"vertices_moved", f.vertices_moved}};
}

}  // namespace

double UnseenArea(const sim::Simulator& sim, const Eigen::Vector2d& p, double radius_m) {
  // Rays every degree over the navigation grid, stopped by obstacles (what a LiDAR there would see
  // of the ground, up to radius_m), each unseen explorable cell counted once.
  const sim::NavGrid& nav = sim.nav();
  const double step = 0.5 * nav.cell();
  int ci, cj;
  if (!nav.CellOf(p.x(), p.y(), ci, cj)) return 0;
  const int half = static_cast<int>(std::ceil(radius_m / nav.cell())) + 1, side = 2 * half + 1;
  std::vector<char> counted(static_cast<std::size_t>(side) * static_cast<std::size_t>(side), 0);  // the disc's box around p's cell
  std::size_t unseen = 0;
  for (int r = 0; r < 360; ++r) {
    const Eigen::Vector2d dir(std::cos(r * M_PI / 180), std::sin(r * M_PI / 180));
    for (double s = 0; s <= radius_m; s += step) {
      const Eigen::Vector2d q = p + s * dir;
      int i, j;
      if (!nav.CellOf(q.x(), q.y(), i, j) || nav.State(q.x(), q.y()) == sim::CellState::kObstacle) break;
      const std::size_t k = nav.Index(i, j);
      char& seen_here = counted[static_cast<std::size_t>(j - cj + half) * static_cast<std::size_t>(side) + static_cast<std::size_t>(i - ci + half)];
      if (seen_here || !nav.explorable_mask()[k] || sim.team_seen()[k]) continue;
      seen_here = 1;
      ++unseen;
    }
  }
  return static_cast<double>(unseen) * nav.cell() * nav.cell();
}

namespace {

// A robot's traversability grid as it is now, `scale` pixels a cell: unknown black, traversable
// green, obstacle red, step or slope orange, unreachable grey; its fused graph's nodes on it white.
sim::Image GridPicture(const topo::TraversabilityGrid& grid, const topo::FusedGraph& graph, int scale) {
  sim::Image img;
  img.width = grid.nx * scale;
  img.height = grid.ny * scale;
  img.rgb.assign(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 3, 0);
  for (int y = 0; y < grid.ny; ++y) {
    for (int x = 0; x < grid.nx; ++x) {
      std::array<std::uint8_t, 3> c = {0, 0, 0};
      switch (grid.labels[grid.Index(x, y)]) {
        case topo::CellLabel::kUnknown: break;
        case topo::CellLabel::kTraversable: c = {60, 170, 70}; break;
        case topo::CellLabel::kObstacle: c = {210, 40, 40}; break;
        case topo::CellLabel::kUntraversable: c = {240, 150, 30}; break;
        case topo::CellLabel::kUnreachable: c = {120, 120, 120}; break;
      }
      for (int dy = 0; dy < scale; ++dy) {
        for (int dx = 0; dx < scale; ++dx) img.Set(x * scale + dx, (grid.ny - 1 - y) * scale + dy, c);
      }
    }
  }
  for (int n = 0; n < graph.node_capacity(); ++n) {
    if (!graph.Alive(n)) continue;
    const Eigen::Vector2i c = grid.CellOf(graph.Position(n).head<2>());
    if (!grid.Inside(c.x(), c.y())) continue;
    for (int d = -1; d <= 1; ++d) {
      img.Set(c.x() * scale + scale / 2 + d, (grid.ny - 1 - c.y()) * scale + scale / 2, {255, 255, 255});
      img.Set(c.x() * scale + scale / 2, (grid.ny - 1 - c.y()) * scale + scale / 2 + d, {255, 255, 255});
    }
  }
  return img;
}

}  // namespace

GraphCoverage MeasureGraphCoverage(const sim::Simulator& sim, const topo::FusedGraph& graph, const Eigen::Isometry3d& T_world_map, double radius_m) {
  const sim::NavGrid& nav = sim.nav();
  const std::vector<std::uint8_t>& explorable = nav.explorable_mask();
  const std::vector<std::uint8_t>& seen = sim.team_seen();
  std::vector<std::uint8_t> near(explorable.size(), 0);
  const double cell = nav.cell();
  const int r = static_cast<int>(std::ceil(radius_m / cell));
  const double r2 = (radius_m / cell) * (radius_m / cell);
  GraphCoverage out;
  const std::vector<int> component = graph.Components();
  std::vector<std::size_t> sizes;
  std::size_t with_edge = 0;
  for (int n = 0; n < graph.node_capacity(); ++n) {
    if (!graph.Alive(n)) continue;
    ++out.nodes;
    if (!graph.Adjacent(n).empty()) {
      const auto c = static_cast<std::size_t>(component[static_cast<std::size_t>(n)]);
      if (sizes.size() <= c) sizes.resize(c + 1, 0);
      ++sizes[c];
      ++with_edge;
    }
    const Eigen::Vector3d p = T_world_map * graph.Position(n);
    auto& mine = out.by_robot[graph.FirstMember(n)->first];
    ++mine.first;
    int ci = 0, cj = 0;
    if (!nav.CellOf(p.x(), p.y(), ci, cj)) continue;
    mine.second += nav.State(p.x(), p.y()) != sim::CellState::kFree;
    for (int dj = -r; dj <= r; ++dj) {
      for (int di = -r; di <= r; ++di) {
        const int i = ci + di, j = cj + dj;
        if (i < 0 || j < 0 || i >= nav.nx() || j >= nav.ny() || di * di + dj * dj > r2) continue;
        near[nav.Index(i, j)] = 1;
      }
    }
  }
  out.components = static_cast<std::size_t>(std::count_if(sizes.begin(), sizes.end(), [](std::size_t s) { return s > 0; }));
  out.largest_share = with_edge ? static_cast<double>(*std::max_element(sizes.begin(), sizes.end())) / static_cast<double>(with_edge) : 0.0;
  std::size_t n_explorable = 0, n_seen = 0, n_near = 0, n_near_seen = 0;
  for (std::size_t k = 0; k < explorable.size(); ++k) {
    if (!explorable[k]) continue;
    ++n_explorable;
    const bool s = k < seen.size() && seen[k];
    n_seen += s;
    n_near += near[k];
    n_near_seen += s && near[k];
  }
  if (n_explorable > 0) {
    out.graph_share = static_cast<double>(n_near) / static_cast<double>(n_explorable);
    out.seen_share = static_cast<double>(n_seen) / static_cast<double>(n_explorable);
  }
  if (n_seen > 0) out.graph_of_seen = static_cast<double>(n_near_seen) / static_cast<double>(n_seen);
  return out;
}

double GridAccuracy::FreeShare(std::size_t first, std::size_t last, std::initializer_list<topo::CellLabel> labels) const {
  std::size_t seen = 0, hit = 0;
  for (std::size_t b = first; b <= last; ++b) {
    const auto& c = counts.at(b)[0];
    for (std::size_t l = 0; l < c.size(); ++l) seen += l == static_cast<std::size_t>(topo::CellLabel::kUnknown) ? 0 : c[l];
    for (const topo::CellLabel l : labels) hit += c[static_cast<std::size_t>(l)];
  }
  return seen ? static_cast<double>(hit) / static_cast<double>(seen) : 0.0;
}

GridAccuracy MeasureGrid(const sim::Simulator& sim, const topo::TraversabilityGrid& grid, const Eigen::Isometry3d& T_world_map) {
  GridAccuracy out;
  const sim::NavGrid& nav = sim.nav();
  const Eigen::Vector2d centre = grid.Centre(grid.nx / 2, grid.ny / 2);
  for (int y = 0; y < grid.ny; ++y) {
    for (int x = 0; x < grid.nx; ++x) {
      const Eigen::Vector2d c = grid.Centre(x, y);
      const Eigen::Vector3d p = T_world_map * Eigen::Vector3d(c.x(), c.y(), 0.0);
      if (!nav.Inside(p.x(), p.y())) continue;
      const double d = (c - centre).norm();
      std::size_t band = 0;
      while (band < GridAccuracy::kBandsM.size() && d >= GridAccuracy::kBandsM[band]) ++band;
      const std::size_t truth = nav.State(p.x(), p.y()) == sim::CellState::kFree ? 0 : 1;
      ++out.counts[band][truth][static_cast<std::size_t>(grid.labels[grid.Index(x, y)])];
      int i = 0, j = 0;
      if (truth == 0 && nav.CellOf(p.x(), p.y(), i, j) && sim.team_seen()[nav.Index(i, j)]) {
        ++out.seen_free[band];
        out.seen_free_unknown[band] += grid.labels[grid.Index(x, y)] == topo::CellLabel::kUnknown;
      }
      const float z = grid.ground_z[grid.Index(x, y)];
      if (truth != 0 || std::isnan(z)) continue;
      const Eigen::Vector3d q = T_world_map * Eigen::Vector3d(c.x(), c.y(), z);
      const double e = q.z() - sim.world().terrain.Height(q.x(), q.y());
      GridAccuracy::GroundError& ge = out.ground[band];
      ++ge.cells;
      ge.sum_m += e;
      ge.sum_abs_m += std::abs(e);
      ge.off += std::abs(e) > GridAccuracy::kGroundOffM;
    }
  }
  return out;
}

std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> GraphSegments(const topo::FusedGraph& graph, const Eigen::Isometry3d& T_world_map) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> out;
  for (int a = 0; a < graph.node_capacity(); ++a) {
    if (!graph.Alive(a)) continue;
    for (const auto& [b, cost] : graph.Adjacent(a)) {
      if (b > a && graph.Alive(b)) out.push_back({(T_world_map * graph.Position(a)).head<2>(), (T_world_map * graph.Position(b)).head<2>()});
    }
  }
  return out;
}

TeamFrameError MeasureTeamFrame(TeamRun& run, std::size_t i) {
  // Every tied robot's keyframes as robot i estimates them, against the truth at their stamps,
  // under one rigid alignment: what i's team map is built on.
  TeamFrameError out;
  std::vector<Eigen::Vector3d> est, ref, up_est, up_ref;
  std::vector<std::size_t> owner;
  for (std::size_t j = 0; j < run.size(); ++j) {
    const std::string& robot = run.mapper(j).robot();
    if (j != i && !run.mapper(i).Tied(robot)) continue;
    for (const auto& kf : run.mapper(i).KeyframePoses(robot)) {
      const auto T = run.TruthAt(j, kf.stamp_s);
      if (!T) continue;
      est.push_back(kf.T_world_base.translation());
      ref.push_back(T->translation());
      up_est.push_back(kf.T_world_base.linear().col(2));
      up_ref.push_back(T->linear().col(2));
      owner.push_back(j);
    }
  }
  const geometry::Alignment a = geometry::Umeyama(est, ref);
  if (!a.valid) return out;
  out.T_world_map.linear() = a.R;
  out.T_world_map.translation() = a.t;
  struct Sums {
    double e2 = 0, tilt2 = 0, tilt_max = 0;
    std::size_t n = 0;
  };
  std::map<std::size_t, Sums> sums;
  double all = 0;
  for (std::size_t k = 0; k < est.size(); ++k) {
    const double e2 = (a.R * est[k] + a.t - ref[k]).squaredNorm();
    const double tilt = std::acos(std::clamp((a.R * up_est[k]).normalized().dot(up_ref[k].normalized()), -1.0, 1.0)) * 180.0 / M_PI;
    all += e2;
    Sums& s = sums[owner[k]];
    s.e2 += e2;
    s.tilt2 += tilt * tilt;
    s.tilt_max = std::max(s.tilt_max, tilt);
    ++s.n;
  }
  out.rmse_m = std::sqrt(all / static_cast<double>(est.size()));
  for (const auto& [j, s] : sums) {
    out.by_robot[run.mapper(j).robot()] = std::sqrt(s.e2 / static_cast<double>(s.n));
    out.tilt_deg[run.mapper(j).robot()] = {std::sqrt(s.tilt2 / static_cast<double>(s.n)), s.tilt_max};
  }
  return out;
}

Eigen::Isometry3d WorldFromPose(TeamRun& run, std::size_t i) { return run.sim().vehicle(i).T_world_base() * run.mapper(i).CurrentPose().inverse(); }

Eigen::Isometry3d WorldFromMap(TeamRun& run, std::size_t i, const TeamFrameError& frame) {
  return std::isnan(frame.rmse_m) ? WorldFromPose(run, i) : frame.T_world_map;
}

Result<std::unique_ptr<TraceWriter>> TraceWriter::Open(const std::string& dir, int png_every) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error{"trace: cannot create " + dir + ": " + ec.message()};
  const std::string path = dir + "/ticks.jsonl";
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Error{"trace: cannot create " + path};
  return std::unique_ptr<TraceWriter>(new TraceWriter(dir, png_every, f));
}

TraceWriter::~TraceWriter() {
  if (lines_) std::fclose(lines_);
}

Result<void> TraceWriter::Tick(TeamRun& run, const TickSnapshot& tick) {
  const std::size_t n = tick.plans.size();
  states_.resize(n);
  std::vector<Eigen::Isometry3d> T_world_map(n);
  TeamFrameError frame0;
  for (std::size_t i = 0; i < n; ++i) {
    const TeamFrameError frame = MeasureTeamFrame(run, i);
    T_world_map[i] = WorldFromMap(run, i, frame);
    if (i == 0) frame0 = frame;
  }
  nlohmann::json robots = nlohmann::json::array();
  for (std::size_t i = 0; i < n; ++i) {
    const explore::TickPlan& p = tick.plans[i];
    const std::string& state = tick.states[i];
    // Tasks with nothing left to see around them (the world's truth, not the robot's map).
    std::size_t spent = 0;
    nlohmann::json gains = nlohmann::json::array();
    for (std::size_t k = 0; k < p.tasks.size(); ++k) {
      const double unseen = UnseenArea(run.sim(), (T_world_map[i] * p.tasks[k]).head<2>(), kSpentRadiusM);
      spent += unseen < kSpentAreaM2;
      gains.push_back({std::round(k < p.task_gains_m3.size() ? p.task_gains_m3[k] : 0.0), std::round(unseen)});
    }
    spent_tasks_ += spent;
    all_tasks_ += p.tasks.size();
    // The peers' tasks this robot found spent: how much was left unseen there in truth.
    nlohmann::json judged = nlohmann::json::array();
    for (const Eigen::Vector3d& q : p.spent_found) {
      const double unseen = UnseenArea(run.sim(), (T_world_map[i] * q).head<2>(), kSpentRadiusM);
      ++judged_spent_;
      judged_spent_right_ += unseen < kSpentAreaM2;
      judged_unseen_m2_ += unseen;
      judged.push_back(std::round(unseen));
    }
    auto& counted = states_[i][state];
    counted.emplace_back(tick.t_s, counted.empty() ? 1.0 : counted.back().second + 1);
    robots.push_back({{"id", run.mapper(i).robot()},
                      {"state", state},
                      {"truth", Xy(run.sim().vehicle(i).T_world_base().translation())},
                      {"depots", p.depots},
                      {"tasks", p.tasks.size()},
                      {"spent_found_unseen_m2", judged},
                      {"unreachable_tasks", p.unreachable_tasks},
                      {"small_tasks_waiting", p.small_tasks_waiting},
                      {"spent_tasks", spent},
                      {"goal_dropped", p.goal_dropped},
                      {"task_gains", gains},  // per task: [its gain m^3, unseen m^2 within the coverage radius (truth)]
                      {"task_xy", Polyline(T_world_map[i], p.tasks)},
                      {"graph_changes", FusionCounts(run.mapper(i).graph().stats())},
                      {"route", Polyline(T_world_map[i], p.route)},
                      {"path", Polyline(T_world_map[i], p.path)},
                      {"run_on_m", std::round(10 * p.run_on_m) / 10},
                      {"loop_waypoints", Polyline(T_world_map[i], p.loop_waypoints)},
                      {"graph_nodes", run.mapper(i).graph().node_count()},
                      {"keyframes", run.mapper(i).keyframe_count()}});
  }
  // The first robot's grid, placed in the world by its current pose (what its labels rest on):
  // per distance band, the share of free ground read blocked (an obstacle, a step), of the free
  // ground some LiDAR saw the share it reads unknown, its ground
  // height's mean error and share off by more than half a step; and its keyframes' tilt (RMS,
  // max) per robot of the team as it sees it.
  nlohmann::json grid0 = nullptr;
  std::optional<GridAccuracy> acc0;
  if (n > 0 && run.mapper(0).grid()) {
    acc0 = MeasureGrid(run.sim(), *run.mapper(0).grid(), WorldFromPose(run, 0));
    const GridAccuracy& acc = *acc0;
    const auto r3 = [](double v) { return std::round(1000 * v) / 1000; };
    grid0 = nlohmann::json::object();
    for (std::size_t b = 0; b < acc.ground.size(); ++b) {
      grid0["free_blocked"].push_back(r3(acc.FreeShare(b, b, {topo::CellLabel::kObstacle, topo::CellLabel::kUntraversable})));
      grid0["seen_unknown"].push_back(r3(acc.SeenFreeUnknown(b)));
      grid0["ground_mean_m"].push_back(r3(acc.ground[b].mean_m()));
      grid0["ground_off"].push_back(r3(acc.ground[b].off_share()));
    }
  }
  const std::string line =
      nlohmann::json{{"t", tick.t_s}, {"coverage", run.sim().Coverage()}, {"grid0", grid0}, {"tilt0_deg", frame0.tilt_deg}, {"robots", robots}}.dump() + "\n";
  if (std::fputs(line.c_str(), lines_) < 0) return Error{"trace: cannot write " + dir_ + "/ticks.jsonl"};
  const bool picture = png_every_ > 0 && ticks_ % static_cast<std::size_t>(png_every_) == 0;
  ++ticks_;
  if (!picture || n == 0) return Ok();
  const GraphCoverage g = MeasureGraphCoverage(run.sim(), run.mapper(0).graph(), T_world_map[0]);
  coverage_.emplace_back(tick.t_s, 100 * g.seen_share);
  graph_share_.emplace_back(tick.t_s, 100 * g.graph_share);
  graph_of_seen_.emplace_back(tick.t_s, 100 * g.graph_of_seen);
  if (acc0) grid_far_read_.emplace_back(tick.t_s, 100 * acc0->FreeRead(2, 3));
  sim::RenderOptions ro;
  ro.metres_per_pixel = std::max(0.1, (run.sim().world().max - run.sim().world().min).maxCoeff() / 1500.0);
  ro.tint = &run.sim().team_seen();
  for (std::size_t i = 0; i < n; ++i) {
    sim::Trajectory track{run.mapper(i).robot(), {}};
    const auto& samples = run.tracks()[i];
    for (std::size_t k = 0; k < samples.size(); k += 5) track.points.push_back(samples[k].p.head<2>());
    ro.trajectories.push_back(std::move(track));
    sim::Trajectory plan{run.mapper(i).robot() + " plan", {}};
    for (const auto& q : tick.plans[i].path) plan.points.push_back((T_world_map[i] * q).head<2>());
    ro.paths.push_back(std::move(plan));
    for (const auto& t : tick.plans[i].tasks) ro.points.push_back((T_world_map[i] * t).head<2>());
    if (!tick.plans[i].route.empty()) ro.goals.push_back((T_world_map[i] * tick.plans[i].route.front()).head<2>());
  }
  const topo::FusedGraph& graph = run.mapper(0).graph();
  ro.segments = GraphSegments(graph, T_world_map[0]);
  char name[64];
  std::snprintf(name, sizeof name, "/tick_%05d.png", static_cast<int>(std::lround(tick.t_s)));
  if (auto ok = sim::WritePng(dir_ + name, sim::RenderTopDown(run.sim().world(), run.sim().nav(), ro)); !ok) return ok;
  if (!run.mapper(0).grid()) return Ok();
  std::snprintf(name, sizeof name, "/grid_%05d.png", static_cast<int>(std::lround(tick.t_s)));
  return sim::WritePng(dir_ + name, GridPicture(*run.mapper(0).grid(), graph, 3));
}

Result<void> TraceWriter::Close(TeamRun& run) {
  if (std::fflush(lines_) != 0) return Error{"trace: cannot write " + dir_ + "/ticks.jsonl"};
  std::vector<report::Series> series;
  for (std::size_t i = 0; i < states_.size(); ++i) {
    for (const auto& [state, points] : states_[i]) {
      if (Productive(state)) continue;
      series.push_back({run.mapper(i).robot() + ": " + state, points});
      series.back().points.emplace_back(run.sim().time_s(), points.back().second);
    }
  }
  report::ChartOptions so;
  so.title = "Ticks without progress, per robot and reason (cumulative)";
  so.x_label = "sim time [s]";
  so.y_label = "ticks";
  so.width = 1000;
  so.height = 550;
  if (auto ok = WriteText(dir_ + "/states.svg", report::LineChart(series, so)); !ok) return ok;
  report::ChartOptions go;
  go.title = "Explorable area seen, within 1 m of the first robot's graph; its grid's flat ground 10-25 m away read as ground";
  go.x_label = "sim time [s]";
  go.y_label = "%";
  return WriteText(dir_ + "/graph.svg", report::LineChart({{"seen by a LiDAR", coverage_}, {"within 1 m of a graph vertex", graph_share_},
                                                           {"of the seen, within 1 m of a vertex", graph_of_seen_},
                                                           {"grid: flat ground 10-25 m away read as ground", grid_far_read_}},
                                                          go));
}

}  // namespace cairn::evaluation
