#include "cairn/tsp/solver.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace cairn::tsp {
namespace {

CostMatrix RandomPlaces(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 100);
  std::vector<std::pair<double, double>> xy;
  for (int i = 0; i < n; ++i) xy.emplace_back(u(rng), u(rng));
  return CostMatrix::Euclidean(xy, false);
}

// Every order of the free places, the slow way.
double BruteForce(const CostMatrix& m, const TspProblem& p) {
  const int n = static_cast<int>(m.size());
  std::vector<int> free;
  for (int i = 0; i < n; ++i) {
    if (i != p.end && i != (p.start < 0 ? 0 : p.start)) free.push_back(i);
  }
  double best = 1e300;
  do {
    std::vector<int> order = {p.start < 0 ? 0 : p.start};
    order.insert(order.end(), free.begin(), free.end());
    if (p.end >= 0) order.push_back(p.end);
    best = std::min(best, TourCost(m, order, p.start < 0));
  } while (std::next_permutation(free.begin(), free.end()));
  return best;
}

void ExpectValid(const TspResult& r, const CostMatrix& m, const TspProblem& p) {
  std::vector<int> sorted = r.order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> all(m.size());
  std::iota(all.begin(), all.end(), 0);
  EXPECT_EQ(sorted, all);
  EXPECT_EQ(r.order.front(), p.start >= 0 ? p.start : 0);
  if (p.end >= 0) {
    EXPECT_EQ(r.order.back(), p.end);
  }
  EXPECT_NEAR(r.cost, TourCost(m, r.order, p.start < 0), 1e-9);
}

const std::vector<TspProblem> kKinds = {{-1, -1}, {2, -1}, {2, 5}};

TEST(Tsp, HeldKarpEqualsBruteForce) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const CostMatrix m = RandomPlaces(8, seed);
    for (const TspProblem& p : kKinds) {
      const auto r = SolveTsp(m, p);
      ASSERT_TRUE(r.ok()) << r.error();
      EXPECT_TRUE(r->exact);
      ExpectValid(*r, m, p);
      EXPECT_NEAR(r->cost, BruteForce(m, p), 1e-9) << "seed " << seed << " start " << p.start << " end " << p.end;
    }
  }
}

TEST(Tsp, LocalSearchFindsTheOptimumOfSmallInstances) {
  TspOptions o;
  o.exact_max_nodes = 0;  // force the local search
  o.budget_ms = 0;
  o.max_kicks = 300;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const CostMatrix m = RandomPlaces(10, 10 + seed);
    for (const TspProblem& p : kKinds) {
      const auto r = SolveTsp(m, p, o);
      ASSERT_TRUE(r.ok()) << r.error();
      EXPECT_FALSE(r->exact);
      EXPECT_EQ(r->kicks, 300u);
      ExpectValid(*r, m, p);
      EXPECT_NEAR(r->cost, BruteForce(m, p), 1e-6) << "seed " << seed << " start " << p.start << " end " << p.end;
    }
  }
}

TEST(Tsp, SameSeedSameTourAndKicksHelp) {
  const CostMatrix m = RandomPlaces(200, 7);
  TspOptions o;
  o.budget_ms = 0;
  o.max_kicks = 400;
  const auto a = SolveTsp(m, {}, o), b = SolveTsp(m, {}, o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->order, b->order);
  ExpectValid(*a, m, {});
  o.max_kicks = 0;  // local search only
  const auto plain = SolveTsp(m, {}, o);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->kicks, 0u);
  EXPECT_LT(a->cost, plain->cost);
  // Paths of a large instance keep their ends.
  for (const TspProblem& p : {TspProblem{17, -1}, TspProblem{17, 140}}) {
    const auto r = SolveTsp(m, p, o);
    ASSERT_TRUE(r.ok());
    ExpectValid(*r, m, p);
  }
}

TEST(Tsp, TrivialAndBadProblems) {
  const CostMatrix one = RandomPlaces(1, 1);
  EXPECT_EQ(SolveTsp(one)->order, std::vector<int>{0});
  EXPECT_EQ(SolveTsp(one, {0, -1})->order, std::vector<int>{0});
  const CostMatrix m = RandomPlaces(5, 1);
  EXPECT_EQ(SolveTsp(CostMatrix{}).error(), "no places to visit");
  EXPECT_EQ(SolveTsp(m, {7, -1}).error(), "start 7 is not a place (0..4)");
  EXPECT_EQ(SolveTsp(m, {1, 9}).error(), "end 9 is not a place (0..4)");
  EXPECT_EQ(SolveTsp(m, {-1, 2}).error(), "an end needs a start");
  EXPECT_EQ(SolveTsp(m, {2, 2}).error(), "start and end are the same place (ask for a closed tour)");
  TspOptions o;
  o.neighbours = 0;
  EXPECT_EQ(SolveTsp(m, {}, o).error(), "neighbours must be at least 1");
}

TEST(CostMatrix, RefusesWhatIsNotASymmetricCostMatrix) {
  EXPECT_TRUE(CostMatrix::FromRows({{0, 1}, {1, 0}}).ok());
  EXPECT_EQ(CostMatrix::FromRows({{0, 1}, {1}}).error(), "cost row 1 has 1 entries, expected 2");
  EXPECT_EQ(CostMatrix::FromRows({{0, -1}, {-1, 0}}).error(), "cost[0][1] is negative");
  EXPECT_EQ(CostMatrix::FromRows({{0, std::nan("")}, {1, 0}}).error(), "cost[0][1] is not finite");
  EXPECT_EQ(CostMatrix::FromRows({{0, 1}, {2, 0}}).error(), "cost[0][1] differs from cost[1][0] (the matrix must be symmetric)");
  EXPECT_EQ(CostMatrix::FromRows({{1, 1}, {1, 0}}).error(), "cost[0][0] is not 0");
  EXPECT_EQ(CostMatrix::FromFlat(2, {0, 1, 1}).error(), "cost matrix has 3 entries, expected 2 x 2");
}

}  // namespace
}  // namespace cairn::tsp
