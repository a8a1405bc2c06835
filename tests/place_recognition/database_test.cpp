#include "cairn/place_recognition/database.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace cairn::place_recognition {
namespace {

// A descriptor whose distance is the L2 distance of its keys: retrieval must equal brute force.
// 8-d keys go through the KD-tree, 200-d ones through the linear scan.
class L2Descriptor final : public PlaceDescriptor {
 public:
  L2Descriptor(std::size_t candidates, std::size_t dims) : candidates_(candidates), dims_(dims) {}
  std::string name() const override { return "l2"; }
  std::size_t key_size() const override { return dims_; }
  Descriptor Describe(const OrganizedScan&) const override { return {}; }
  double Distance(const Descriptor& a, const Descriptor& b) const override {
    double d = 0;
    for (std::size_t i = 0; i < dims_; ++i) d += (a.key[i] - b.key[i]) * (a.key[i] - b.key[i]);
    return std::sqrt(d);
  }
  std::size_t WireBytes() const override { return 4 * dims_; }
  std::size_t candidates() const override { return candidates_; }

 private:
  std::size_t candidates_, dims_;
};

class Dims : public ::testing::TestWithParam<std::size_t> {};

Descriptor Random(std::mt19937_64& rng, std::size_t dims) {
  std::normal_distribution<float> n(0, 1);
  Descriptor d;
  d.key.resize(dims);
  for (float& v : d.key) v = n(rng);
  return d;
}

TEST_P(Dims, RetrievalMatchesBruteForceWithFilters) {
  const std::size_t dims = GetParam();
  for (std::size_t candidates : {0u, 5u}) {
    const L2Descriptor method(candidates, dims);
    PlaceDatabase db(method);
    std::mt19937_64 rng(3);
    std::vector<Descriptor> all;
    for (int i = 0; i < 500; ++i) {
      all.push_back(Random(rng, dims));
      ASSERT_EQ(*db.Add(all.back(), {static_cast<std::uint32_t>(i % 3), static_cast<std::uint64_t>(i), i * 0.1}), static_cast<std::size_t>(i));
    }
    for (int q = 0; q < 50; ++q) {
      const Descriptor query = Random(rng, dims);
      auto accept = [](const PlaceEntry& e) { return e.robot != 1 && e.stamp < 40.0; };
      std::vector<std::pair<double, std::size_t>> ref;
      for (std::size_t i = 0; i < all.size(); ++i) {
        if (accept(db.entry(i))) ref.emplace_back(method.Distance(query, all[i]), i);
      }
      std::sort(ref.begin(), ref.end());
      const auto got = db.Query(query, 3, accept);
      ASSERT_EQ(got.size(), 3u);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(got[k].entry, ref[k].second) << "candidates " << candidates << " query " << q << " rank " << k;
        EXPECT_NEAR(got[k].distance, ref[k].first, 1e-5);
      }
      EXPECT_TRUE(db.Query(query, 3, accept, ref[0].first - 1e-3).empty());  // the similarity gate
    }
  }
}

TEST_P(Dims, AlternatesAreStoredWhenAskedAndBadKeysRefused) {
  const std::size_t dims = GetParam();
  const L2Descriptor method(1, dims);  // the index's single nearest entry decides
  for (bool store : {true, false}) {
    PlaceDatabase db(method);
    Descriptor d;
    d.key.assign(dims, 0.0f);
    d.alternates.push_back(std::vector<float>(dims, 5.0f));
    d.store_alternates = store;
    ASSERT_TRUE(db.Add(d, {}).ok());
    Descriptor other;
    other.key.assign(dims, 1.0f);
    ASSERT_TRUE(db.Add(other, {}).ok());
    Descriptor q;
    q.key.assign(dims, 5.0f);  // on entry 0's alternate; entry 1's key is nearer than entry 0's
    const auto m = db.Query(q, 1);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_EQ(m[0].entry, store ? 0u : 1u);
    Descriptor wrong;
    wrong.key.assign(dims - 1, 0.0f);
    EXPECT_EQ(db.Add(wrong, {}).error(), "l2 key of " + std::to_string(dims - 1) + " values, expected " + std::to_string(dims));
    wrong.key.assign(dims, std::nanf(""));
    EXPECT_EQ(db.Add(wrong, {}).error(), "l2 key holds a non-finite value");
    EXPECT_EQ(db.size(), 2u);
  }
}

INSTANTIATE_TEST_SUITE_P(PlaceDatabase, Dims, ::testing::Values(8u, 200u), [](const auto& p) { return p.param > 64 ? "scan" : "tree"; });

}  // namespace
}  // namespace cairn::place_recognition
