// An organized LiDAR scan: rows are elevation (row 0 the highest beam), columns azimuth, and a
// point or a hole (NaN, range 0) in every cell. The range image of the paper (Sec. III-A) is
// its `range` array. Unorganized clouds are projected into one.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::place_recognition {

struct OrganizedScan {
  int rows = 0, cols = 0;
  std::vector<Eigen::Vector3f> xyz;  ///< sensor frame (x forward, y left, z up); NaN where nothing returned
  std::vector<float> range;          ///< |xyz|; 0 where nothing returned

  float Range(int row, int col) const { return range[static_cast<std::size_t>(row) * cols + col]; }
  std::size_t returns() const;
};

/// From any organized scan type with the same four fields (sim::Scan, a driver's scan); moves
/// the arrays out of an rvalue.
template <class Scan>
OrganizedScan ToOrganizedScan(Scan&& scan) {
  OrganizedScan o;
  o.rows = scan.rows;
  o.cols = scan.cols;
  o.xyz = std::forward<Scan>(scan).xyz;
  o.range = std::forward<Scan>(scan).range;
  return o;
}

/// Checks shape and values: rows x cols cells, ranges finite and >= 0, a point where range > 0.
Result<void> Validate(const OrganizedScan& scan);

/// Bins an unorganized cloud into rows x cols by elevation (fov_up_deg .. fov_down_deg) and
/// azimuth (column c looks along pi - 2 pi (c + 0.5) / cols, as a spinning LiDAR sweeps), keeping
/// the nearest point per cell. Non-finite points are dropped.
OrganizedScan ProjectToRangeImage(const std::vector<Eigen::Vector3f>& points, int rows, int cols, double fov_up_deg,
                                  double fov_down_deg);

/// The same with the rows centred on a LiDAR's beams: `rows` beams evenly spaced from
/// top_beam_deg down to bottom_beam_deg (the image spans half a beam spacing beyond each).
OrganizedScan ProjectToBeams(const std::vector<Eigen::Vector3f>& points, int rows, int cols, double top_beam_deg, double bottom_beam_deg);

/// A spinning LiDAR's range image for clouds that come unorganized: rows beams evenly spaced from
/// top_beam_deg down to bottom_beam_deg, cols columns.
struct BeamLayout {
  int rows = 16, cols = 1800;
  double top_beam_deg = 15, bottom_beam_deg = -15;
};

/// Bins a cloud whose points say which laser they came from (a driver's `ring` field): the ring
/// is the row, whichever way the driver counts (Velodyne's ring 0 is the lowest beam, Ouster's the
/// highest: decided by the rings' mean elevations), the azimuth the column; the nearest point per
/// cell. An error names a ring outside [0, rows) or a ring list that does not match the points.
Result<OrganizedScan> ProjectByRing(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& ring, int rows, int cols);

}  // namespace cairn::place_recognition
