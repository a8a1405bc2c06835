#include "cairn/place_recognition/lidar_iris.hpp"

#include <unsupported/Eigen/FFT>

#include <bit>
#include <cmath>
#include <complex>

namespace cairn::place_recognition {
namespace {

constexpr int kR = LidarIris::kRings, kS = LidarIris::kSectors;
constexpr int kBins = kS / 2 + 1;  // non-negative frequencies of a row

}  // namespace

LidarIris::LidarIris(LidarIrisOptions options) : options_(options) {
  // The reference's LogGaborFilter: radius i / ndata for i <= ndata / 2 (radius 0 set to 1, then the
  // DC gain zeroed), negative frequencies left at zero (an analytic signal).
  double wavelength = options_.min_wavelength;
  for (int s = 0; s < options_.scales; ++s) {
    const double fo = 1.0 / wavelength;
    std::vector<float> g(kS, 0.0f);
    for (int i = 1; i < kBins; ++i) {
      const double radius = static_cast<double>(i) / kS;
      const double l = std::log(radius / fo);
      g[i] = static_cast<float>(std::exp(-(l * l) / (2 * std::log(options_.sigma_on_f) * std::log(options_.sigma_on_f))));
    }
    filters_.push_back(std::move(g));
    wavelength *= options_.mult;
  }
}

std::vector<std::uint8_t> LidarIris::IrisImage(const OrganizedScan& scan) {
  std::vector<std::uint8_t> img(static_cast<std::size_t>(kR) * kS, 0);
  for (std::size_t i = 0; i < scan.xyz.size(); ++i) {
    if (scan.range[i] <= 0) continue;
    const Eigen::Vector3f& p = scan.xyz[i];
    const float dis = std::hypot(p.x(), p.y());
    const float yaw = std::atan2(p.y(), p.x()) * 180.0f / static_cast<float>(M_PI) + 180.0f;
    const int q_dis = std::clamp(static_cast<int>(std::floor(dis)), 0, kR - 1);
    const int q_arc = std::clamp(static_cast<int>(std::ceil(p.z() + 5.0f)), 0, 7);
    const int q_yaw = std::clamp(static_cast<int>(std::floor(yaw + 0.5f)), 0, kS - 1);
    img[static_cast<std::size_t>(q_dis) * kS + q_yaw] |= static_cast<std::uint8_t>(1u << q_arc);
  }
  return img;
}

Descriptor LidarIris::Describe(const OrganizedScan& scan) const {
  const std::vector<std::uint8_t> img = IrisImage(scan);
  Eigen::FFT<float> fft;
  Descriptor d;
  d.key.assign(kR, 0.0f);
  const int W = words_per_column();
  d.bits.assign(static_cast<std::size_t>(2 * W) * kS, 0);  // per column: W code words, then W mask words
  d.aux.resize(static_cast<std::size_t>(kR) * kBins * 2);   // row spectra (re, im) for the shift estimate
  std::vector<float> row(kS);
  std::vector<std::complex<float>> spec, filtered(kS), response;
  for (int r = 0; r < kR; ++r) {
    for (int c = 0; c < kS; ++c) {
      row[c] = img[static_cast<std::size_t>(r) * kS + c];
      d.key[r] += row[c] / kS;
    }
    fft.fwd(spec, row);  // full spectrum (kS bins) of a real row
    for (int k = 0; k < kBins; ++k) {
      d.aux[(static_cast<std::size_t>(r) * kBins + k) * 2] = spec[k].real();
      d.aux[(static_cast<std::size_t>(r) * kBins + k) * 2 + 1] = spec[k].imag();
    }
    for (int s = 0; s < options_.scales; ++s) {
      for (int k = 0; k < kS; ++k) filtered[k] = spec[k] * filters_[s][k];
      fft.inv(response, filtered);
      for (int c = 0; c < kS; ++c) {
        const std::complex<float> v = response[c];
        const bool masked = std::abs(v) < 1e-4f;
        const int rows_re = s * kR + r, rows_im = (options_.scales + s) * kR + r;  // the reference's vconcat order
        std::uint64_t* col = &d.bits[static_cast<std::size_t>(c) * 2 * W];
        if (v.real() > 0) col[rows_re / 64] |= 1ull << (rows_re % 64);
        if (v.imag() > 0) col[rows_im / 64] |= 1ull << (rows_im % 64);
        if (masked) {
          col[W + rows_re / 64] |= 1ull << (rows_re % 64);
          col[W + rows_im / 64] |= 1ull << (rows_im % 64);
        }
      }
    }
  }
  return d;
}

double LidarIris::Distance(const Descriptor& q, const Descriptor& c) const {
  const int W = words_per_column();
  // Azimuth shift of c relative to q by phase correlation: sum over rows of Q conj(C), normalized.
  std::vector<std::complex<float>> cross(kS, {0.0f, 0.0f});
  for (int r = 0; r < kR; ++r) {
    for (int k = 0; k < kBins; ++k) {
      const std::size_t i = (static_cast<std::size_t>(r) * kBins + k) * 2;
      const std::complex<float> a(q.aux[i], q.aux[i + 1]), b(c.aux[i], c.aux[i + 1]);
      cross[k] += a * std::conj(b);
    }
  }
  for (int k = 0; k < kBins; ++k) {
    const float m = std::abs(cross[k]);
    cross[k] = m > 1e-9f ? cross[k] / m : std::complex<float>(0, 0);
  }
  for (int k = kBins; k < kS; ++k) cross[k] = std::conj(cross[kS - k]);
  Eigen::FFT<float> fft;
  std::vector<float> corr;
  fft.inv(corr, cross);
  int shift = 0;
  for (int i = 1; i < kS; ++i) {
    if (corr[i] > corr[shift]) shift = i;
  }
  // q(col) ~ c(col - shift): compare q's column col with c's column col - shift.
  auto hamming = [&](int base) {
    double best = 1.0;
    for (int s = base - 2; s <= base + 2; ++s) {
      std::size_t diff = 0, total = 0;
      for (int col = 0; col < kS; ++col) {
        const std::uint64_t* a = &q.bits[static_cast<std::size_t>(col) * 2 * W];
        const std::uint64_t* b = &c.bits[static_cast<std::size_t>(((col - s) % kS + kS) % kS) * 2 * W];
        for (int w = 0; w < W; ++w) {
          const std::uint64_t mask = a[W + w] | b[W + w];
          diff += static_cast<std::size_t>(std::popcount((a[w] ^ b[w]) & ~mask));
          total += static_cast<std::size_t>(64 - std::popcount(mask));
        }
      }
      // Padding bits of the last word are 0 in both codes and unmasked: they count as agreeing.
      if (total > 0) best = std::min(best, static_cast<double>(diff) / static_cast<double>(total));
    }
    return best;
  };
  double best = hamming(shift);
  if (options_.reverse) best = std::min(best, hamming(shift + kS / 2));
  return best;
}

std::size_t LidarIris::WireBytes() const {
  return static_cast<std::size_t>(kR) * kS + 2 * static_cast<std::size_t>(2 * options_.scales * kR) * kS / 8;
}

}  // namespace cairn::place_recognition
