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
// into 16 horizontal rings x 16 azimuth sectors (22.5 deg, counted from c*). Ring k ends where
// log(1 + d / ring_scale_m) reaches (k + 1) / 16 of its value at max_range_m: with 15 m and
// 100 m the rings are 2 m wide near the sensor and 14 m wide at the edge. Each cell holds the
// height of its highest return above the scan's lowest return, divided by 10 m and capped at 1;
// the cells are smoothed circularly along azimuth ([1 2 1] / 4), centred, scaled to unit length
// and quantized to int8 (256 B on the wire). Why this code:
//  - the highest point of a cell is what a moved car or a passing robot rarely changes: they are
//    lower than the buildings and trees behind them, and a maximum ignores what stands in front;
//  - heights, unlike ranges, do not change when the sensor moves sideways; only the cell a point
//    falls in does, and coarse cells (2-14 m x 22.5 deg) absorb most of a 2-8 m lateral shift;
//  - the residual yaw error of the alignment is absorbed by trying +-shift_search sectors.
// The distance is 1 - the best cosine over those shifts and over both sides' alignments.
// Measured alternatives (`cairn bench recall --method ...`; the settings were chosen on kitti05,
// lateral and occlusion, with kitti00, reverse and crossing held out; mean AR@1 over all 12
// cases, the default 86.3):
//  - sga-range: mean log-range per elevation band x sector (8 x 32): 60.6, lowest on lateral
//    offsets and occlusion (a range seen through one band changes as the sensor moves, and a car
//    in front replaces the range behind it); sga-mixed (half of each) was 5 points below;
//  - on the three tuning scenarios: ring_scale_m 1 m (log(1 + d), rings mostly inside the blind
//    circle of the lowest beam):
//    3 points lower, 8 m and 30 m 1 lower; 16 x 16 beat 8 rings x 32 sectors by 1 and
//    32 rings x 8 sectors by 5 (at 1 m);
//  - a full search over all 16 sector shifts instead of +-2: +0.3 points (the alignment is
//    rarely the failure; the second alignment covers most of what it misses).
// Retrieval key: the 256-d descriptor itself (exact linear scan in the database: 0.08 ms at 1k
// keyframes, 1.2 ms at 10k), or the rotation-invariant 32-d ring key in a KD-tree (sga-ringkey,
// 50 candidates: 0.6 ms at 10k, mean AR@1 85.0; with 10 candidates 10 points lower).
//
// Ambiguous alignment: when the second-highest saliency peak (at least peak_separation_deg from
// the first) reaches ambiguity_ratio of the first, a second descriptor aligned at that peak is
// kept as an alternate; retrieval stores and queries both. Measured (`cairn bench recall --method
// sga-single` keeps one alignment): the two highest peaks are within 20% of each other in 80% of
// the benchmark's scans, and dropping the alternate costs 10 points of mean AR@1 (76.4), 6 to 13
// on every cross-robot scenario, 7 even on reverse revisits.
#pragma once

#include "cairn/place_recognition/descriptor.hpp"

namespace cairn::place_recognition {

/// What the encoder pools from the aligned image (see the header comment).
enum class SgaEncoder {
  kRangeBands,   ///< mean log-range per elevation band x azimuth sector
  kHeightRings,  ///< highest point per (log-spaced) horizontal ring x azimuth sector
  kMixed,        ///< half of each
};

/// What the KD-tree indexes (the full descriptor always re-ranks).
enum class SgaKey {
  kFull,   ///< the 256-d descriptor itself, one row per alignment
  kRings,  ///< per ring, the mean and RMS of its sectors: rotation-invariant, one row per scan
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
  double ring_scale_m = 15;         ///< height rings: ring k ends where log(1 + d / ring_scale_m) reaches (k + 1) / bands of its value at max_range_m
  int shift_search = 2;             ///< sectors tried either side in Distance
  double ambiguity_ratio = 0.8;     ///< second peak / first peak that triggers an alternate; > 1: never
  double peak_separation_deg = 30;  ///< peaks closer than this are one peak
  SgaKey key = SgaKey::kFull;       ///< kRings: faster retrieval in large databases, lower recall (sga-ringkey)
  std::size_t candidates = 10;      ///< retrieved candidates re-ranked by the full distance (25: the same recall)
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
  std::size_t key_size() const override;
  Descriptor Describe(const OrganizedScan& scan) const override;
  double Distance(const Descriptor& query, const Descriptor& candidate) const override;
  /// int8 levels of the descriptor (the key, when it is the ring key, is recomputed from them).
  std::size_t WireBytes() const override { return static_cast<std::size_t>(options_.bands * options_.sectors); }
  std::size_t candidates() const override { return options_.candidates; }
  const SgaOptions& options() const { return options_; }

  /// The yaw of T_target_source the two descriptors' alignments imply (the canonical columns and
  /// the best sector shift of the pairing that Distance picks) [rad]: the initial guess for
  /// registering two scans whose frames are not yet tied. NaN for descriptors without the
  /// alignment columns (made by another method or an older version).
  double RelativeYaw(const Descriptor& target, const Descriptor& source) const;

  /// The encoder of an aligned range image (rows x cols, row-major).
  std::vector<float> Encode(const OrganizedScan& scan, int start) const;

 private:
  SgaOptions options_;
};

}  // namespace cairn::place_recognition
