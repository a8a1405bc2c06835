#include "cairn/place_recognition/sga.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace cairn::place_recognition {
namespace {

// Circular moving average of odd width w (Eq. 3).
std::vector<double> CircularMean(const std::vector<double>& v, int w) {
  const int n = static_cast<int>(v.size());
  std::vector<double> out(n, 0.0);
  const int h = w / 2;
  double acc = 0;
  for (int i = -h; i <= h; ++i) acc += v[((i % n) + n) % n];
  for (int c = 0; c < n; ++c) {
    out[c] = acc / w;
    acc += v[(c + h + 1) % n] - v[((c - h) % n + n) % n];
  }
  return out;
}

}  // namespace

SaliencyResult Saliency(const OrganizedScan& scan, const SgaOptions& o) {
  const int H = scan.rows, W = scan.cols;
  const int K = std::clamp(o.k_low, 1, H);
  // DFT twiddles along elevation for k < K.
  std::vector<double> cs(static_cast<std::size_t>(K) * H), sn(cs.size());
  for (int k = 0; k < K; ++k) {
    for (int y = 0; y < H; ++y) {
      cs[k * H + y] = std::cos(2 * M_PI * k * y / H);
      sn[k * H + y] = std::sin(2 * M_PI * k * y / H);
    }
  }
  std::vector<double> E(W), G(W), diffs(H - 1);
  for (int c = 0; c < W; ++c) {
    double e = 0;
    for (int k = 0; k < K; ++k) {
      double re = 0, im = 0;
      for (int y = 0; y < H; ++y) {
        const double r = scan.Range(y, c);
        re += r * cs[k * H + y];
        im -= r * sn[k * H + y];
      }
      e += std::hypot(re, im);
    }
    E[c] = e;
    for (int y = 0; y + 1 < H; ++y) diffs[y] = std::abs(scan.Range(y + 1, c) - scan.Range(y, c));
    auto mid = diffs.begin() + (H - 1) / 2;
    std::nth_element(diffs.begin(), mid, diffs.end());
    double m = *mid;
    if ((H - 1) % 2 == 0) m = 0.5 * (m + *std::max_element(diffs.begin(), mid));  // even count: mean of the middle two
    G[c] = m;
  }
  int w = std::max(1, static_cast<int>(std::lround(o.smooth_deg / 360.0 * W)));
  if (w % 2 == 0) ++w;
  std::vector<double> Eb = CircularMean(E, w), Gb = CircularMean(G, w);
  double se = 1, sg = 1;
  if (o.normalize_cues) {
    const double me = std::accumulate(Eb.begin(), Eb.end(), 0.0) / W, mg = std::accumulate(Gb.begin(), Gb.end(), 0.0) / W;
    se = me > 0 ? 1 / me : 1;
    sg = mg > 0 ? 1 / mg : 1;
  }
  SaliencyResult r;
  r.saliency.resize(W);
  for (int c = 0; c < W; ++c) r.saliency[c] = o.alpha * se * Eb[c] + (1 - o.alpha) * sg * Gb[c];
  r.peak = static_cast<int>(std::max_element(r.saliency.begin(), r.saliency.end()) - r.saliency.begin());
  const int sep = static_cast<int>(std::lround(o.peak_separation_deg / 360.0 * W));
  double best = -1;
  for (int c = 0; c < W; ++c) {
    const int d = std::abs(c - r.peak), circ = std::min(d, W - d);
    if (circ < sep) continue;
    // A peak: not lower than its neighbours.
    const double s = r.saliency[c];
    if (s < r.saliency[(c + 1) % W] || s < r.saliency[(c + W - 1) % W]) continue;
    if (s > best) {
      best = s;
      r.second_peak = c;
    }
  }
  r.ratio = (r.second_peak >= 0 && r.saliency[r.peak] > 0) ? best / r.saliency[r.peak] : 0.0;
  return r;
}

std::vector<float> AlignedRangeImage(const OrganizedScan& scan, int start) {
  std::vector<float> out(scan.range.size());
  for (int y = 0; y < scan.rows; ++y) {
    for (int c = 0; c < scan.cols; ++c) out[static_cast<std::size_t>(y) * scan.cols + c] = scan.Range(y, (c + start) % scan.cols);
  }
  return out;
}

SgaDescriptor::SgaDescriptor(SgaOptions options) : options_(options) {}

namespace {

// Mean log-range per elevation band x azimuth sector of the aligned image; holes count as max range.
void RangeBands(const OrganizedScan& scan, int start, int B, int S, double max_range, double* out) {
  const double log_max = std::log1p(max_range);
  std::vector<int> count(static_cast<std::size_t>(B) * S, 0);
  for (int i = 0; i < B * S; ++i) out[i] = 0;
  for (int y = 0; y < scan.rows; ++y) {
    const int b = std::min(B - 1, y * B / scan.rows);
    for (int c = 0; c < scan.cols; ++c) {
      const int s = std::min(S - 1, c * S / scan.cols);
      const float r = scan.Range(y, (c + start) % scan.cols);
      out[b * S + s] += (r > 0 && r < max_range) ? std::log1p(r) / log_max : 1.0;
      ++count[b * S + s];
    }
  }
  for (int i = 0; i < B * S; ++i) out[i] = count[i] ? out[i] / count[i] : 1.0;
}

// Highest point (z above the lowest return, normalized by 10 m) per log-spaced ring x sector.
void HeightRings(const OrganizedScan& scan, int start, int R, int S, double max_range, double ring_scale, double* out) {
  for (int i = 0; i < R * S; ++i) out[i] = 0;
  float zmin = 0;
  for (std::size_t i = 0; i < scan.range.size(); ++i) {
    if (scan.range[i] > 0) zmin = std::min(zmin, scan.xyz[i].z());
  }
  const double scale = std::max(ring_scale, 1e-3);
  const double log_max = std::log1p(max_range / scale);
  for (int y = 0; y < scan.rows; ++y) {
    for (int c = 0; c < scan.cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(y) * scan.cols + (c + start) % scan.cols;
      if (scan.range[i] <= 0) continue;
      const Eigen::Vector3f& p = scan.xyz[i];
      const double d = std::hypot(p.x(), p.y());
      if (d >= max_range) continue;
      const int ring = std::min(R - 1, static_cast<int>(std::log1p(d / scale) / log_max * R));
      const int s = std::min(S - 1, c * S / scan.cols);
      out[ring * S + s] = std::max(out[ring * S + s], std::min(1.0, (p.z() - zmin) / 10.0));
    }
  }
}

}  // namespace

std::vector<float> SgaDescriptor::Encode(const OrganizedScan& scan, int start) const {
  const int B = options_.bands, S = options_.sectors;
  std::vector<double> cell(static_cast<std::size_t>(B) * S, 0.0);
  switch (options_.encoder) {
    case SgaEncoder::kRangeBands:
      RangeBands(scan, start, B, S, options_.max_range_m, cell.data());
      break;
    case SgaEncoder::kHeightRings:
      HeightRings(scan, start, B, S, options_.max_range_m, options_.ring_scale_m, cell.data());
      break;
    case SgaEncoder::kMixed:
      RangeBands(scan, start, B / 2, S, options_.max_range_m, cell.data());
      HeightRings(scan, start, B - B / 2, S, options_.max_range_m, options_.ring_scale_m, cell.data() + (B / 2) * S);
      break;
  }
  // Circular [1 2 1] / 4 smoothing along azimuth.
  std::vector<double> smooth(cell.size());
  for (int b = 0; b < B; ++b) {
    for (int s = 0; s < S; ++s) {
      smooth[b * S + s] = 0.25 * cell[b * S + (s + S - 1) % S] + 0.5 * cell[b * S + s] + 0.25 * cell[b * S + (s + 1) % S];
    }
  }
  const double mean = std::accumulate(smooth.begin(), smooth.end(), 0.0) / static_cast<double>(smooth.size());
  double norm = 0;
  for (double& v : smooth) {
    v -= mean;
    norm += v * v;
  }
  norm = std::sqrt(norm);
  std::vector<float> out(smooth.size());
  if (norm <= 0) return out;  // a featureless scan: the zero vector, at distance 1 from everything
  if (options_.quantize) {
    // int8 levels of the largest component (what goes on the wire), renormalized to unit length.
    double largest = 0;
    for (double v : smooth) largest = std::max(largest, std::abs(v));
    double qnorm = 0;
    for (double& v : smooth) {
      v = std::round(v / largest * 127.0);
      qnorm += v * v;
    }
    norm = std::sqrt(qnorm);
  }
  for (std::size_t i = 0; i < smooth.size(); ++i) out[i] = static_cast<float>(smooth[i] / norm);
  return out;
}

std::size_t SgaDescriptor::key_size() const {
  const auto cells = static_cast<std::size_t>(options_.bands * options_.sectors);
  return options_.key == SgaKey::kFull ? cells : 2 * static_cast<std::size_t>(options_.bands);
}

namespace {

// Per ring (row of the descriptor), the mean and the RMS over its sectors: the same for any
// circular shift of the sectors, so for either alignment of the scan.
std::vector<float> RingKey(const std::vector<float>& data, int rings, int sectors) {
  std::vector<float> key(2 * static_cast<std::size_t>(rings));
  for (int r = 0; r < rings; ++r) {
    double sum = 0, sq = 0;
    for (int s = 0; s < sectors; ++s) {
      const double v = data[static_cast<std::size_t>(r) * sectors + s];
      sum += v;
      sq += v * v;
    }
    key[2 * r] = static_cast<float>(sum / std::sqrt(static_cast<double>(sectors)));
    key[2 * r + 1] = static_cast<float>(std::sqrt(sq));
  }
  return key;
}

}  // namespace

Descriptor SgaDescriptor::Describe(const OrganizedScan& scan) const {
  const SaliencyResult s = Saliency(scan, options_);
  Descriptor d;
  d.data = Encode(scan, s.peak);
  const bool ambiguous = s.second_peak >= 0 && s.ratio >= options_.ambiguity_ratio;
  if (ambiguous) d.alternate_data.push_back(Encode(scan, s.second_peak));
  d.aux = {static_cast<float>(scan.cols), static_cast<float>(s.peak)};
  if (ambiguous) d.aux.push_back(static_cast<float>(s.second_peak));
  if (options_.key == SgaKey::kFull) {
    d.key = d.data;
    if (ambiguous) {
      d.alternates.push_back(d.alternate_data.back());
      d.store_alternates = true;  // either alignment of the stored scan may be the one a query finds
    }
  } else {
    d.key = RingKey(d.data, options_.bands, options_.sectors);  // one key for both alignments
  }
  return d;
}

namespace {

struct Pairing {
  double cosine = -2;
  std::size_t q = 0, c = 0;  ///< alignment index: 0 the primary, i the (i-1)th alternate
  int shift = 0;             ///< q's sector s meets c's sector s + shift
};

// Best cosine over small sector shifts, over every pairing of the two sides' alignments.
Pairing BestPairing(const Descriptor& q, const Descriptor& c, int bands, int sectors, int shift_search) {
  auto cosine = [&](const std::vector<float>& a, const std::vector<float>& b, int* best_shift) {
    double na = 0, nb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      na += static_cast<double>(a[i]) * a[i];
      nb += static_cast<double>(b[i]) * b[i];
    }
    if (!(na > 0 && nb > 0)) return -1.0;
    double best = -2;
    for (int shift = -shift_search; shift <= shift_search; ++shift) {
      const int k = ((shift % sectors) + sectors) % sectors;  // a's sector s meets b's sector s + k
      double dot = 0;
      for (int band = 0; band < bands; ++band) {
        const float* x = a.data() + band * sectors;
        const float* y = b.data() + band * sectors;
        for (int s = 0; s < sectors - k; ++s) dot += static_cast<double>(x[s]) * y[s + k];
        for (int s = sectors - k; s < sectors; ++s) dot += static_cast<double>(x[s]) * y[s + k - sectors];
      }
      if (dot > best) best = dot, *best_shift = shift;
    }
    return best / std::sqrt(na * nb);
  };
  Pairing best;
  for (std::size_t i = 0; i <= q.alternate_data.size(); ++i) {
    const auto& a = i == 0 ? q.data : q.alternate_data[i - 1];
    for (std::size_t j = 0; j <= c.alternate_data.size(); ++j) {
      const auto& b = j == 0 ? c.data : c.alternate_data[j - 1];
      int shift = 0;
      const double v = cosine(a, b, &shift);
      if (v > best.cosine) best = {v, i, j, shift};
    }
  }
  return best;
}

}  // namespace

double SgaDescriptor::Distance(const Descriptor& q, const Descriptor& c) const {
  return std::clamp(1.0 - BestPairing(q, c, options_.bands, options_.sectors, options_.shift_search).cosine, 0.0, 2.0);
}

double SgaDescriptor::RelativeYaw(const Descriptor& target, const Descriptor& source) const {
  // aux = {columns, start of the primary alignment, starts of the alternates...}
  if (target.aux.size() != target.alternate_data.size() + 2 || source.aux.size() != source.alternate_data.size() + 2 ||
      target.aux[0] != source.aux[0] || !(target.aux[0] > 0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const Pairing p = BestPairing(source, target, options_.bands, options_.sectors, options_.shift_search);
  const double W = target.aux[0];
  // Source aligned column j and target aligned column j + shift W / S see the same bearing;
  // column x looks along pi - 2 pi (x + 0.5) / W, so yaw_source - yaw_target follows.
  const double columns = target.aux[1 + p.c] - source.aux[1 + p.q] + p.shift * W / options_.sectors;
  return std::remainder(-2 * M_PI * columns / W, 2 * M_PI);
}

}  // namespace cairn::place_recognition
