#include "cairn/tsp/tsplib.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "cairn/tsp/solver.hpp"
#include "support/repo_data.hpp"

namespace cairn::tsp {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  const auto path = (std::filesystem::temp_directory_path() / ("cairn_tsplib_" + std::to_string(::getpid()) + "_" + name)).string();
  std::ofstream(path) << text;
  return path;
}

TEST(Tsplib, ReadsCoordinatesAndExplicitMatrices) {
  const auto euc = Write("euc.tsp", "NAME : tiny\nTYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n3 3 4.4\n2 1.6 0\nEOF\n");
  const auto p = ReadTsplib(euc);
  ASSERT_TRUE(p.ok()) << p.error();
  EXPECT_EQ(p->name, "tiny");
  EXPECT_EQ(p->costs(0, 1), 2.0);  // nint(1.6)
  EXPECT_EQ(p->costs(0, 2), 5.0);  // nint(5.44)
  EXPECT_NEAR(ReadTsplib(euc, true)->costs(0, 2), std::hypot(3, 4.4), 1e-12);
  const auto upper = Write("upper.tsp", "NAME : u\nTYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : UPPER_ROW\nEDGE_WEIGHT_SECTION\n4 5\n6\nEOF\n");
  const auto u = ReadTsplib(upper);
  ASSERT_TRUE(u.ok()) << u.error();
  EXPECT_EQ(u->costs(2, 1), 6.0);
  EXPECT_EQ(u->costs(0, 2), 5.0);
  std::filesystem::remove(euc);
  std::filesystem::remove(upper);
}

TEST(Tsplib, BadFilesNameTheProblem) {
  EXPECT_EQ(ReadTsplib("/nonexistent.tsp").error(), "/nonexistent.tsp: cannot open the TSPLIB file");
  const auto geo = Write("geo.tsp", "TYPE : TSP\nDIMENSION : 2\nEDGE_WEIGHT_TYPE : GEO\nNODE_COORD_SECTION\n1 0 0\n2 1 1\n");
  EXPECT_NE(ReadTsplib(geo).error().find("EDGE_WEIGHT_TYPE 'GEO' is not supported"), std::string::npos);
  const auto atsp = Write("atsp.tsp", "TYPE : ATSP\nDIMENSION : 2\n");
  EXPECT_EQ(ReadTsplib(atsp).error(), atsp + ":1: TYPE ATSP is not TSP (symmetric problems only)");
  const auto dup = Write("dup.tsp", "DIMENSION : 2\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n1 1 1\n");
  EXPECT_EQ(ReadTsplib(dup).error(), dup + ":5: node 1 appears twice");
  const auto huge = Write("huge.tsp", "DIMENSION : 1e9\n");
  EXPECT_NE(ReadTsplib(huge).error().find("is over 100000"), std::string::npos);
  const auto tour = Write("t.tour", "TOUR_SECTION\n1\n3\nx\n");
  EXPECT_EQ(ReadTour(tour).error(), tour + ": tour entry 'x' is not an integer");
  for (const auto& f : {geo, atsp, dup, huge, tour}) std::filesystem::remove(f);
}

// TSPLIB's optimal tours have the documented lengths under our distance rule; the solver reaches
// them or comes close with a fixed number of kicks (deterministic; the time goal is a benchmark).
TEST(Tsplib, OptimaOfTheBenchmarkInstances) {
  CAIRN_REQUIRE_DATA(dir, "planning/tsplib");
  const std::vector<std::pair<std::string, double>> optima = {{"eil51", 426}, {"berlin52", 7542}, {"kroA100", 21282}, {"ch150", 6528}};
  for (const auto& [name, optimum] : optima) {
    const auto p = ReadTsplib(dir + "/" + name + ".tsp");
    ASSERT_TRUE(p.ok()) << p.error();
    const auto t = ReadTour(dir + "/" + name + ".opt.tour");
    ASSERT_TRUE(t.ok()) << t.error();
    EXPECT_EQ(TourCost(p->costs, *t, true), optimum) << name;
    TspOptions o;
    o.budget_ms = 0;
    o.max_kicks = 3000;
    const auto r = SolveTsp(p->costs, {}, o);
    ASSERT_TRUE(r.ok());
    EXPECT_LE(r->cost, optimum * 1.006) << name;
  }
}

}  // namespace
}  // namespace cairn::tsp
