// Ground cells from the voxel map, at the map's resolution, inside a box around the robot: the
// ground of a column is its lowest occupied voxel within the box's height band (its height the
// mean of that voxel's hits) unless rays passed below it (an overhang: a canopy, a bridge deck).
// A 16-beam LiDAR leaves the ground between its rings unseen beyond a few metres, so a column
// without observed ground whose body band rays did cross takes the mean of the observed ground
// within fill_radius_m when that ground agrees within half a step. The wider gaps between far
// rings are laid with ground from the scans themselves (GroundBetweenRings, kept in the map apart
// from its voxels: VoxelMap::AddLaidGround); laid ground stands in only for a column without
// observed ground, and is labelled as observed ground would be. Then the cell is
//   unknown       no ground seen,
//   obstacle      an occupied voxel between ground + max_step_m and ground + robot_height_m
//                 (a wall, a parked car, a pole; a tree canopy above the robot is not one),
//   untraversable the step to a known neighbour exceeds max_step_m or the slope max_slope_deg,
//   traversable   otherwise, and reachable from a seed (the robot's position) through
//                 traversable cells (8-connected),
//   unreachable   would be traversable but no traversable path from a seed reaches it (a
//                 floor across unseen ground, or the few hits of a far wall that look like one).
// Slope is the largest central difference of ground heights over two cells (one cell of range
// noise is 2 cm over 0.4 m, about 3 degrees).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "cairn/topo/voxel_map.hpp"

namespace cairn::topo {

struct TraversabilityConfig {
  double robot_height_m = 0.8;  ///< body height above the ground [m]
  double max_step_m = 0.22;     ///< largest step the vehicle climbs [m]
  double max_slope_deg = 25.0;  ///< steepest ground it drives [deg]
  double band_below_m = 3.0;    ///< ground is searched from reference z - this ... [m]
  double band_above_m = 3.0;    ///< ... to reference z + this [m]
  double fill_radius_m = 1.0;   ///< observed ground this close fills an unseen column [m]
};

enum class CellLabel : std::uint8_t { kUnknown, kTraversable, kObstacle, kUntraversable, kUnreachable };

struct TraversabilityGrid {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  ///< corner of cell (0, 0) [m]
  double resolution_m = 0.2;
  int nx = 0, ny = 0;
  std::vector<CellLabel> labels;  ///< nx * ny, x fastest
  std::vector<float> ground_z;    ///< NaN where unknown [m]

  bool Inside(int x, int y) const { return x >= 0 && y >= 0 && x < nx && y < ny; }
  std::size_t Index(int x, int y) const { return static_cast<std::size_t>(y) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(x); }
  CellLabel Label(int x, int y) const { return Inside(x, y) ? labels[Index(x, y)] : CellLabel::kUnknown; }
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d q = (p - origin) / resolution_m;
    return {static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y()))};
  }
  Eigen::Vector2d Centre(int x, int y) const;
  /// The label at a point (unknown outside the grid).
  CellLabel LabelAt(const Eigen::Vector2d& p) const;
  /// Every cell within radius of p is traversable (the robot's footprint fits).
  bool FootprintTraversable(const Eigen::Vector2d& p, double radius_m) const;
  /// Every cell the segment crosses (sampled at half a cell) has a traversable footprint of
  /// radius (0: the cell itself).
  bool SegmentTraversable(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius_m = 0) const;
  /// Some cell under the footprint is seen blocked (an obstacle, a step or a slope); unknown and
  /// unreachable cells are not.
  bool FootprintBlocked(const Eigen::Vector2d& p, double radius_m) const;
  /// The footprint swept from a to b (sampled at half a cell) is somewhere seen blocked.
  bool SegmentBlocked(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius_m) const;
  std::size_t Count(CellLabel label) const;
};

/// The grid over [min, max] (x-y), ground searched around reference_z; traversable cells must be
/// reachable from a seed (no seeds: every cell that passes the local tests).
TraversabilityGrid ComputeTraversability(const VoxelMap& map, const Eigen::Vector2d& min, const Eigen::Vector2d& max, double reference_z,
                                         const TraversabilityConfig& config = {}, const std::vector<Eigen::Vector2d>& seeds = {});

/// Ground between rings, from one scan: a sparse LiDAR's rings lie metres apart on the ground at
/// range (a VLP-16 0.75 m up: 8.6 and 14.3 m for its -5 and -3 degree rings), and what lies
/// between two rings in one direction is known all the same when nothing stood between them: the
/// ray to the far ring passed over the gap low enough to meet anything taller than a step. Per
/// azimuth bin, the returns below the sensor taken outward by range are ground while each goes on
/// along the ground before it (within max_dz_m of its line plus a slope change of
/// slope_change_deg over the gap; the first return within start_band_m of the base's ground);
/// the first that does not is an obstacle or a step and ends the bin, as it ends what the LiDAR
/// sees of the ground beyond. A far return with another one face_rise_m higher within
/// face_window_m beyond it (up to 2 m over the sensor) is the foot of a face, not ground, and
/// ends the bin too: a wall 20 m out meets the -1 degree ring 0.4 m up, a rise the ground could
/// make over 6 m, and only the ring above tells them apart. Between two ground returns more than
/// step_m and at most max_gap_m apart the ground is sampled every step_m on the line between them.
/// The tolerances are tight because the grid's step test is (half the vehicle's step, 4 cm in the
/// bench): with 5 cm and 3 degrees the walk laid ramps over curbs and up to the low faces of far
/// things, 0.9-8.0 % of the laid points more than 10 cm off the ground on the M worlds (now
/// 0.0-1.2 %, `cairn bench ring-ground`), and the grid read free ground as steps around them
/// (docs/exploration.md, "Ground between the rings").
struct RingGroundConfig {
  int azimuth_bins = 720;        ///< bins over 360 deg
  double max_gap_m = 8.0;        ///< widest gap bridged [m]; 0: none
  double step_m = 0.2;           ///< spacing of the ground points laid in a gap [m]
  double start_band_m = 0.3;     ///< the first ground return lies this near the base's ground [m]
  double max_dz_m = 0.03;        ///< a ground return lies this near the line of the ground before it ... [m]
  double slope_change_deg = 0.5; ///< ... plus this change of slope over their distance [deg]
  double max_slope_deg = 10.0;   ///< the ground's slope followed at most [deg]
  double max_range_m = 30.0;     ///< returns farther away are not used [m]
  double face_window_m = 1.0;    ///< a far return with one above it within this range ... [m]
  double face_rise_m = 0.1;      ///< ... higher by this is the foot of a face, not ground [m]
};

/// The ground points laid in the gaps (sensor frame), for `points_sensor` (sensor frame; NaN
/// points skipped) from a sensor at T_base_sensor over a base standing on the ground.
std::vector<Eigen::Vector3f> GroundBetweenRings(const std::vector<Eigen::Vector3f>& points_sensor, const Eigen::Isometry3d& T_base_sensor,
                                                const RingGroundConfig& config = {});

/// Ground lock: how far a new scan's ground lies below the map's ground around the robot. An
/// odometry drifting in z (1 cm per metre puts ground seen 20 m apart in two layers a step apart)
/// would otherwise lay each keyframe's ground at its own height, and the traversability would
/// read the upper layer as an obstacle or a step. A LiDAR-inertial front end registers each scan
/// to its local map and does not show this; ours gets odometry from outside, so the mapper moves
/// each new keyframe by this offset (z only) before it enters the pose graph and the map.
struct GroundLockConfig {
  bool enabled = true;
  double min_range_m = 1.0;         ///< scan points used lie this far ... [m]
  double max_range_m = 15.0;        ///< ... to this far from the base, horizontally [m]
  double band_m = 0.3;              ///< a point this near its cell's ground is a ground point [m]
  std::size_t min_points = 200;     ///< fewer ground points: no offset
  double max_offset_m = 0.1;        ///< a larger median is not drift (new ground, a bad map): no offset [m]
  double max_spread_m = 0.05;       ///< median absolute deviation above this: no offset [m]
};

/// The median over the scan's ground points (map frame, predicted pose) of the map's ground height
/// in their cell minus the point's height: add it to the scan's z to lay its ground on the map's.
/// Ground cells are those whose ground passed the step and slope tests (traversable or
/// unreachable). Nullopt when there are too few ground points, they disagree, or the offset is
/// larger than drift between keyframes.
std::optional<double> GroundOffset(const TraversabilityGrid& grid, const std::vector<Eigen::Vector3f>& points_map, const Eigen::Vector3d& base,
                                   const GroundLockConfig& config = {});

}  // namespace cairn::topo
