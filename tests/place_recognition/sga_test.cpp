#include "cairn/place_recognition/sga.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <random>

#include "scan_fixture.hpp"

namespace cairn::place_recognition {
namespace {

OrganizedScan RandomScan(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.5f, 60.0f);
  std::bernoulli_distribution hole(0.1);
  OrganizedScan s;
  s.rows = rows;
  s.cols = cols;
  for (int i = 0; i < rows * cols; ++i) {
    const float r = hole(rng) ? 0.0f : u(rng);
    s.range.push_back(r);
    s.xyz.push_back(r > 0 ? Eigen::Vector3f(r, 0, 0) : Eigen::Vector3f::Constant(std::nanf("")));
  }
  return s;
}

// Eq. 1-4 written out the slow way: complex DFT, sorted median, explicit circular window.
std::vector<double> BruteSaliency(const OrganizedScan& s, int k_low, int w, double alpha) {
  const int H = s.rows, W = s.cols;
  std::vector<double> E(W), G(W);
  for (int c = 0; c < W; ++c) {
    for (int k = 0; k < k_low; ++k) {
      std::complex<double> f = 0;
      for (int y = 0; y < H; ++y) f += static_cast<double>(s.Range(y, c)) * std::exp(std::complex<double>(0, -2 * M_PI * k * y / H));
      E[c] += std::abs(f);
    }
    std::vector<double> d;
    for (int y = 0; y + 1 < H; ++y) d.push_back(std::abs(s.Range(y + 1, c) - s.Range(y, c)));
    std::sort(d.begin(), d.end());
    G[c] = d.size() % 2 ? d[d.size() / 2] : 0.5 * (d[d.size() / 2 - 1] + d[d.size() / 2]);
  }
  std::vector<double> S(W);
  for (int c = 0; c < W; ++c) {
    double e = 0, g = 0;
    for (int i = -w / 2; i <= w / 2; ++i) {
      e += E[((c + i) % W + W) % W];
      g += G[((c + i) % W + W) % W];
    }
    S[c] = alpha * e / w + (1 - alpha) * g / w;
  }
  return S;
}

TEST(Sga, SaliencyIsEquationsOneToFourLiterally) {
  for (int rows : {16, 15}) {  // an even and an odd number of differences for the median
    const OrganizedScan s = RandomScan(rows, 360, 3 + rows);
    SgaOptions o;
    o.normalize_cues = false;
    o.k_low = 4;
    o.alpha = 0.3;
    o.smooth_deg = 7.0;  // w = 7 columns of 1 deg
    const SaliencyResult r = Saliency(s, o);
    const std::vector<double> ref = BruteSaliency(s, 4, 7, 0.3);
    ASSERT_EQ(r.saliency.size(), ref.size());
    for (std::size_t c = 0; c < ref.size(); ++c) EXPECT_NEAR(r.saliency[c], ref[c], 1e-6 * std::max(1.0, ref[c])) << c;
    EXPECT_EQ(r.peak, std::max_element(ref.begin(), ref.end()) - ref.begin());
  }
}

TEST(Sga, AlignedImageStartsAtThePeak) {
  const OrganizedScan s = RandomScan(4, 16, 9);
  const std::vector<float> a = AlignedRangeImage(s, 5);
  for (int y = 0; y < 4; ++y) {
    for (int c = 0; c < 16; ++c) EXPECT_EQ(a[y * 16 + c], s.Range(y, (c + 5) % 16));
  }
}

TEST(Sga, TurningTheSensorLeavesTheDescriptorUnchanged) {
  const testing::UrbanScans urban;
  const SgaDescriptor sga;
  const OrganizedScan s = urban.At(2, 3, 0.3);
  const Descriptor d = sga.Describe(s);
  ASSERT_EQ(d.data.size(), 256u);
  for (int k : {1, 450, 901, 1799}) {  // whole columns: the canonical shift absorbs any yaw
    const Descriptor r = sga.Describe(testing::RotateColumns(s, k));
    EXPECT_NEAR(sga.Distance(d, r), 0.0, 1e-6) << k;
  }
}

// The yaw between two scans of one place, from their alignments: the initial guess for GICP
// between robots whose frames are not tied yet.
TEST(Sga, RelativeYawOfTwoHeadingsAtOnePlace) {
  const testing::UrbanScans urban;
  const SgaDescriptor sga;
  int checked = 0;
  for (double yaw_target : {0.3, -2.0}) {
    for (double yaw_source : {0.3, 1.6, -2.9, 2.2}) {
      const Descriptor t = sga.Describe(urban.At(2, 3, yaw_target, 1));
      const Descriptor s = sga.Describe(urban.At(2.5, 3.3, yaw_source, 2));  // half a metre away, other noise
      const double expected = std::remainder(yaw_source - yaw_target, 2 * M_PI);
      const double got = sga.RelativeYaw(t, s);
      ASSERT_TRUE(std::isfinite(got));
      EXPECT_LT(std::abs(std::remainder(got - expected, 2 * M_PI)), 12 * M_PI / 180) << "target " << yaw_target << " source " << yaw_source << " got " << got;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8);
  Descriptor foreign;
  EXPECT_TRUE(std::isnan(sga.RelativeYaw(foreign, foreign)));
}

TEST(Sga, QuantizedUnitVector) {
  const testing::UrbanScans urban;
  const SgaDescriptor sga;
  const Descriptor d = sga.Describe(urban.At(-4, 1, 1.0));
  // int8 levels of the largest component, renormalized: every component a multiple of one step.
  double norm = 0, largest = 0;
  for (float v : d.data) {
    norm += v * v;
    largest = std::max(largest, std::abs(static_cast<double>(v)));
  }
  EXPECT_NEAR(norm, 1.0, 1e-5);
  const double step = largest / 127;
  for (float v : d.data) EXPECT_NEAR(v / step, std::round(v / step), 1e-3);
  EXPECT_EQ(sga.WireBytes(), 256u);
}

// A mirror-symmetric scene has two equal saliency peaks half a turn apart: the second alignment
// is kept. Breaking the symmetry with a dominant feature removes it.
TEST(Sga, TwoEqualPeaksKeepASecondAlignment) {
  OrganizedScan s = RandomScan(16, 360, 5);
  for (int y = 0; y < 16; ++y) {
    for (int c = 180; c < 360; ++c) {
      s.range[y * 360 + c] = s.range[y * 360 + c - 180];
      s.xyz[y * 360 + c] = s.xyz[y * 360 + c - 180];
    }
  }
  SgaOptions o;
  const SaliencyResult r = Saliency(s, o);
  EXPECT_NEAR(r.ratio, 1.0, 1e-9);
  EXPECT_EQ(std::abs(r.peak - r.second_peak), 180);
  const SgaDescriptor sga(o);
  const Descriptor d = sga.Describe(s);
  EXPECT_EQ(d.alternates.size(), 1u);
  EXPECT_EQ(d.alternate_data.size(), 1u);
  EXPECT_TRUE(d.store_alternates);
  for (int y = 0; y < 16; ++y) {
    for (int c = 40; c < 50; ++c) s.range[y * 360 + c] = y % 2 ? 90.0f : 30.0f;  // far and striped: both cues peak
  }
  EXPECT_LT(Saliency(s, o).ratio, o.ambiguity_ratio);
  EXPECT_TRUE(sga.Describe(s).alternates.empty());
}

TEST(Sga, NearbyPlacesAreCloserThanDistantOnes) {
  const testing::UrbanScans urban;
  const SgaDescriptor sga;
  const Descriptor a = sga.Describe(urban.At(0, 0, 0.0, 1));
  const Descriptor near = sga.Describe(urban.At(1.0, 0.5, 2.0, 2));
  const Descriptor far = sga.Describe(urban.At(-20, 18, 0.0, 3));
  EXPECT_LT(sga.Distance(a, near), sga.Distance(a, far));
}

// The ring key: 2 values per ring, equal for every rotation of the sensor and for either
// alignment of an ambiguous scan, so the tree holds one row per scan.
TEST(Sga, RingKeyIsRotationInvariantAndOneRowPerScan) {
  const testing::UrbanScans urban;
  SgaOptions o;
  o.key = SgaKey::kRings;
  const SgaDescriptor sga(o);
  EXPECT_EQ(sga.key_size(), 32u);
  EXPECT_EQ(sga.WireBytes(), 256u);
  const OrganizedScan s = urban.At(-3, 2, 0.7);
  const Descriptor d = sga.Describe(s);
  ASSERT_EQ(d.key.size(), 32u);
  EXPECT_TRUE(d.alternates.empty());
  EXPECT_FALSE(d.store_alternates);
  for (int k : {7, 600, 1333}) {
    const Descriptor r = sga.Describe(testing::RotateColumns(s, k));
    for (std::size_t i = 0; i < d.key.size(); ++i) EXPECT_NEAR(r.key[i], d.key[i], 1e-5) << k << " " << i;
  }
  // Mean and RMS of the ring's sectors (the mean scaled by sqrt(sectors)).
  double sum = 0, sq = 0;
  for (int c = 0; c < 16; ++c) {
    sum += d.data[5 * 16 + c];
    sq += d.data[5 * 16 + c] * d.data[5 * 16 + c];
  }
  EXPECT_NEAR(d.key[10], sum / 4, 1e-5);
  EXPECT_NEAR(d.key[11], std::sqrt(sq), 1e-5);
}

}  // namespace
}  // namespace cairn::place_recognition
