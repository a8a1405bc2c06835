// Scan Context++ (Kim, Choi, Kim, T-RO 2021), polar context as in the authors' reference
// (gisbi-kim/scancontext_tro): 20 rings x 60 sectors to 80 m, each bin the highest point (z +
// lidar_height, empty bins 0); the ring key (row means) is the KD-tree vector; candidates are
// aligned by the sector key (column means, the best circular shift) and compared by the mean
// column cosine distance over shifts within SEARCH_RATIO of that alignment.
//
// Lateral robustness (the paper's query augmentation for the polar context): the query is also
// described as if the sensor stood lateral_shift_m to its left and to its right ("root shifting":
// the points are translated before binning); a candidate's distance is the best over the query's
// versions.
#pragma once

#include "cairn/place_recognition/descriptor.hpp"

namespace cairn::place_recognition {

struct ScanContextOptions {
  int rings = 20;
  int sectors = 60;
  double max_radius_m = 80;
  double lidar_height_m = 2.0;     ///< added to z so that bins are positive (reference value)
  double search_ratio = 0.1;       ///< shifts searched around the sector-key alignment, share of sectors
  int candidates = 10;             ///< from the ring-key tree (reference: 10)
  double lateral_shift_m = 2.0;    ///< root-shift augmentation of the query; 0: none
};

class ScanContextPlusPlus final : public PlaceDescriptor {
 public:
  explicit ScanContextPlusPlus(ScanContextOptions options = {});
  std::string name() const override { return "sc++"; }
  std::size_t key_size() const override { return static_cast<std::size_t>(options_.rings); }
  Descriptor Describe(const OrganizedScan& scan) const override;
  double Distance(const Descriptor& query, const Descriptor& candidate) const override;
  std::size_t WireBytes() const override { return 4 * static_cast<std::size_t>(options_.rings * options_.sectors); }  ///< float bins
  std::size_t candidates() const override { return static_cast<std::size_t>(options_.candidates); }

  /// The polar context of points translated by `offset` (rings x sectors, row-major).
  std::vector<float> Context(const OrganizedScan& scan, const Eigen::Vector2f& offset) const;
  /// Distance of two contexts and the shift of `b` that achieves it (the reference's distanceBtnScanContext).
  std::pair<double, int> ContextDistance(const std::vector<float>& a, const std::vector<float>& b) const;

 private:
  ScanContextOptions options_;
};

}  // namespace cairn::place_recognition
