// cairn-mapping: one robot's stateful mapping service (keyframes, distributed loop closure, the
// replicated pose graph, the topological map and its fusion, frontiers) on the mission clock.
// State survives a restart through the store (--store).
#include <CLI/CLI.hpp>

#include "cairn/geometry/se3.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/sim/lidar.hpp"
#include "mapping_node.hpp"

int main(int argc, char** argv) {
  using cairn::mesh::ConfigError;
  cairn::mesh::ShutdownSignals signals;
  CLI::App app{"cairn-mapping: one robot's mapping service (keyframes, loop closure, pose graph, topological map)"};
  cairn::mapping_service::NodeOptions options;
  cairn::mapper::MapperConfig config;
  std::vector<std::string> team;
  bool realtime = false, direct = false;
  double sensor_height = 0.75;
  std::string starts;
  app.add_option("--robot", options.robot, "this robot's id")->required();
  app.add_option("--team", team, "every robot's id, the same list on every robot (comma separated)")->required()->delimiter(',');
  app.add_option("--store", options.store_path, "the robot's record store (SQLite); recovered on start");
  app.add_option("--descriptor", config.descriptor, "place descriptor: sga or sc++")->capture_default_str()->check(CLI::IsMember({"sga", "sc++"}));
  app.add_option("--kf-dist", config.kf_dist_m, "keyframe spacing [m]")->capture_default_str()->check(CLI::Range(0.1, 20.0));
  app.add_option("--kf-yaw", config.kf_yaw_deg, "keyframe turn [deg]")->capture_default_str()->check(CLI::Range(1.0, 180.0));
  app.add_option("--horizon", config.subgraph.horizon_m, "L, the topological map's update horizon [m]")->capture_default_str()->check(CLI::Range(5.0, 200.0));
  app.add_option("--merge-radius", config.fusion.merge_radius_m, "subgraph fusion merge radius [m]")->capture_default_str()->check(CLI::Range(0.05, 5.0));
  double max_step = config.traversability.max_step_m, max_slope = config.traversability.max_slope_deg;
  double radius = config.subgraph.robot.radius_m, height = config.traversability.robot_height_m;
  app.add_option("--max-step", max_step, "highest step the vehicle climbs [m]")->capture_default_str()->check(CLI::Range(0.01, 1.0));
  app.add_option("--max-slope", max_slope, "steepest ground the vehicle drives [deg]")->capture_default_str()->check(CLI::Range(1.0, 60.0));
  app.add_option("--robot-radius", radius, "footprint radius [m]")->capture_default_str()->check(CLI::Range(0.05, 5.0));
  app.add_option("--robot-height", height, "body height above the ground [m]")->capture_default_str()->check(CLI::Range(0.1, 5.0));
  app.add_option("--sensor-height", sensor_height, "LiDAR above the base [m]")->capture_default_str()->check(CLI::Range(0.0, 5.0));
  app.add_flag("--explore", options.explore, "run the exploration tick: allocate the team's tasks, select loops, refine the local path, drive");
  std::string planner = "mdvrp";
  bool no_loops = false;
  auto& x = options.exploration;
  app.add_option("--planner", planner, "global allocation: mdvrp (open routes, sum + lambda L_max) or mtsp (closed tours, the baseline)")
      ->capture_default_str()->check(CLI::IsMember({"mdvrp", "mtsp"}));
  app.add_flag("--no-loop-selection", no_loops, "plan without the loop selector (no loop waypoints)");
  bool no_refiner = false;
  app.add_flag("--no-refiner", no_refiner, "drive the graph path, without the TSP refiner's local plan");
  app.add_option("--lambda", x.lambda, "weight of the longest route in the allocation (Eq. 8)")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  app.add_option("--min-loop-utility", x.selector.min_utility, "information gain a loop waypoint must promise (0: the top K whatever they gain)")->capture_default_str()->check(CLI::Range(0.0, 1000.0));
  app.add_option("--max-loop-detour", x.max_loop_detour_m, "metres a loop waypoint may add to the drive (0: any)")->capture_default_str()->check(CLI::Range(0.0, 1000.0));
  app.add_option("--region", x.region_half_m, "half side of the local planning region R_p [m]")->capture_default_str()->check(CLI::Range(3.0, 100.0));
  app.add_option("--allocator-iterations", x.allocator_iterations, "the allocator's ruin-and-recreate rounds (no clock)")->capture_default_str()->check(CLI::Range(1, 100000));
  std::string lidar;
  app.add_option("--lidar", lidar, "take unorganized scans too (a driver's PointCloud2 of height 1), binned by ring or elevation into this LiDAR's range image: vlp16, hdl32, hdl64, os0-128, os1-64, os1-128, or rows:fov_up_deg:fov_down_deg[:cols]");
  app.add_option("--absent-after", options.absent_after_s, "a peer silent this long [s] has its tasks shared out")->capture_default_str()->check(CLI::Range(1.0, 3600.0));
  app.add_option("--allocator", options.allocator, "allocator instance to call (default <robot>/allocator)");
  app.add_option("--loop-selector", options.loop_selector, "loop selector instance to call (default <robot>/loop_selector)");
  app.add_option("--refiner", options.refiner, "TSP refiner instance to call (default <robot>/tsp_refiner)");
  app.add_option("--starts", starts, "known start poses 'x,y,yaw;...' in --team order, in one deployment frame (default: unknown, robots are tied by loop closures only)");
  bool no_loop_closure = false;
  app.add_flag("--no-loop-closure", no_loop_closure, "odometry only: no descriptors sent, no loops sought (the standalone-LIO baseline)");
  bool no_ground_lock = false;
  app.add_flag("--no-ground-lock", no_ground_lock, "keyframes keep their odometry's height (no laying of their ground on the map's)");
  app.add_flag("--dense-baseline", config.dense_baseline, "also broadcast every keyframe cloud (DCL-SLAM style, for comparison)");
  app.add_flag("--direct", direct, "team messages straight on cairn/team/* (real robots) instead of through the radio relay");
  app.add_flag("--realtime", realtime, "follow a real-time clock instead of joining the lockstep");
  CLI11_PARSE(app, argc, argv);
  return cairn::mesh::ServiceMain("mapping", [&](cairn::mesh::Domain& domain) {
    if (auto ok = cairn::mesh::ValidateRobotIds(team); !ok) throw ConfigError("--team: " + ok.error());
    if (!lidar.empty()) {
      const auto model = cairn::sim::LidarPreset(lidar);
      if (!model) throw ConfigError("--lidar: " + model.error());
      options.lidar = cairn::place_recognition::BeamLayout{model->rows(), model->columns, model->elevation_deg.front(), model->elevation_deg.back()};
    }
    if (std::find(team.begin(), team.end(), options.robot) == team.end()) throw ConfigError("--robot '" + options.robot + "' is not in --team");
    config.team = team;
    config.loop_closure = !no_loop_closure;
    config.ground_lock.enabled = !no_ground_lock;
    if (!starts.empty()) {
      const auto poses = cairn::geometry::ParsePlanarPoses(starts);
      if (!poses) throw ConfigError("--starts: " + poses.error());
      if (poses->size() != team.size()) {
        throw ConfigError("--starts: " + std::to_string(poses->size()) + " poses for a team of " + std::to_string(team.size()));
      }
      for (std::size_t i = 0; i < team.size(); ++i) {
        const Eigen::Vector3d& p = (*poses)[i];
        config.starts[team[i]] = cairn::geometry::PlanarPose(p.x(), p.y(), p.z());
      }
    }
    cairn::mapper::SetVehicleLimits(config, max_step, max_slope, radius, height);
    config.T_base_sensor = Eigen::Isometry3d(Eigen::Translation3d(0, 0, sensor_height));
    options.lockstep = !realtime;
    if (options.allocator.empty()) options.allocator = options.robot + "/allocator";
    if (options.loop_selector.empty()) options.loop_selector = options.robot + "/loop_selector";
    if (options.refiner.empty()) options.refiner = options.robot + "/tsp_refiner";
    x.mdvrp = planner == "mdvrp";
    x.loop_aware = !no_loops;
    x.refine = !no_refiner;
    options.team_mode = direct ? cairn::mesh::TeamMode::kDirect : cairn::mesh::TeamMode::kRelay;
    cairn::mesh::ServiceHost host(domain, {"mapping", options.robot, "", false}, {.serialize_handlers = true});
    auto node = cairn::mapping_service::MappingNode::Create(host, options, config);
    if (!node) throw ConfigError(node.error());
    return host.Run(&signals);
  });
}
