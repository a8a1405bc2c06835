#include "cairn/place_recognition/database.hpp"

#include <nanoflann.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <cmath>
#include <unordered_set>

#include "cairn/place_recognition/lidar_iris.hpp"
#include "cairn/place_recognition/scan_context.hpp"
#include "cairn/place_recognition/sga.hpp"

namespace cairn::place_recognition {

std::unique_ptr<PlaceDescriptor> MakeDescriptor(const std::string& name) {
  if (name == "sga") return std::make_unique<SgaDescriptor>();
  // Measured variants of SGA (see sga.hpp).
  if (name == "sga-range" || name == "sga-mixed" || name == "sga-single" || name == "sga-ringkey") {
    SgaOptions o;
    if (name == "sga-range") {
      o.encoder = SgaEncoder::kRangeBands;
      o.bands = 8;
      o.sectors = 32;
    }
    if (name == "sga-mixed") o.encoder = SgaEncoder::kMixed;
    if (name == "sga-single") o.ambiguity_ratio = 2;
    if (name == "sga-ringkey") {
      o.key = SgaKey::kRings;
      o.candidates = 50;
    }
    return std::make_unique<SgaDescriptor>(o);
  }
  if (name == "sc++") return std::make_unique<ScanContextPlusPlus>();
  if (name == "iris") return std::make_unique<LidarIris>();
  return nullptr;
}

std::vector<std::string> DescriptorNames() { return {"sga", "sc++", "iris"}; }

// Keys stored flat; each row names its entry (alternates add rows for the same entry). Keys of
// up to kTreeMaxDims values go into a nanoflann KD-tree; longer ones are searched by an exact
// linear scan (one matrix-vector product), because a KD-tree in hundreds of dimensions prunes
// almost nothing and only adds its overhead (measured: cairn-bench-localization retrieval).
struct PlaceDatabase::Index {
  static constexpr std::size_t kTreeMaxDims = 64;
  struct Adaptor {
    const Index* self;
    std::size_t kdtree_get_point_count() const { return self->owner.size(); }
    float kdtree_get_pt(std::size_t i, std::size_t d) const { return self->keys[i * self->dims + d]; }
    template <class B>
    bool kdtree_get_bbox(B&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexDynamicAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, -1, std::uint32_t>;

  explicit Index(std::size_t d) : dims(d), adaptor{this} {
    if (dims <= kTreeMaxDims) tree = std::make_unique<Tree>(static_cast<int>(d), adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }

  std::size_t dims;
  std::vector<float> keys;
  std::vector<float> squared_norms;  ///< per row, for the linear scan
  std::vector<std::size_t> owner;    ///< row -> entry
  Adaptor adaptor;
  std::unique_ptr<Tree> tree;
};

namespace {

// k nearest rows whose entries the filter accepts (nanoflann result-set interface).
class FilteredKnn {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;
  FilteredKnn(std::size_t k, std::function<bool(std::uint32_t)> ok) : k_(k), ok_(std::move(ok)) {}
  bool full() const { return best_.size() == k_; }
  float worstDist() const { return full() ? best_.back().first : std::numeric_limits<float>::max(); }
  bool addPoint(float dist, std::uint32_t index) {
    if (full() && dist >= best_.back().first) return true;
    if (!ok_(index)) return true;
    auto it = std::upper_bound(best_.begin(), best_.end(), std::make_pair(dist, index));
    best_.insert(it, {dist, index});
    if (best_.size() > k_) best_.pop_back();
    return true;
  }
  const std::vector<std::pair<float, std::uint32_t>>& best() const { return best_; }

 private:
  std::size_t k_;
  std::function<bool(std::uint32_t)> ok_;
  std::vector<std::pair<float, std::uint32_t>> best_;
};

}  // namespace

PlaceDatabase::PlaceDatabase(const PlaceDescriptor& method) : method_(method), index_(std::make_unique<Index>(method.key_size())) {}
PlaceDatabase::~PlaceDatabase() = default;

Result<std::size_t> PlaceDatabase::Add(Descriptor d, const PlaceEntry& e) {
  auto check = [&](const std::vector<float>& key) -> Result<void> {
    if (key.size() != index_->dims) {
      return Error{method_.name() + " key of " + std::to_string(key.size()) + " values, expected " + std::to_string(index_->dims)};
    }
    for (float v : key) {
      if (!std::isfinite(v)) return Error{method_.name() + " key holds a non-finite value"};
    }
    return Ok();
  };
  if (auto ok = check(d.key); !ok) return Error{ok.error()};
  if (d.store_alternates) {
    for (const auto& a : d.alternates) {
      if (auto ok = check(a); !ok) return Error{ok.error()};
    }
  }
  const std::size_t id = entries_.size();
  auto add_row = [&](const std::vector<float>& key) {
    index_->keys.insert(index_->keys.end(), key.begin(), key.end());
    index_->squared_norms.push_back(Eigen::Map<const Eigen::VectorXf>(key.data(), static_cast<Eigen::Index>(key.size())).squaredNorm());
    index_->owner.push_back(id);
    const auto row = static_cast<std::uint32_t>(index_->owner.size() - 1);
    if (index_->tree) index_->tree->addPoints(row, row);
  };
  add_row(d.key);
  if (d.store_alternates) {
    for (const auto& a : d.alternates) add_row(a);
  }
  entries_.push_back(e);
  descriptors_.push_back(std::move(d));
  return id;
}

std::vector<PlaceMatch> PlaceDatabase::Query(const Descriptor& q, std::size_t top_k, const Filter& accept, double max_distance) const {
  std::vector<std::size_t> pool;
  if (method_.candidates() == 0) {
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      if (!accept || accept(entries_[i])) pool.push_back(i);
    }
  } else if (q.key.size() == index_->dims && !entries_.empty()) {
    const std::size_t k = std::max(method_.candidates(), top_k);
    std::unordered_set<std::size_t> seen;
    // Linear scan: per entry, the smallest squared L2 distance of any of its rows to any query key.
    auto scan = [&] {
      const auto rows = static_cast<Eigen::Index>(index_->owner.size()), dims = static_cast<Eigen::Index>(index_->dims);
      const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> K(index_->keys.data(), rows, dims);
      std::vector<float> best(entries_.size(), std::numeric_limits<float>::infinity());
      auto one = [&](const std::vector<float>& key) {
        const Eigen::Map<const Eigen::VectorXf> v(key.data(), dims);
        const Eigen::VectorXf dots = K * v;
        const float vv = v.squaredNorm();
        for (Eigen::Index r = 0; r < rows; ++r) {
          float& b = best[index_->owner[static_cast<std::size_t>(r)]];
          b = std::min(b, index_->squared_norms[static_cast<std::size_t>(r)] - 2 * dots[r] + vv);
        }
      };
      one(q.key);
      for (const auto& a : q.alternates) {
        if (a.size() == index_->dims) one(a);
      }
      std::vector<std::pair<float, std::size_t>> ranked;
      ranked.reserve(entries_.size());
      for (std::size_t e = 0; e < entries_.size(); ++e) {
        if (!accept || accept(entries_[e])) ranked.emplace_back(best[e], e);
      }
      const std::size_t n = std::min(k, ranked.size());
      std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(n), ranked.end());
      for (std::size_t i = 0; i < n; ++i) pool.push_back(ranked[i].second);
    };
    auto search = [&](const std::vector<float>& key) {
      FilteredKnn result(k, [&](std::uint32_t row) { return !accept || accept(entries_[index_->owner[row]]); });
      index_->tree->findNeighbors(result, key.data(), nanoflann::SearchParams());
      for (const auto& [dist, row] : result.best()) {
        if (seen.insert(index_->owner[row]).second) pool.push_back(index_->owner[row]);
      }
    };
    if (!index_->tree) {
      scan();
    } else {
      search(q.key);
      for (const auto& a : q.alternates) {
        if (a.size() == index_->dims) search(a);
      }
    }
  }
  std::vector<PlaceMatch> out;
  out.reserve(pool.size());
  for (std::size_t i : pool) {
    const double d = method_.Distance(q, descriptors_[i]);
    if (d <= max_distance) out.push_back({i, d});
  }
  std::sort(out.begin(), out.end(), [](const PlaceMatch& a, const PlaceMatch& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.entry < b.entry;
  });
  if (out.size() > top_k) out.resize(top_k);
  return out;
}

}  // namespace cairn::place_recognition
