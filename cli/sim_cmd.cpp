// cairn sim worlds | render | scan: look at the simulator's worlds and scans without a mission.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cairn/mesh/endpoint.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/sim.reflect.hpp"
#include "cairn/sim/lidar.hpp"
#include "cairn/wire/sample.hpp"
#include "nav_msgs/msg/Path.reflect.hpp"
#include "cairn/sim/navgrid.hpp"
#include "cairn/sim/render.hpp"
#include "cairn/sim/scene.hpp"
#include "cairn/sim/worldgen.hpp"
#include "context.hpp"

namespace cairn::cli {
namespace {

struct WorldFlags {
  std::string world = "urban";
  std::string size = "S";
  std::uint64_t seed = 1;
  std::string file;
};

void AddWorldFlags(CLI::App* cmd, WorldFlags& f) {
  cmd->add_option("--world", f.world, "world generator (see `cairn sim worlds`)")->capture_default_str();
  cmd->add_option("--size", f.size, "S, M or L (about 60, 150, 400 m)")->capture_default_str();
  cmd->add_option("--seed", f.seed, "world seed")->capture_default_str();
  cmd->add_option("--file", f.file, "kitti: the poses file; file: the world file");
}

sim::World MakeWorldOrFail(const WorldFlags& f) {
  if (f.size.size() != 1) throw Failure("--size '" + f.size + "': expected S, M or L", 2);
  auto w = sim::MakeWorld({f.world, f.size[0], f.seed, f.file});
  if (!w) throw Failure(w.error(), 2);
  return std::move(*w);
}

// "x,y,yaw" -> numbers
std::vector<double> ParseNumbers(const std::string& text, std::size_t count, const std::string& flag) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      throw Failure(flag + " '" + text + "': '" + tok + "' is not a number", 2);
    }
  }
  if (v.size() != count) throw Failure(flag + " '" + text + "': expected " + std::to_string(count) + " comma-separated numbers", 2);
  return v;
}

std::vector<sim::Trajectory> ReadTum(const std::vector<std::string>& files) {
  std::vector<sim::Trajectory> out;
  for (const auto& f : files) {
    std::ifstream in(f);
    if (!in) throw Failure("--trajectory " + f + ": cannot open", 2);
    sim::Trajectory t;
    t.label = f;
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ss(line);
      double ts, x, y;
      if (!(ss >> ts >> x >> y)) throw Failure(f + ":" + std::to_string(n) + ": not a TUM line (t x y z qx qy qz qw)", 2);
      t.points.emplace_back(x, y);
    }
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace

void AddSimCommands(CLI::App& app, Context& ctx) {
  auto* simc = app.add_subcommand("sim", "look at the simulator's worlds and scans");
  simc->require_subcommand(1);

  simc->add_subcommand("worlds", "the world generators")->callback([] {
    std::vector<std::vector<std::string>> rows = {{"WORLD", "WHAT"}};
    for (const auto& w : sim::WorldCatalog()) rows.push_back({w.name, w.summary});
    PrintTable(rows);
    std::cout << "\nsizes: S (60 m), M (150 m), L (400 m); LiDARs:";
    for (const auto& n : sim::LidarPresetNames()) std::cout << " " << n;
    std::cout << "\n";
  });

  static WorldFlags rf;
  static std::string render_out = "world.png";
  static double mpp = 0;
  static std::vector<std::string> trajectories;
  auto* render = simc->add_subcommand("render", "a top-down PNG of a world (obstacles, explorable ground, starts)");
  AddWorldFlags(render, rf);
  render->add_option("-o,--out", render_out, "PNG file")->capture_default_str();
  render->add_option("--resolution", mpp, "metres per pixel (default: 0.1, 0.2 for L)")->check(CLI::Range(0.02, 5.0));
  render->add_option("--trajectory", trajectories, "TUM trajectories to draw (repeatable)");
  render->callback([] {
    sim::World world = MakeWorldOrFail(rf);
    const auto t0 = std::chrono::steady_clock::now();
    sim::Scene scene(world);
    sim::NavParams nav_params;
    if (world.max.x() - world.min.x() > 250) nav_params.cell_m = 0.2;
    sim::NavGrid nav(world, scene, nav_params);
    sim::RenderOptions o;
    o.metres_per_pixel = mpp > 0 ? mpp : nav_params.cell_m;
    o.trajectories = ReadTum(trajectories);
    if (auto r = sim::WritePng(render_out, sim::RenderTopDown(world, nav, o)); !r) throw Failure(r.error());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s: %.0f x %.0f m, %zu primitives, %zu triangles, explorable %.0f m^2 (%.1f%%); %s in %.1f s\n",
                world.name.c_str(), world.max.x() - world.min.x(), world.max.y() - world.min.y(), world.PrimitiveCount(),
                scene.triangle_count(), nav.ExplorableArea(),
                100.0 * nav.ExplorableArea() / ((world.max.x() - world.min.x()) * (world.max.y() - world.min.y())),
                render_out.c_str(), s);
  });

  static std::string drive_robot, drive_to, drive_frame = "world";
  static int drive_wait_ms = 5000;
  auto* drive = simc->add_subcommand("drive", "send a robot a path (a running cairn-sim follows it)");
  drive->add_option("ROBOT", drive_robot, "robot id")->required();
  drive->add_option("--to", drive_to, "waypoints 'x,y;x,y;...' [m]")->required();
  drive->add_option("--frame", drive_frame, "world, map or <robot>/odom")->capture_default_str();
  drive->add_option("--wait-ms", drive_wait_ms, "how long to wait for the simulator")->capture_default_str();
  drive->callback([&ctx] {
    if (auto ok = mesh::ValidateRobotId(drive_robot); !ok) throw Failure(ok.error(), 2);
    std::vector<Eigen::Vector2d> pts;
    std::stringstream ss(drive_to);
    std::string item;
    while (std::getline(ss, item, ';')) {
      const auto v = ParseNumbers(item, 2, "--to");
      pts.emplace_back(v[0], v[1]);
    }
    if (pts.empty()) throw Failure("--to: no waypoints", 2);
    mesh::Writer<nav_msgs_msg_dds__Path_> w(ctx.participant(), mesh::RosTopic(drive_robot, "plan"), mesh::QosProfile::kReliableState);
    if (!w.WaitForReaders(1, std::chrono::milliseconds(drive_wait_ms))) {
      throw Failure("no simulator reads " + mesh::RosTopic(drive_robot, "plan") + " (is a mission running on this tag?)");
    }
    wire::Owned<nav_msgs_msg_dds__Path_> path;
    const auto now = std::chrono::system_clock::now().time_since_epoch();
    path->header.stamp.sec = static_cast<std::int32_t>(std::chrono::duration_cast<std::chrono::seconds>(now).count());
    wire::SetString(path->header.frame_id, drive_frame);
    auto poses = wire::Resize(path->poses, static_cast<std::uint32_t>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) {
      wire::SetString(poses[i].header.frame_id, drive_frame);
      poses[i].pose.position = {pts[i].x(), pts[i].y(), 0.0};
      poses[i].pose.orientation.w = 1;
    }
    if (auto r = w.Write(*path); !r) throw Failure(r.error());
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let reliable delivery finish
    std::printf("%s: path of %zu waypoints in frame %s sent\n", drive_robot.c_str(), pts.size(), drive_frame.c_str());
  });

  static WorldFlags sf;
  static std::string pose = "0,0,0";
  static std::string lidar = "vlp16";
  static std::string scan_out = "scan.pcd";
  static bool no_noise = false;
  static double height = 0.75;
  static std::string range_png;
  auto* scan = simc->add_subcommand("scan", "one LiDAR scan at a pose, as an organized PCD");
  AddWorldFlags(scan, sf);
  scan->add_option("--pose", pose, "x,y,yaw of the vehicle [m, m, rad]; the sensor sits --height above the ground")->capture_default_str();
  scan->add_option("--lidar", lidar, "vlp16, hdl32, hdl64, os0-128, os1-64, os1-128, or rows:fov_up_deg:fov_down_deg[:cols]")->capture_default_str();
  scan->add_option("--height", height, "sensor height above the ground [m]")->capture_default_str()->check(CLI::Range(0.1, 5.0));
  scan->add_flag("--no-noise", no_noise, "exact ranges, no dropouts");
  scan->add_option("-o,--out", scan_out, "PCD file")->capture_default_str();
  scan->add_option("--range-image", range_png, "also write the range image as a PNG");
  scan->callback([] {
    const auto p = ParseNumbers(pose, 3, "--pose");
    auto model = sim::LidarPreset(lidar);
    if (!model) throw Failure("--lidar: " + model.error(), 2);
    sim::World world = MakeWorldOrFail(sf);
    sim::Scene scene(world);
    const double ground = world.terrain.Height(p[0], p[1]);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(p[2], Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(p[0], p[1], ground + height);
    const auto t0 = std::chrono::steady_clock::now();
    const sim::Scan s = sim::CastScan(scene, *model, T, -1, 1, !no_noise);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (auto r = sim::WritePcd(scan_out, s); !r) throw Failure(r.error());
    if (!range_png.empty()) {
      if (auto r = sim::WritePng(range_png, sim::RenderRangeImage(s, model->max_range_m / 2)); !r) throw Failure(r.error());
    }
    std::printf("%s: %d x %d %s scan at (%.2f, %.2f, %.2f), %zu returns, %.1f ms\n", scan_out.c_str(), s.rows, s.cols,
                lidar.c_str(), p[0], p[1], p[2], s.returns(), ms);
  });
}

}  // namespace cairn::cli
