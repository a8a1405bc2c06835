// The descriptor recall benchmark (the paper's Table I, on our simulator): scans along routes in
// simulated worlds, a database of one robot's keyframes, queries from another robot (or from the
// same robot later, KITTI style), and AR@1 / AR@1% per scenario, LiDAR and descriptor.
//
// AR@1 / AR@1% (DESIGN.md): over the queries that have a true revisit (a database keyframe within
// revisit_radius_m that the query may match), the share whose top-1 (resp. any of the top 1% of
// the admissible database, at least one) retrieved keyframe lies within revisit_radius_m.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/place_recognition/scan.hpp"
#include "cairn/result.hpp"

namespace cairn::recall {

struct RecallOptions {
  std::vector<std::string> scenarios;                  ///< empty: all (see ScenarioNames)
  std::vector<std::string> methods = {"sga", "sc++", "iris"};
  std::vector<std::string> lidars = {"vlp16", "hdl64"};
  std::string kitti_dir = "data/kitti_poses";  ///< 00.txt, 00_times.txt, 05.txt
  double revisit_radius_m = 10.0;
  double keyframe_spacing_m = 3.0;
  double exclusion_s = 30.0;       ///< single-session queries skip keyframes younger than this
  double segment_m = 1200.0;       ///< route length of the cross-robot scenarios
  double sensor_height_m = 0.75;   ///< UGV LiDAR above the ground
  std::size_t max_keyframes = 0;   ///< cap per route (0: none), for quick runs and tests
  std::uint64_t seed = 1;
  std::function<void(const std::string&)> progress;  ///< one line per step, if set
};

struct RecallRow {
  std::string scenario, lidar, method;
  std::size_t database = 0;     ///< keyframes in the database
  std::size_t queries = 0;      ///< queries with a true revisit
  double ar1 = 0, ar1pct = 0;   ///< [0, 1]
  double describe_ms = 0;       ///< mean per scan, one core
  double query_ms = 0;          ///< mean per query (retrieval + re-ranking)
  std::size_t wire_bytes = 0;   ///< per descriptor
  double ambiguous = 0;         ///< SGA: share of scans with a second alignment
};

struct RecallReport {
  std::vector<RecallRow> rows;
  double revisit_radius_m = 0;  ///< of the options that produced it
};

std::vector<std::string> ScenarioNames();
Result<RecallReport> RunRecall(const RecallOptions& options);

/// AR@1 / AR@1% on a recorded sequence (KITTI style, one session): every scan is a database
/// keyframe and a query matched against those at least exclusion_s older; a query has a true
/// revisit where such a keyframe lies within revisit_radius_m of it (3-D distance between the
/// positions). One row per method of `options.methods`, scenario "sequence".
Result<RecallReport> RecallOnSequence(const std::vector<place_recognition::OrganizedScan>& scans, const std::vector<Eigen::Vector3d>& positions,
                                      const std::vector<double>& stamps, const std::string& lidar, const RecallOptions& options);

/// The table: one row per scenario and LiDAR, AR@1 / AR@1% per method, then the means.
std::string FormatTable(const RecallReport& report);
/// Mean AR@1 (or AR@1%) of a method over the report's rows.
double MeanRecall(const RecallReport& report, const std::string& method, bool top1);
/// A grouped bar chart of AR@1 per scenario and LiDAR, a bar per method (SVG).
std::string RecallChart(const RecallReport& report);

}  // namespace cairn::recall
