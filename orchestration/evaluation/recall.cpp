#include "evaluation/recall.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numeric>
#include <set>

#include "cairn/place_recognition/database.hpp"
#include "cairn/place_recognition/sga.hpp"
#include "cairn/sim/lidar.hpp"
#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/rng.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/worldgen.hpp"
#include "report/svg_plot.hpp"

namespace cairn::recall {
namespace {

using Steady = std::chrono::steady_clock;
namespace pr = place_recognition;

struct Keyframe {
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
  Eigen::Vector3d place = Eigen::Vector3d::Zero();  ///< where revisits are measured: (x, y, 0) in a world, the pose's position from a file
  double stamp = 0;
  std::vector<sim::RobotBody> others;  ///< other robots in view (dynamic occlusion)
};

struct Scenario {
  std::string name;
  std::shared_ptr<const sim::World> db_world, query_world;
  std::vector<Keyframe> db, queries;
  bool single_session = false;  ///< queries are the database itself, matched against older keyframes
};

const std::vector<std::string> kScenarios = {"kitti00", "kitti05", "lateral", "reverse", "crossing", "occlusion"};

Keyframe At(const sim::World& w, double x, double y, double yaw, double stamp, double height) {
  Keyframe k;
  k.place = Eigen::Vector3d(x, y, 0);
  k.stamp = stamp;
  k.T_world_sensor.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  k.T_world_sensor.translation() = Eigen::Vector3d(x, y, w.terrain.Height(x, y) + height);
  return k;
}

// Poses every `spacing` metres along a route, up to `max_len` metres (0: all).
std::vector<std::pair<sim::Pose2, double>> Resample(const sim::World& w, double spacing, double max_len) {
  std::vector<std::pair<sim::Pose2, double>> out;
  if (w.routes.empty()) return out;
  const auto& route = w.routes[0];
  double since = spacing, total = 0;
  for (std::size_t i = 0; i < route.size(); ++i) {
    if (i > 0) {
      const double d = std::hypot(route[i].x - route[i - 1].x, route[i].y - route[i - 1].y);
      since += d;
      total += d;
    }
    if (max_len > 0 && total > max_len) break;
    if (since >= spacing) {
      since = 0;
      out.emplace_back(route[i], i < w.route_times.size() ? w.route_times[i] : 0.1 * static_cast<double>(i));
    }
  }
  return out;
}

Result<std::shared_ptr<sim::World>> Kitti(const RecallOptions& o, const std::string& seq) {
  auto w = sim::MakeWorld({"kitti", 'S', o.seed, o.kitti_dir + "/" + seq + ".txt"});
  if (!w) return Error{w.error()};
  return std::make_shared<sim::World>(std::move(*w));
}

// The same world with its cars moved: some gone, some shifted along the road, some new ones.
std::shared_ptr<sim::World> MoveCars(const sim::World& w, std::uint64_t seed) {
  auto out = std::make_shared<sim::World>(w);
  sim::Stream rng(seed, 77);
  std::vector<sim::Box> boxes;
  for (const sim::Box& b : w.boxes) {
    if (b.material != sim::Material::kCar) {
      boxes.push_back(b);
      continue;
    }
    const double u = rng.Uniform();
    if (u < 0.35) continue;  // drove away
    sim::Box moved = b;
    if (u < 0.7) {
      const double d = rng.Uniform(2, 6) * (rng.Uniform() < 0.5 ? -1 : 1);
      moved.center += Eigen::Vector3d(std::cos(b.yaw) * d, std::sin(b.yaw) * d, 0);
    }
    boxes.push_back(moved);
    if (rng.Uniform() < 0.3) {  // a newcomer parks a car length behind
      sim::Box extra = b;
      extra.center -= Eigen::Vector3d(std::cos(b.yaw), std::sin(b.yaw), 0) * (b.size.x() + 1.5);
      boxes.push_back(extra);
    }
  }
  out->boxes = std::move(boxes);
  return out;
}

bool FreeAt(const sim::NavGrid& nav, double x, double y) { return nav.Drivable(x, y) && nav.Clearance(x, y) > 0.8; }

Result<Scenario> Build(const std::string& name, const RecallOptions& o) {
  Scenario s;
  s.name = name;
  const double h = o.sensor_height_m;
  sim::Stream rng(o.seed, std::hash<std::string>{}(name));
  auto cap = [&](std::vector<Keyframe>& v) {
    if (o.max_keyframes > 0 && v.size() > o.max_keyframes) v.resize(o.max_keyframes);
  };
  if (name == "kitti00" || name == "kitti05") {
    auto w = Kitti(o, name.substr(5));
    if (!w) return Error{w.error()};
    s.db_world = s.query_world = *w;
    s.single_session = true;
    for (const auto& [p, t] : Resample(**w, o.keyframe_spacing_m, 0)) s.db.push_back(At(**w, p.x, p.y, p.yaw, t, h));
    cap(s.db);
    s.queries = s.db;
    return s;
  }
  if (name == "lateral" || name == "reverse" || name == "occlusion") {
    auto w = Kitti(o, "00");
    if (!w) return Error{w.error()};
    s.db_world = *w;
    s.query_world = name == "occlusion" ? MoveCars(**w, o.seed) : s.db_world;
    sim::Scene scene(*s.query_world);
    sim::NavParams np;
    np.cell_m = 0.5;
    const sim::NavGrid nav(*s.query_world, scene, np);
    const auto route = Resample(**w, o.keyframe_spacing_m, o.segment_m);
    double travelled = 0;
    for (std::size_t i = 0; i < route.size(); ++i) {
      const auto& [p, t] = route[i];
      s.db.push_back(At(**w, p.x, p.y, p.yaw, t, h));
      const Eigen::Vector2d left(-std::sin(p.yaw), std::cos(p.yaw)), ahead(std::cos(p.yaw), std::sin(p.yaw));
      travelled += o.keyframe_spacing_m;
      double offset = 0, yaw = p.yaw;
      if (name == "lateral") {
        const int chunk = static_cast<int>(travelled / 60.0);  // 2, 4, 6, 8 m, switching every 60 m
        offset = 2.0 * (1 + chunk % 4) * ((chunk / 4) % 2 ? -1 : 1);
      } else if (name == "reverse") {
        offset = rng.Uniform(-2, 2);
        yaw += M_PI;
      } else {
        offset = rng.Uniform(-1, 1);
      }
      const Eigen::Vector2d q = Eigen::Vector2d(p.x, p.y) + offset * left;
      if (!FreeAt(nav, q.x(), q.y())) continue;
      Keyframe k = At(*s.query_world, q.x(), q.y(), yaw, 1000.0 + t, h);
      if (name == "occlusion") {
        for (double side : {1.0, -1.0}) {  // two robots of the team, ahead and behind
          const Eigen::Vector2d b = q + side * rng.Uniform(4, 8) * ahead + rng.Uniform(-1.5, 1.5) * left;
          sim::RobotBody body;
          body.T_world_body.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
          body.T_world_body.translation() = Eigen::Vector3d(b.x(), b.y(), s.query_world->terrain.Height(b.x(), b.y()));
          body.size = Eigen::Vector3d(0.9, 0.6, 0.8);
          k.others.push_back(body);
        }
      }
      s.queries.push_back(k);
    }
    cap(s.db);
    cap(s.queries);
    return s;
  }
  if (name == "crossing") {
    auto w = sim::MakeWorld({"urban", 'M', o.seed, ""});
    if (!w) return Error{w.error()};
    auto world = std::make_shared<sim::World>(std::move(*w));
    s.db_world = s.query_world = world;
    sim::Scene scene(*world);
    sim::NavParams np;
    np.cell_m = 0.25;
    const sim::NavGrid nav(*world, scene, np);
    // Pairs of straight drivable lines +-24 m long that cross at right angles: robot A drives one,
    // robot B the other; only the keyframes near the crossing revisit.
    const double half = 24.0;
    auto line_free = [&](const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
      for (double u = -half; u <= half; u += 1.0) {
        const Eigen::Vector2d p = c + u * d;
        if (!FreeAt(nav, p.x(), p.y())) return false;
      }
      return true;
    };
    std::vector<Eigen::Vector2d> centres;
    double stamp = 0;
    for (int attempt = 0; attempt < 200000 && centres.size() < 40; ++attempt) {
      const Eigen::Vector2d c(rng.Uniform(world->min.x(), world->max.x()), rng.Uniform(world->min.y(), world->max.y()));
      const double yaw = rng.Uniform() < 0.5 ? 0.0 : rng.Uniform(0, M_PI);
      const Eigen::Vector2d d(std::cos(yaw), std::sin(yaw)), e(-std::sin(yaw), std::cos(yaw));
      if (!FreeAt(nav, c.x(), c.y()) || !line_free(c, d) || !line_free(c, e)) continue;
      if (std::any_of(centres.begin(), centres.end(), [&](const Eigen::Vector2d& o2) { return (o2 - c).norm() < half; })) continue;
      centres.push_back(c);
      const double dir_b = rng.Uniform() < 0.5 ? 1.0 : -1.0;
      for (double u = -half; u <= half + 1e-9; u += o.keyframe_spacing_m) {
        const Eigen::Vector2d a = c + u * d, b = c + dir_b * u * e;
        s.db.push_back(At(*world, a.x(), a.y(), yaw, stamp, h));
        s.queries.push_back(At(*world, b.x(), b.y(), yaw + dir_b * M_PI / 2, 1000 + stamp, h));
        stamp += 0.3;
      }
    }
    cap(s.db);
    cap(s.queries);
    if (centres.empty()) return Error{"crossing: no crossing streets found in urban-M"};
    return s;
  }
  return Error{"unknown scenario '" + name + "'"};
}


std::vector<pr::OrganizedScan> CastAll(const sim::World& world, const std::vector<Keyframe>& kfs, const sim::LidarModel& model,
                                       std::uint64_t noise_seed) {
  sim::Scene scene(world);
  const sim::BeamTable beams = sim::MakeBeamTable(model);
  std::vector<pr::OrganizedScan> out(kfs.size());
  const bool bodies = std::any_of(kfs.begin(), kfs.end(), [](const Keyframe& k) { return !k.others.empty(); });
  if (bodies) {  // robot bodies move per scan: one scene state at a time
    for (std::size_t i = 0; i < kfs.size(); ++i) {
      scene.SetRobots(kfs[i].others);
      out[i] = pr::ToOrganizedScan(sim::CastScan(scene, model, beams, kfs[i].T_world_sensor, -1, noise_seed + i));
    }
    return out;
  }
  tbb::parallel_for(std::size_t{0}, kfs.size(), [&](std::size_t i) {
    out[i] = pr::ToOrganizedScan(sim::CastScan(scene, model, beams, kfs[i].T_world_sensor, -1, noise_seed + i));
  });
  return out;
}

RecallRow Evaluate(const Scenario& s, const std::string& lidar, const std::string& method_name,
                   const std::vector<pr::OrganizedScan>& db_scans, const std::vector<pr::OrganizedScan>& q_scans,
                   const RecallOptions& o) {
  RecallRow row;
  row.scenario = s.name;
  row.lidar = lidar;
  row.method = method_name;
  const auto method = pr::MakeDescriptor(method_name);
  row.wire_bytes = method->WireBytes();
  auto describe = [&](const std::vector<pr::OrganizedScan>& scans, std::vector<pr::Descriptor>& out, double& ms) {
    out.resize(scans.size());
    std::vector<double> t(scans.size());
    tbb::parallel_for(std::size_t{0}, scans.size(), [&](std::size_t i) {
      const auto t0 = Steady::now();
      out[i] = method->Describe(scans[i]);
      t[i] = std::chrono::duration<double, std::milli>(Steady::now() - t0).count();
    });
    ms += std::accumulate(t.begin(), t.end(), 0.0);
  };
  std::vector<pr::Descriptor> db_desc, own_queries;
  double describe_ms = 0;
  describe(db_scans, db_desc, describe_ms);
  if (!s.single_session) describe(q_scans, own_queries, describe_ms);
  const std::vector<pr::Descriptor>& q_desc = s.single_session ? db_desc : own_queries;  // single session: the database queries itself
  const std::size_t described = db_desc.size() + own_queries.size();
  row.describe_ms = described ? describe_ms / static_cast<double>(described) : 0;
  std::size_t ambiguous = 0;
  for (const auto* list : {&db_desc, &own_queries}) {
    for (const auto& d : *list) ambiguous += !d.alternate_data.empty();
  }
  row.ambiguous = described ? static_cast<double>(ambiguous) / static_cast<double>(described) : 0;

  pr::PlaceDatabase db(*method);
  for (std::size_t i = 0; i < db_desc.size(); ++i) {
    pr::Descriptor copy = db_desc[i];
    (void)db.Add(std::move(copy), {0, i, s.db[i].stamp});
  }
  row.database = db.size();
  const double r2 = o.revisit_radius_m * o.revisit_radius_m;
  std::vector<int> has(s.queries.size(), 0), hit1(s.queries.size(), 0), hitp(s.queries.size(), 0);
  std::vector<double> qms(s.queries.size(), 0);
  tbb::parallel_for(std::size_t{0}, s.queries.size(), [&](std::size_t qi) {
    const Keyframe& q = s.queries[qi];
    const double cutoff = s.single_session ? q.stamp - o.exclusion_s : 1e300;
    std::size_t admissible = 0;
    bool revisit = false;
    for (const Keyframe& k : s.db) {
      if (k.stamp >= cutoff) continue;
      ++admissible;
      revisit = revisit || (k.place - q.place).squaredNorm() <= r2;
    }
    if (!revisit) return;
    has[qi] = 1;
    const std::size_t top = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(0.01 * static_cast<double>(admissible))));
    const auto t0 = Steady::now();
    const auto matches = db.Query(q_desc[qi], top, [&](const pr::PlaceEntry& e) { return e.stamp < cutoff; });
    qms[qi] = std::chrono::duration<double, std::milli>(Steady::now() - t0).count();
    for (std::size_t m = 0; m < matches.size(); ++m) {
      const bool ok = (s.db[db.entry(matches[m].entry).keyframe].place - q.place).squaredNorm() <= r2;
      if (ok && m == 0) hit1[qi] = 1;
      if (ok) hitp[qi] = 1;
    }
  });
  row.queries = static_cast<std::size_t>(std::accumulate(has.begin(), has.end(), 0));
  if (row.queries) {
    row.ar1 = std::accumulate(hit1.begin(), hit1.end(), 0) / static_cast<double>(row.queries);
    row.ar1pct = std::accumulate(hitp.begin(), hitp.end(), 0) / static_cast<double>(row.queries);
    row.query_ms = std::accumulate(qms.begin(), qms.end(), 0.0) / static_cast<double>(row.queries);
  }
  return row;
}

}  // namespace

std::vector<std::string> ScenarioNames() { return kScenarios; }

Result<RecallReport> RunRecall(const RecallOptions& o) {
  const std::vector<std::string> names = o.scenarios.empty() ? kScenarios : o.scenarios;
  for (const auto& n : names) {
    if (std::find(kScenarios.begin(), kScenarios.end(), n) == kScenarios.end()) {
      return Error{"unknown scenario '" + n + "' (kitti00, kitti05, lateral, reverse, crossing, occlusion)"};
    }
  }
  for (const auto& m : o.methods) {
    if (!pr::MakeDescriptor(m)) return Error{"unknown descriptor '" + m + "' (sga, sc++, iris; SGA variants sga-range, sga-mixed, sga-single, sga-ringkey)"};
  }
  std::vector<sim::LidarModel> models;
  for (const auto& l : o.lidars) {
    auto m = sim::LidarPreset(l);
    if (!m) return Error{m.error()};
    models.push_back(*m);
  }
  auto say = [&](const std::string& line) {
    if (o.progress) o.progress(line);
  };
  RecallReport report;
  report.revisit_radius_m = o.revisit_radius_m;
  for (const auto& name : names) {
    const auto t0 = Steady::now();
    auto s = Build(name, o);
    if (!s) return Error{s.error()};
    say(name + ": " + std::to_string(s->db.size()) + " database and " + std::to_string(s->queries.size()) + " query keyframes (" +
        std::to_string(std::chrono::duration<double>(Steady::now() - t0).count()).substr(0, 4) + " s to build)");
    for (std::size_t li = 0; li < models.size(); ++li) {
      const auto t1 = Steady::now();
      const auto db_scans = CastAll(*s->db_world, s->db, models[li], o.seed * 1000003);
      const auto q_scans = s->single_session ? std::vector<pr::OrganizedScan>{} : CastAll(*s->query_world, s->queries, models[li], o.seed * 2000003);
      say("  " + o.lidars[li] + ": scans cast in " + std::to_string(std::chrono::duration<double>(Steady::now() - t1).count()).substr(0, 4) + " s");
      for (const auto& m : o.methods) {
        const auto t2 = Steady::now();
        RecallRow row = Evaluate(*s, o.lidars[li], m, db_scans, s->single_session ? db_scans : q_scans, o);
        char line[256];
        std::snprintf(line, sizeof line, "    %-5s AR@1 %5.1f%%  AR@1%% %5.1f%%  (%zu queries, %.1f s)", m.c_str(), 100 * row.ar1,
                      100 * row.ar1pct, row.queries, std::chrono::duration<double>(Steady::now() - t2).count());
        say(line);
        report.rows.push_back(row);
      }
    }
  }
  return report;
}

Result<RecallReport> RecallOnSequence(const std::vector<pr::OrganizedScan>& scans, const std::vector<Eigen::Vector3d>& positions,
                                      const std::vector<double>& stamps, const std::string& lidar, const RecallOptions& o) {
  if (scans.size() != positions.size() || scans.size() != stamps.size()) {
    return Error{std::to_string(scans.size()) + " scans, " + std::to_string(positions.size()) + " poses and " + std::to_string(stamps.size()) +
                 " times: one of each per scan"};
  }
  for (const auto& m : o.methods) {
    if (!pr::MakeDescriptor(m)) return Error{"unknown descriptor '" + m + "'"};
  }
  Scenario s;
  s.name = "sequence";
  s.single_session = true;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    Keyframe k;
    k.place = positions[i];
    k.stamp = stamps[i];
    s.db.push_back(k);
  }
  s.queries = s.db;
  RecallReport report;
  report.revisit_radius_m = o.revisit_radius_m;
  for (const auto& m : o.methods) report.rows.push_back(Evaluate(s, lidar, m, scans, scans, o));
  return report;
}

double MeanRecall(const RecallReport& r, const std::string& method, bool top1) {
  double sum = 0;
  int n = 0;
  for (const auto& row : r.rows) {
    if (row.method != method || row.queries == 0) continue;
    sum += top1 ? row.ar1 : row.ar1pct;
    ++n;
  }
  return n ? sum / n : 0.0;
}

std::string FormatTable(const RecallReport& r) {
  std::vector<std::string> methods;
  std::vector<std::pair<std::string, std::string>> keys;
  for (const auto& row : r.rows) {
    if (std::find(methods.begin(), methods.end(), row.method) == methods.end()) methods.push_back(row.method);
    const auto k = std::make_pair(row.scenario, row.lidar);
    if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  }
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-10s %-6s %7s", "scenario", "lidar", "queries");
  out += buf;
  for (const auto& m : methods) {
    std::snprintf(buf, sizeof buf, "  %15s", (m + " AR@1/1%").c_str());
    out += buf;
  }
  out += "\n";
  for (const auto& [scenario, lidar] : keys) {
    std::size_t queries = 0;
    std::string cells;
    for (const auto& m : methods) {
      for (const auto& row : r.rows) {
        if (row.scenario == scenario && row.lidar == lidar && row.method == m) {
          queries = row.queries;
          std::snprintf(buf, sizeof buf, "  %7.1f / %5.1f", 100 * row.ar1, 100 * row.ar1pct);
          cells += buf;
        }
      }
    }
    std::snprintf(buf, sizeof buf, "%-10s %-6s %7zu", scenario.c_str(), lidar.c_str(), queries);
    out += buf + cells + "\n";
  }
  std::snprintf(buf, sizeof buf, "%-10s %-6s %7s", "mean", "", "");
  out += buf;
  for (const auto& m : methods) {
    std::snprintf(buf, sizeof buf, "  %7.1f / %5.1f", 100 * MeanRecall(r, m, true), 100 * MeanRecall(r, m, false));
    out += buf;
  }
  out += "\n\nper descriptor: describe ms/scan (one core), query ms, wire bytes";
  for (const auto& m : methods) {
    double d = 0, q = 0, amb = 0;
    std::size_t bytes = 0;
    int n = 0;
    for (const auto& row : r.rows) {
      if (row.method != m) continue;
      d += row.describe_ms;
      q += row.query_ms;
      amb += row.ambiguous;
      bytes = row.wire_bytes;
      ++n;
    }
    if (!n) continue;
    std::snprintf(buf, sizeof buf, "\n  %-5s %7.2f ms %7.2f ms %8zu B", m.c_str(), d / n, q / n, bytes);
    out += buf;
    if (m == "sga") {
      std::snprintf(buf, sizeof buf, "   (%.1f%% of scans kept a second alignment)", 100 * amb / n);
      out += buf;
    }
  }
  out += "\n";
  return out;
}

std::string RecallChart(const RecallReport& r) {
  // One group of bars per scenario and LiDAR, one bar per method: AR@1 in percent.
  std::vector<std::string> cases, methods;
  for (const auto& row : r.rows) {
    const std::string c = row.scenario + "/" + row.lidar;
    if (std::find(cases.begin(), cases.end(), c) == cases.end()) cases.push_back(c);
    if (std::find(methods.begin(), methods.end(), row.method) == methods.end()) methods.push_back(row.method);
  }
  std::vector<report::BarSeries> series;
  for (const auto& m : methods) series.push_back({m, std::vector<double>(cases.size(), std::nan(""))});
  for (const auto& row : r.rows) {
    const auto c = std::find(cases.begin(), cases.end(), row.scenario + "/" + row.lidar) - cases.begin();
    const auto m = std::find(methods.begin(), methods.end(), row.method) - methods.begin();
    series[static_cast<std::size_t>(m)].values[static_cast<std::size_t>(c)] = 100 * row.ar1;
  }
  report::ChartOptions c;
  c.title = "AR@1 per scenario and LiDAR (revisit radius " + std::to_string(static_cast<int>(std::lround(r.revisit_radius_m))) + " m)";
  c.x_label = "scenario / LiDAR";
  c.y_label = "AR@1 [%]";
  c.width = 160 + 90 * static_cast<int>(std::max<std::size_t>(cases.size(), 4));
  return report::BarChart(cases, series, c);
}

}  // namespace cairn::recall
