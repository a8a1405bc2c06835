// One robot's mapping core (paper Sec. III): keyframes from scans and odometry, a descriptor per
// keyframe, intra- and inter-robot loop closure, the replicated pose graph of every robot's
// keyframes, the local voxel map and traversability, the topological subgraph and its deltas,
// the fused team graph, and frontier viewpoints. Pure: messages in, messages out (TakeOutbox),
// records to persist out (TakeRecords); the service does the DDS and the store.
//
// Distributed loop closure (Sec. III-B): a new keyframe's odometry and descriptor go to every
// robot. A robot that receives a descriptor queries its own keyframes, and for a match within
// the gate asks the owner for the keyframe's cloud, registers it against its own keyframe (GICP
// from the descriptors' relative yaw, or from the current estimate when the two frames are
// already tied) and runs the verification gates; an accepted loop goes to every robot, and every
// robot adds every loop to its replicated graph and re-optimizes (PCM keeps outliers out).
//
// Frames: the world frame of this robot is its odometry frame, its first keyframe held at its
// odometry pose by a prior: level, as the odometry is (MapperConfig::gravity_sigma_rad). With
// known start poses (MapperConfig::starts) a peer's first keyframe is tied to ours by a start
// edge; otherwise its keyframes float in their own component until a loop ties them to ours. Only
// tied robots' subgraphs are fused (an untied anchor has no pose in our frame).
//
// Recovery: every record (own keyframes with descriptor and cloud, loops, deltas, the peers'
// odometry and deltas) replayed in order through Replay rebuilds the same state. Not thread-safe.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cairn/frontier/frontier.hpp"
#include "cairn/geometry/trajectory.hpp"
#include "cairn/mapper/messages.hpp"
#include "cairn/place_recognition/database.hpp"
#include "cairn/place_recognition/scan.hpp"
#include "cairn/pose_graph/optimizer.hpp"
#include "cairn/registration/gicp.hpp"
#include "cairn/registration/verify.hpp"
#include "cairn/result.hpp"
#include "cairn/topo/fused_graph.hpp"
#include "cairn/topo/subgraph.hpp"
#include "cairn/topo/traversability.hpp"
#include "cairn/topo/voxel_map.hpp"

namespace cairn::mapper {

struct MapperConfig {
  std::vector<std::string> team;          ///< every robot's id, the same list (and order) on every robot
  double kf_dist_m = 1.0;                 ///< a keyframe every this far ... [m]
  double kf_yaw_deg = 15.0;               ///< ... or this much turn [deg] ...
  double kf_still_s = 10.0;               ///< ... or this long since the last one (a waiting robot's map stays fresh: peers that stood by leave) [s], 0: never
  Eigen::Isometry3d T_base_sensor = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.75));
  double min_range_m = 0.5;               ///< nearer returns are the robot itself [m]
  double max_range_m = 80.0;
  std::string descriptor = "sga";         ///< sga, sc++, iris
  double cloud_voxel_m = 0.3;             ///< keyframe clouds kept and sent for verification at this voxel [m]
  double map_cloud_voxel_m = 0.1;         ///< what a keyframe keeps to re-place its rays in the map [m]
  // Odometry increment noise, per metre driven (plus a floor): the keyframe edges' covariance.
  double odom_sigma_xy_per_m = 0.02;
  double odom_sigma_z_per_m = 0.01;
  double odom_sigma_yaw_per_m = 0.003;    ///< [rad/m]
  double odom_sigma_roll_pitch = 0.002;   ///< [rad]
  /// Each keyframe's tilt held to its odometry's at this [rad] (a gravity edge in the pose graph,
  /// own keyframes and peers' alike): the odometry frame is level, as an IMU's gravity keeps it,
  /// so roll and pitch do not drift. Without it a loop closure's small tilt error spreads along
  /// the chains it closes (campus-M: 0.9 degrees, its far ground read as steps). 0: none.
  double gravity_sigma_rad = 0.002;
  double odom_sigma_floor_m = 0.005;
  // Loop closure.
  bool loop_closure = true;               ///< false: odometry only (no descriptors sent, no loops sought; standalone LIO)
  int intra_exclusion = 30;               ///< own keyframes this recent are no loop candidates
  double intra_max_distance_m = 20.0;     ///< own candidates farther than this from the estimate are skipped [m]
  double inter_max_distance_m = 20.0;     ///< the same for a tied peer's keyframe: ours farther from its estimate are no candidates [m]
  std::size_t max_pending_requests = 8;   ///< cloud requests in flight at once
  int loop_spacing = 5;                   ///< no new loop candidate within this many keyframes (both sides) of an accepted loop
  double loop_sigma_m = 0.1;              ///< loop edge noise [m] ...
  double loop_sigma_rad = 0.01;           ///< ... [rad]
  // Gate 6's prediction noise for a candidate between keyframes whose relative pose the graph
  // predicts (ours, or a tied peer's): in position this floor plus this much per metre of odometry
  // chain between the two keyframes (through the anchors that tie them: a loop's end, a start
  // edge, our first keyframe), at most tied_sigma_m. A fixed 2 m had let GICP slide along the
  // aisles of the industrial world by one rack (4.94 m, 13 loops kept, ATE over 1 m).
  double prediction_sigma_floor_m = 0.3;  ///< [m]
  double prediction_sigma_per_m = 0.01;   ///< [m/m]
  double tied_sigma_m = 2.0;              ///< the most it grows to [m] ...
  double tied_sigma_rad = 0.1;            ///< ... and its rotation [rad]
  /// Known relative start poses (the default deployment: robots set out from one surveyed area):
  /// each robot's odometry frame in a common deployment frame. Two robots named here are tied from
  /// their first keyframes by a start edge; without it (unknown starts) only loop closures tie them.
  std::map<std::string, Eigen::Isometry3d> starts;
  double start_sigma_m = 0.05;            ///< start edge noise [m] ...
  double start_sigma_rad = 0.005;         ///< ... [rad]
  registration::GicpOptions gicp;
  registration::VerificationOptions verify;
  pose_graph::OptimizeOptions pgo;
  // Map, traversability, topological graph, frontiers.
  topo::VoxelMapConfig map;
  topo::TraversabilityConfig traversability;
  /// Ground laid between a keyframe's rings where nothing stood between them (gaps up to 8 m; 0:
  /// none). On since 2026-12-22: on the 14 M development cases at 200 s +3.9 points of coverage
  /// [+0.5, +7.3], on held-out seeds 105 and 106 of every M world +9 points, with fewer runs in
  /// which a robot stands idle or blocked (docs/exploration.md, "Ground between the rings, at
  /// HEAD"); it reads more of the flat ground 15-25 m away as blocked (10.4 % against 7.4 % in the
  /// exploration test's run).
  topo::RingGroundConfig ring_ground;
  topo::GroundLockConfig ground_lock;     ///< new keyframes' ground laid on the map's (z drift)
  topo::SubgraphConfig subgraph;
  topo::FusionConfig fusion;
  frontier::FrontierConfig frontier;
  /// Ground is explored where a keyframe of ours or of a tied peer lay within this (the
  /// simulator's coverage radius, how near a LiDAR must come for its ground to count as seen);
  /// ground the grid knows only from farther is open space for the frontiers. 0: any ground seen
  /// is explored (the frontier is the edge of the unknown).
  double explored_radius_m = 10.0;
  /// A gap in a peer's subgraph deltas is asked for again this often while it stays open, and a
  /// delta that waits this long for its anchors' keyframes is asked for again with them [s of our
  /// scans' time]. With 30 % loss for a whole 30 s mission, 75 deltas over 4 missions were not
  /// held at the end against 431 before (gaps asked for every 5 keyframes, anchors never;
  /// docs/results/faults_urban_S_30s_4seeds; 2 s not tuned).
  double gap_retry_s = 2.0;
  double reintegrate_m = 0.02;            ///< a corrected keyframe moved this much is re-placed in the map [m] ...
  double reintegrate_deg = 0.1;           ///< ... or turned this much [deg] ...
  double reintegrate_radius_m = 30.0;     ///< ... once it is this near the robot [m]
  /// At most this many keyframes re-placed per call, those lying farthest off first (translation
  /// + 10 m x rotation); the others at the next calls (a loop that moves a hundred keyframes costs
  /// no second-long keyframe). 0: all.
  int reintegrate_max = 0;
  double peer_exclusion_radius_m = 0.8;   ///< points this close to a tied peer's position are the peer [m]
  /// A candidate between untied frames refused from the descriptors' yaw is registered again from
  /// that yaw turned by 180 deg: a spectral alignment confuses front and back on a straight road
  /// (two KITTI 00 sweeps 1.5 m apart put their saliency peaks half a turn apart). Off: one try.
  bool flip_untied_yaw = false;
  bool dense_baseline = false;            ///< also broadcast every keyframe cloud (DCL-SLAM style)
};

/// A keyframe's clouds as the mapper keeps them (sensor frame): from a scan's returns within range
/// (registration::Sanitize at min_range_m, max_range_m), the map cloud at map_cloud_voxel_m (its
/// rays re-placed in the map), and from that the loop cloud at cloud_voxel_m (registration, the wire).
std::vector<Eigen::Vector3f> MapCloud(const registration::Points& returns, const MapperConfig& config);
std::vector<Eigen::Vector3f> LoopCloud(const std::vector<Eigen::Vector3f>& map_cloud, const MapperConfig& config);
/// Where registration starts for a candidate between untied frames, in order: the descriptors'
/// yaw (NaN: no rotation), then, with flip_untied_yaw, that yaw turned by 180 deg.
std::vector<Eigen::Isometry3d> UntiedGuesses(double yaw_rad, const MapperConfig& config);

/// The vehicle's limits as the robot model: what is traversable (steps tested at half the
/// vehicle's: a step splits over two map cells) and which graph edges pass the FCL check (the
/// clearance is a step plus a voxel: the ground voxel under a vertex reaches one voxel up).
void SetVehicleLimits(MapperConfig& config, double max_step_m, double max_slope_deg, double radius_m, double height_m);

/// What the store keeps; replayed in order it rebuilds the mapper.
using Record = std::variant<KeyframeOdometry, KeyframeDescriptor, KeyframeCloud, LoopClosure, SubgraphUpdate>;

struct MapperStats {
  std::size_t scans = 0, keyframes = 0;
  std::size_t loops_intra = 0, loops_inter_verified = 0, loops_received = 0;
  std::size_t loops_resent = 0;                 ///< our loops sent again to a peer that asked for deltas it missed
  std::size_t descriptors_resent = 0;           ///< our keyframes' descriptors sent again with those deltas (the peer seeks loops with them)
  std::size_t candidates = 0, requests_sent = 0, requests_answered = 0;
  std::map<std::string, std::size_t> refused;   ///< verification failures by gate
  std::map<std::string, std::size_t> rejected;  ///< bad input by reason
  std::size_t optimizations = 0, reintegrated = 0;
  std::size_t reintegrate_deferred = 0;         ///< calls that left moved keyframes for later (MapperConfig::reintegrate_max)
  std::size_t reintegrate_most = 0;             ///< the most keyframes one call re-placed
  std::size_t blocked_marks = 0;                ///< places the vehicle refused (MarkBlocked)
  std::size_t ground_locks = 0;                 ///< keyframes moved in z onto the map's ground
  std::size_t tasks_reached_back = 0;           ///< over UpdateTasks: viewpoints placed back from where the graph ends (FrontierConfig::max_reach_m)
  std::size_t clusters_unplaced = 0;            ///< over UpdateTasks: frontier clusters no graph node sees
  double ground_lock_sum_m = 0;                 ///< the sum of those moves' sizes [m]
  std::size_t loops_rejected = 0;               ///< loop edges the last solve found inconsistent (PCM)
  double last_solve_ms = 0;
  bool last_solve_converged = true;
  double keyframe_ms_total = 0;                 ///< wall time spent making keyframes
  double keyframe_ms_max = 0;
  std::vector<float> keyframe_ms;               ///< each keyframe's wall time, in order [ms]
  /// Wall time by stage over the run [ms] and the longest single call of each: "keyframe scan"
  /// (downsampling, descriptor), "integrate" (a new keyframe's rays), "intra loop" (retrieval and
  /// GICP against our own keyframes), "solve" (the pose graph), "reintegrate" (keyframes a
  /// correction moved, re-placed), "traversability", "subgraph", "fused graph" (anchoring,
  /// refresh, retries), "peer loop" (GICP against a peer's cloud), "tasks" (frontiers).
  std::map<std::string, double> stage_ms, stage_max_ms;
  /// Loop verifications (GICP and the gates) by outcome, "accepted" or the refusing gate: how
  /// many, and their wall time [ms] (what a refused candidate costs against an accepted one).
  std::map<std::string, std::size_t> verified;
  std::map<std::string, double> verify_ms;
};

/// The q-quantile of the values by nearest rank (0 for none): keyframe times' p50 and p99.
double Quantile(std::vector<float> values, double q);

/// Keyframes whose rays lie in the map away from where the estimate puts them (Mapper::Lag).
struct MapLag {
  std::size_t keyframes = 0;
  double worst_m = 0;  ///< the largest offset: translation + 10 m x rotation [m]
};

class Mapper {
 public:
  Mapper(std::string robot, MapperConfig config);
  ~Mapper();
  Mapper(const Mapper&) = delete;
  Mapper& operator=(const Mapper&) = delete;

  /// A scan (sensor frame, organized) with the base's odometry pose at its stamp. Returns whether
  /// it became a keyframe; an error (state untouched) for a bad scan or stamp.
  Result<bool> AddScan(std::int64_t stamp_ns, const place_recognition::OrganizedScan& scan, const Eigen::Isometry3d& T_odom_base);

  Result<void> Handle(const KeyframeOdometry& m);
  Result<void> Handle(const KeyframeDescriptor& m);
  Result<void> Handle(const CloudRequest& m);
  Result<void> Handle(const KeyframeCloud& m);
  Result<void> Handle(const LoopClosure& m);
  Result<void> Handle(const SubgraphUpdate& m);
  Result<void> Handle(const SubgraphRequest& m);

  /// Re-applies a stored record (after a restart). Nothing is sent while replaying.
  Result<void> Replay(const Record& r);

  std::vector<Outgoing> TakeOutbox();
  std::vector<Record> TakeRecords();

  /// Keyframe poses of a robot in this robot's world frame (stamps in seconds); a peer's only
  /// once tied.
  geometry::Trajectory Trajectory(const std::string& robot) const;
  struct KeyframePose {
    std::uint32_t keyframe = 0;
    double stamp_s = 0;
    Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
  };
  /// The same with the keyframe numbers.
  std::vector<KeyframePose> KeyframePoses(const std::string& robot) const;
  /// Our keyframes near the robot whose rays lie in the map where the estimate no longer puts
  /// them (beyond MapperConfig::reintegrate_m / _deg): what the next re-placements will move.
  MapLag Lag() const;
  /// The loop closures in the pose graph (intra and inter, verified here or received), as
  /// (robot, keyframe) pairs.
  std::vector<std::pair<std::pair<std::string, std::uint32_t>, std::pair<std::string, std::uint32_t>>> LoopClosures() const;
  /// Gate 6's covariance for a loop between two keyframes the graph already places relative to
  /// each other (MapperConfig::prediction_sigma_*); an error for an unknown robot.
  Result<geometry::Matrix6d> PredictionCovariance(const std::string& robot_a, std::uint32_t keyframe_a, const std::string& robot_b, std::uint32_t keyframe_b) const;
  /// The base now: the last keyframe's estimate and the odometry since.
  Eigen::Isometry3d CurrentPose() const;
  /// The base now in the odometry frame (the last odometry pose given).
  const Eigen::Isometry3d& OdometryPose() const { return T_odom_now_; }
  bool Tied(const std::string& robot) const;
  /// A tied robot's latest pose in this robot's frame (its last keyframe; ours: CurrentPose).
  std::optional<Eigen::Isometry3d> LatestPose(const std::string& robot) const;
  /// A tied robot's world frame (its odometry frame) in this robot's frame.
  std::optional<Eigen::Isometry3d> FrameOf(const std::string& robot) const;
  /// The vehicle refused to drive on (its controller or bumper found an obstacle the map does
  /// not show: a car's underside, a curb below the voxel size): a disc of 0.2 m radius just
  /// beyond the footprint ahead of the robot (its near edge 0.15 m outside the footprint, so the
  /// robot's own place stays free) becomes an obstacle column in the map, outweighing the rays
  /// that crossed it before (VoxelMap::MarkOccupied: with 20 hits, against the hundreds of misses
  /// of a place driven up to, no mark ever showed), and the topological
  /// graph is updated at once (its delta goes to the team, so peers avoid the place too). Not
  /// stored: a restarted robot learns it again.
  Result<void> MarkBlocked();
  /// Fused-graph edges (node pairs, as the graph numbers them now) that the local plan found
  /// blocked by the map: cut from this robot's graph, so that the next allocation goes another
  /// way. Pairs that are no edge are skipped; returns how many were cut.
  std::size_t CutEdges(const std::vector<std::pair<int, int>>& edges);
  /// Frontier viewpoints in the horizon of the last keyframe.
  frontier::FrontierResult Frontiers() const;
  /// The robot's tasks (V_task): the horizon's frontier viewpoints now, and those found earlier
  /// outside it, which stay until the robot comes back and sees them gone. Positions follow the
  /// graph nodes they sit on (a correction moves them; a node that goes takes its task along).
  std::vector<frontier::Viewpoint> UpdateTasks();

  const std::string& robot() const { return robot_; }
  const MapperConfig& config() const { return config_; }
  const topo::VoxelMap& map() const { return map_; }
  const topo::FusedGraph& graph() const { return fused_; }
  const topo::SubgraphBuilder& subgraph() const { return builder_; }
  const std::optional<topo::TraversabilityGrid>& grid() const { return grid_; }
  /// Per cell of grid(): explored (MapperConfig::explored_radius_m; frontier::kExplored), seen by a
  /// tied peer from within that radius where this robot did not come as near (kSeenByPeer, marked
  /// only with FrontierConfig::peer_explored_unknown_open off, its only reader), or not; empty when
  /// the radius is 0.
  const std::vector<char>& explored() const { return explored_; }
  const pose_graph::PoseGraph& pose_graph() const { return optimizer_.graph(); }
  /// Whether the last solve found loop edge `edge` (an index into pose_graph().edges) inconsistent.
  bool LoopRejected(std::size_t edge) const { return optimizer_.rejected(edge); }
  const MapperStats& stats() const { return stats_; }
  std::uint32_t keyframe_count() const { return static_cast<std::uint32_t>(own_.size()); }
  /// Keyframes of `robot` held here: ours, or the peer's whose odometry came (0 for a stranger).
  std::size_t KeyframesHeld(const std::string& robot) const;
  /// Keyframes of a peer whose descriptor came here (matched against ours for loops; 0 for us or
  /// a stranger).
  std::size_t DescriptorsHeard(const std::string& robot) const;
  /// Loop edges in the team pose graph (ours, received and resent alike).
  std::size_t loop_count() const { return loop_edges_.size(); }
  /// The odometry noise of an increment (the keyframe edges' covariance, body frame).
  geometry::Matrix6d OdometryCovariance(const Eigen::Isometry3d& T_increment) const;

 private:
  struct OwnKeyframe {
    KeyframeOdometry odometry;
    place_recognition::Descriptor descriptor;
    std::vector<Eigen::Vector3f> cloud;      ///< at cloud_voxel_m, sensor frame
    std::vector<Eigen::Vector3f> map_cloud;  ///< at map_cloud_voxel_m, sensor frame
    Eigen::Isometry3d T_world_sensor_integrated = Eigen::Isometry3d::Identity();
    std::vector<topo::Exclusion> exclusions;
  };
  struct PeerState {
    std::map<std::uint32_t, KeyframeOdometry> odometry;
    std::map<std::uint32_t, place_recognition::Descriptor> descriptors;  ///< those awaiting a cloud
    std::set<std::uint32_t> heard;  ///< keyframes whose descriptor came
    std::map<std::uint32_t, std::vector<Eigen::Vector3f>> clouds;        ///< broadcast ones (dense mode), bounded
  };

  Result<int> Index(const std::string& robot) const;
  /// The index of a message's robot; an unknown one is counted and named with `what`.
  Result<int> Sender(const std::string& robot, const char* what);
  pose_graph::NodeId Node(int robot, std::uint32_t keyframe) const { return (static_cast<pose_graph::NodeId>(robot) << 32) | keyframe; }
  std::optional<Eigen::Isometry3d> Estimate(int robot, std::uint32_t keyframe) const;
  void AddKeyframe(OwnKeyframe kf, bool replaying);
  void Integrate(OwnKeyframe& kf, const Eigen::Isometry3d& T_world_sensor, int weight);
  /// The odometry increment to a new keyframe with its ground laid on the map's (z in the world
  /// frame; unchanged without a lock, see topo::GroundOffset). `cloud_sensor`: the keyframe's cloud.
  Eigen::Isometry3d GroundLocked(const Eigen::Isometry3d& increment, const std::vector<Eigen::Vector3f>& cloud_sensor);
  void UpdateLocalMap(std::uint32_t keyframe, bool replaying);
  void TryIntraLoop(std::uint32_t keyframe);
  void Verify(std::uint32_t own_keyframe, int peer, std::uint32_t peer_keyframe, const std::vector<Eigen::Vector3f>& cloud,
              const place_recognition::Descriptor* peer_descriptor, double distance);
  bool AddLoop(const LoopClosure& loop);
  /// The start edge between our first keyframe and a peer's earliest one, where both starts are
  /// known and both keyframes are here (once per peer).
  void TieStart(int peer);
  /// The gravity edge of a keyframe (ours or a peer's) from its odometry's attitude.
  void AddGravity(int robot, const KeyframeOdometry& keyframe);
  /// Where a peer's keyframe lies in our world frame by the known starts alone.
  std::optional<Eigen::Isometry3d> StartPrediction(int peer, const KeyframeOdometry& keyframe) const;
  /// An accepted loop already ties keyframes this near to both (the candidate adds little).
  bool NearAcceptedLoop(int robot_a, std::uint32_t keyframe_a, int robot_b, std::uint32_t keyframe_b) const;
  /// Metres of odometry chain from a robot's keyframe to its nearest anchor (an end of a loop in
  /// the graph; keyframe 0 when it holds the robot's place: ours, or a peer's with a start edge),
  /// or to its keyframe `stop` when given; infinity when there is none.
  double ChainLength(int robot, std::uint32_t keyframe, std::optional<std::uint32_t> stop = std::nullopt) const;
  geometry::Matrix6d PredictionCovariance(int robot_a, std::uint32_t keyframe_a, int robot_b, std::uint32_t keyframe_b) const;
  void Optimize();
  void Reintegrate();
  /// registration::VerifyLoop with our options, its outcome and time counted in the stats (a
  /// refusal also in MapperStats::refused, by gate).
  registration::LoopVerdict TimedVerify(const registration::PreparedScan& target, const registration::PreparedScan& source,
                                        const registration::LoopCandidate& candidate);
  struct Moved {  ///< a keyframe to re-place: how far off its rays lie, index in own_, new sensor pose
    double error_m;  ///< translation + 10 m x rotation [m, rad] between where it lies and where it belongs
    std::size_t index;
    Eigen::Isometry3d T_world_sensor;
  };
  std::vector<Moved> Misplaced() const;
  void RetryPending();
  void Send(Outgoing m);
  template <class T>
  void Check(const Result<T>& r);
  void Reject(const std::string& reason) { ++stats_.rejected[reason]; }
  std::shared_ptr<const registration::PreparedScan> Prepared(std::uint32_t keyframe);
  topo::AnchorPose Anchors() const;
  topo::EdgeCheck EdgeChecker() const;

  std::string robot_;
  MapperConfig config_;
  int self_ = 0;
  std::unique_ptr<place_recognition::PlaceDescriptor> method_;
  std::unique_ptr<place_recognition::PlaceDatabase> db_;
  pose_graph::IncrementalOptimizer optimizer_;
  std::vector<OwnKeyframe> own_;
  std::map<int, PeerState> peers_;
  std::vector<char> tied_;                    ///< per robot: tied to our frame by loops the last solve kept
  std::set<std::pair<pose_graph::NodeId, pose_graph::NodeId>> loops_;
  std::vector<LoopClosure> pending_loops_;    ///< waiting for their keyframes' odometry
  std::vector<std::size_t> loop_edges_;       ///< optimizer edge indices of loops
  std::vector<std::size_t> start_edges_;      ///< ... of start edges (never rejected)
  std::vector<char> start_tied_;              ///< per robot: its start edge is in the graph
  struct CloudAsked {
    std::uint32_t own = 0;      ///< our keyframe it is matched with
    std::int64_t asked_ns = 0;  ///< our last scan's stamp when asked: after gap_retry_s a request or reply counts as lost
  };
  std::map<std::pair<int, std::uint32_t>, CloudAsked> requested_;  ///< (peer, keyframe) whose cloud is asked for
  std::set<std::tuple<int, std::uint32_t, std::uint32_t>> tried_;    ///< (peer, peer kf, own kf) pairs verified
  std::map<std::uint32_t, std::shared_ptr<const registration::PreparedScan>> prepared_;  ///< own keyframes, a few recent
  std::deque<std::uint32_t> prepared_order_;
  bool dirty_ = false;                        ///< a loop came since the last solve
  std::int64_t last_stamp_ns_ = -1;
  Eigen::Isometry3d T_odom_last_kf_ = Eigen::Isometry3d::Identity(), T_odom_now_ = Eigen::Isometry3d::Identity();
  topo::VoxelMap map_;
  topo::SubgraphBuilder builder_;
  topo::FusedGraph fused_;
  std::vector<topo::SubgraphDelta> own_deltas_;
  /// The loops we verified, each with our last delta's sequence number when we made it: a peer
  /// that asks for our deltas from s on missed the loops made at s - 1 or later too.
  std::vector<std::pair<std::uint64_t, LoopClosure>> own_loops_;
  void KeepOwnLoop(const LoopClosure& loop);
  std::optional<topo::TraversabilityGrid> grid_;
  std::vector<char> explored_;
  void UpdateExplored();
  std::vector<frontier::Viewpoint> tasks_;
  std::map<std::pair<int, std::uint64_t>, std::int64_t> gap_requested_;  ///< (robot, from_seq) -> our last scan's stamp when asked [ns]
  std::map<std::pair<int, std::uint64_t>, std::int64_t> anchor_wait_;    ///< (robot, seq) waiting for anchors -> since / last asked [ns]
  /// Sends a SubgraphRequest for `range` of `robot`'s deltas unless one for the same start went
  /// within gap_retry_s (`asked` keeps when); a range seen for the first time is asked for at once
  /// when `at_once`, else it is only noted.
  void AskForDeltas(std::map<std::pair<int, std::uint64_t>, std::int64_t>& asked, const std::string& robot,
                    std::pair<std::uint64_t, std::uint64_t> range, bool at_once);
  std::vector<Outgoing> outbox_;
  std::vector<Record> records_;
  bool replaying_ = false;
  MapperStats stats_;
};

}  // namespace cairn::mapper
