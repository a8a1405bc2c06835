// SGA: spectral-guided saliency alignment of the range image (the paper's Sec. III-A, Eq. 1-5)
// followed by a deterministic 256-d encoder of the aligned image.
//
// Alignment, exactly as the paper writes it, per azimuth column c of the range image R (H x W):
//   E_c = sum_{k < K_low} |DFT{R(:, c)}(k)|                   (1) spectral cue along elevation
//   G_c = median_y |R(y+1, c) - R(y, c)|                      (2) gradient cue
//   Ebar, Gbar = circular moving averages of width w          (3)
//   S_c = alpha Ebar_c + (1 - alpha) Gbar_c                   (4) saliency
//   c* = argmax S_c,  Rhat = R circularly shifted to start at c*   (5)
// Missing returns enter the cues as range 0. With normalize_cues, E and G are each divided by
// their mean over columns before (4) so that alpha weighs comparable quantities (E grows with H
// and with range, G does not); off gives Eq. 4 literally.
//
// Encoder (ours; the paper's Swin backbone has no public weights): the aligned scan is pooled
// into 16 horizontal rings (log-spaced in distance up to max_range_m) x 16 azimuth sectors
// (22.5 deg, counted from c*). Each cell holds the height of its highest return above the ground
// reference (the lowest return of the scan, or ground_offset_m below the sensor), divided by 10 m
// and capped at 1; the cells are smoothed circularly along azimuth, centred and scaled to unit
// length, then quantized to int8 (256 B on the wire). Why this code: the highest point of a cell
// is what a moved car or a passing robot rarely changes (they are lower than the buildings and
// trees behind them, and the maximum ignores what is in front); log-spaced rings keep near cells
// small, where a lateral shift of a few metres moves structure least in bearing; 22.5-deg sectors
// absorb the residual yaw error of the alignment. Measured alternatives (`cairn bench recall
// --method sga-range|sga-mixed`): mean log-range per elevation band x sector ("range bands",
// 8 x 32) is 15 points lower on the mean, mostly on lateral offsets and crossings, because a
// range seen through one elevation band changes with the sensor's position. The distance is
// 1 - the best cosine over sector shifts within +-shift_search.
//
// Ambiguous alignment: when the second-highest saliency peak (at least peak_separation_deg from
// the first) reaches ambiguity_ratio of the first, a second descriptor aligned at that peak is
// kept as an alternate; retrieval stores and queries both. Measured (`cairn bench recall --method
// sga-single` keeps one alignment): in urban scans the two highest peaks are within 20% of each
// other in about 80% of scans, and dropping the alternate costs about 13 points of mean AR@1.
#pragma once

#include "cairn/place_recognition/descriptor.hpp"

namespace cairn::place_recognition {

/// What the encoder pools from the aligned image (see the header comment).
enum class SgaEncoder {
  kRangeBands,   ///< mean log-range per elevation band x azimuth sector
  kHeightRings,  ///< highest point per (log-spaced) horizontal ring x azimuth sector
  kMixed,        ///< half of each
};

struct SgaOptions {
  SgaEncoder encoder = SgaEncoder::kHeightRings;
  int k_low = 4;                    ///< K_low of Eq. 1
  double smooth_deg = 6.0;          ///< w of Eq. 3 as an angle (w = smooth_deg / 360 * W, odd)
  double alpha = 0.5;               ///< Eq. 4
  bool normalize_cues = true;       ///< see above
  int bands = 16;                   ///< rings (height rings) or elevation bands (range bands) of the encoder
  int sectors = 16;                 ///< azimuth sectors of the encoder (bands * sectors = 256)
  double max_range_m = 100;         ///< outer edge of the rings; for range bands, holes and longer ranges count as this
  double ground_offset_m = 0;       ///< height rings: ground this far below the sensor; <= 0: the scan's lowest return
  int shift_search = 2;             ///< sectors tried either side in Distance
  double ambiguity_ratio = 0.8;     ///< second peak / first peak that triggers an alternate; > 1: never
  double peak_separation_deg = 30;  ///< peaks closer than this are one peak
  bool quantize = true;             ///< int8 levels of the largest component, renormalized (the wire form; recall is measured with it)
};

struct SaliencyResult {
  std::vector<double> saliency;  ///< S_c, per column
  int peak = 0;                  ///< c*
  int second_peak = -1;          ///< the runner-up at least peak_separation_deg away, -1 if none
  double ratio = 0;              ///< S(second_peak) / S(peak)
};

/// Eq. 1-4 and the argmax of Eq. 5.
SaliencyResult Saliency(const OrganizedScan& scan, const SgaOptions& options);

/// Eq. 5: the range image circularly shifted so that column `start` comes first (rows x cols).
std::vector<float> AlignedRangeImage(const OrganizedScan& scan, int start);

class SgaDescriptor final : public PlaceDescriptor {
 public:
  explicit SgaDescriptor(SgaOptions options = {});
  std::string name() const override { return "sga"; }
  std::size_t key_size() const override { return static_cast<std::size_t>(options_.bands * options_.sectors); }
  Descriptor Describe(const OrganizedScan& scan) const override;
  double Distance(const Descriptor& query, const Descriptor& candidate) const override;
  std::size_t WireBytes() const override { return key_size(); }  ///< int8-quantized unit vector
  std::size_t candidates() const override { return 10; }
  const SgaOptions& options() const { return options_; }

  /// The encoder of an aligned range image (rows x cols, row-major).
  std::vector<float> Encode(const OrganizedScan& scan, int start) const;

 private:
  SgaOptions options_;
};

}  // namespace cairn::place_recognition
