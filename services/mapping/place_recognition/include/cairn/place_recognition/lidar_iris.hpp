// LiDAR-Iris (Wang et al., IROS 2020), following the authors' reference (BigMoWangying/LiDAR-Iris):
// an 80 x 360 image of 1 m rings x 1 deg sectors whose 8 bits mark the 1 m height slices that
// hold a point (slice ceil(z + 5)); each row is filtered by nscale 1-D log-Gabor filters along
// azimuth (min wavelength 18, multiplier 1.6, sigma_on_f 0.75); the signs of the real and
// imaginary responses are the binary code, near-zero magnitudes the mask. Matching estimates
// the azimuth shift by phase correlation (here summed over rows, along azimuth only), then takes
// the least masked Hamming distance within +-2 columns of it, for the scan as is and turned by
// 180 deg (reverse revisits). Retrieval compares against every entry, as the reference does.
#pragma once

#include "cairn/place_recognition/descriptor.hpp"

namespace cairn::place_recognition {

struct LidarIrisOptions {
  int scales = 4;
  int min_wavelength = 18;
  double mult = 1.6;
  double sigma_on_f = 0.75;
  bool reverse = true;  ///< also match turned by 180 deg (the reference's matchNum 2)
};

class LidarIris final : public PlaceDescriptor {
 public:
  static constexpr int kRings = 80, kSectors = 360;

  explicit LidarIris(LidarIrisOptions options = {});
  std::string name() const override { return "iris"; }
  std::size_t key_size() const override { return kRings; }
  Descriptor Describe(const OrganizedScan& scan) const override;
  double Distance(const Descriptor& query, const Descriptor& candidate) const override;
  std::size_t WireBytes() const override;  ///< image + code + mask bits
  std::size_t candidates() const override { return 0; }

  /// The 80 x 360 iris image (row-major bytes).
  static std::vector<std::uint8_t> IrisImage(const OrganizedScan& scan);

 private:
  int words_per_column() const { return (2 * options_.scales * kRings + 63) / 64; }
  LidarIrisOptions options_;
  std::vector<std::vector<float>> filters_;  ///< per scale, the log-Gabor gain per frequency bin
};

}  // namespace cairn::place_recognition
