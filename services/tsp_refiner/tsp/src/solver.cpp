#include "cairn/tsp/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <numeric>
#include <random>

namespace cairn::tsp {
namespace {

using Steady = std::chrono::steady_clock;
constexpr double kEps = 1e-9;

// The places plus, for a path, one extra place D: c(D, start) = c(D, end) = 0 and c(D, x) = big
// otherwise. Every tour then holds D between the path's ends (a free end costs one `big`, the
// same for every tour), so the tour's best is the path's best.
class Graph {
 public:
  Graph(const CostMatrix& m, const TspProblem& p) : m_(m), start_(p.start), end_(p.end) {
    n_ = static_cast<int>(m.size());
    if (start_ >= 0) {
      dummy_ = n_++;
      double max_cost = 0;
      for (double v : m.flat()) max_cost = std::max(max_cost, v);
      big_ = 2.0 * max_cost * static_cast<double>(n_) + 1.0;
    }
  }
  int size() const { return n_; }
  int dummy() const { return dummy_; }
  double operator()(int i, int j) const {
    if (i == dummy_ || j == dummy_) {
      const int o = i == dummy_ ? j : i;
      return (o == dummy_ || o == start_ || o == end_) ? 0.0 : big_;
    }
    return m_(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
  }

 private:
  const CostMatrix& m_;
  int n_ = 0, dummy_ = -1, start_ = -1, end_ = -1;
  double big_ = 0;
};

double Closed(const Graph& g, const std::vector<int>& t) {
  double c = 0;
  for (std::size_t i = 0; i < t.size(); ++i) c += g(t[i], t[(i + 1) % t.size()]);
  return c;
}

// Held-Karp over all n nodes, a closed tour through node 0.
std::vector<int> HeldKarp(const Graph& g) {
  const int n = g.size();
  if (n <= 3) {
    std::vector<int> t(static_cast<std::size_t>(n));
    std::iota(t.begin(), t.end(), 0);
    return t;
  }
  const int m = n - 1;  // nodes 1..n-1 as bits 0..m-1
  const std::size_t states = std::size_t{1} << m;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dp(states * m, inf);
  std::vector<signed char> parent(states * m, -1);
  for (int j = 0; j < m; ++j) dp[(std::size_t{1} << j) * m + j] = g(0, j + 1);
  for (std::size_t mask = 1; mask < states; ++mask) {
    for (int j = 0; j < m; ++j) {
      const double here = dp[mask * m + j];
      if (!(mask >> j & 1) || here == inf) continue;
      for (int k = 0; k < m; ++k) {
        if (mask >> k & 1) continue;
        const std::size_t next = mask | (std::size_t{1} << k);
        const double v = here + g(j + 1, k + 1);
        if (v < dp[next * m + k]) {
          dp[next * m + k] = v;
          parent[next * m + k] = static_cast<signed char>(j);
        }
      }
    }
  }
  const std::size_t full = states - 1;
  int last = 0;
  double best = inf;
  for (int j = 0; j < m; ++j) {
    const double v = dp[full * m + j] + g(j + 1, 0);
    if (v < best) best = v, last = j;
  }
  std::vector<int> t;
  std::size_t mask = full;
  for (int j = last; j >= 0;) {
    t.push_back(j + 1);
    const int p = parent[mask * m + j];
    mask &= ~(std::size_t{1} << j);
    j = p;
  }
  t.push_back(0);
  std::reverse(t.begin(), t.end());
  return t;
}

// 2-opt + Or-opt local search with neighbour lists and don't-look bits, then ILS.
class LocalSearch {
 public:
  LocalSearch(const Graph& g, int k) : n_(g.size()), pos_(static_cast<std::size_t>(n_)), queued_(static_cast<std::size_t>(n_), 0) {
    cost_.resize(static_cast<std::size_t>(n_) * n_);
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j < n_; ++j) cost_[static_cast<std::size_t>(i) * n_ + j] = g(i, j);
    }
    neighbours_.resize(static_cast<std::size_t>(n_));
    std::vector<int> all(static_cast<std::size_t>(n_));
    std::iota(all.begin(), all.end(), 0);
    const int kk = std::min(k, n_ - 1);
    for (int a = 0; a < n_; ++a) {
      std::vector<int> others;
      for (int b : all) {
        if (b != a) others.push_back(b);
      }
      std::partial_sort(others.begin(), others.begin() + kk, others.end(), [&](int x, int y) {
        const double cx = g(a, x), cy = g(a, y);
        return cx != cy ? cx < cy : x < y;
      });
      others.resize(static_cast<std::size_t>(kk));
      neighbours_[static_cast<std::size_t>(a)] = std::move(others);
    }
  }

  void SetTour(const std::vector<int>& t) { Adopt(t); }
  const std::vector<int>& tour() const { return tour_; }

  void Push(int a) {
    if (!queued_[static_cast<std::size_t>(a)]) {
      queued_[static_cast<std::size_t>(a)] = 1;
      queue_.push_back(a);
    }
  }
  void PushAll() {
    for (int a : tour_) Push(a);
  }

  /// Runs until no queued place improves; returns the change of the tour's cost (<= 0).
  double Run() {
    double total = 0;
    while (!queue_.empty()) {
      const int a = queue_.front();
      queue_.pop_front();
      queued_[static_cast<std::size_t>(a)] = 0;
      double d = 0;
      if (TwoOpt(a, d) || OrOpt(a, d)) {
        total += d;
        Push(a);
      }
    }
    return total;
  }

  /// A double bridge on three consecutive segments of up to max_len places after a random
  /// position: A B C D -> A C B D. Returns its cost change; queues the places it touched.
  double Kick(std::mt19937_64& rng, int max_len) {
    const int len_cap = std::max(1, std::min(max_len, (n_ - 2) / 2));
    std::uniform_int_distribution<int> at(0, n_ - 1), len(1, len_cap);
    const int i = at(rng), l1 = len(rng), l2 = len(rng);
    // Rotate so that position i is the last of A: B = (i, i + l1], C = (i + l1, i + l1 + l2].
    std::vector<int>& t = scratch_;
    t.resize(static_cast<std::size_t>(n_));
    std::rotate_copy(tour_.begin(), tour_.begin() + Next(i), tour_.end(), t.begin());
    // t = B C D... A ; new = C B D... A
    const int a_last = tour_[static_cast<std::size_t>(i)];
    const int b0 = t[0], b1 = t[static_cast<std::size_t>(l1 - 1)], c0 = t[static_cast<std::size_t>(l1)],
              c1 = t[static_cast<std::size_t>(l1 + l2 - 1)], d0 = t[static_cast<std::size_t>((l1 + l2) % n_)];
    const double before = g_(a_last, b0) + g_(b1, c0) + g_(c1, d0);
    const double after = g_(a_last, c0) + g_(c1, b0) + g_(b1, d0);
    std::rotate(t.begin(), t.begin() + l1, t.begin() + l1 + l2);
    Adopt(t);
    for (int v : {a_last, b0, b1, c0, c1, d0}) Push(v);
    return after - before;
  }

 private:
  double g_(int i, int j) const { return cost_[static_cast<std::size_t>(i) * n_ + j]; }
  // Positions wrap with a compare, not a division: these run in the innermost loops.
  int Next(int i) const { return i + 1 == n_ ? 0 : i + 1; }
  int Prev(int i) const { return i == 0 ? n_ - 1 : i - 1; }
  int Succ(int a) const { return tour_[static_cast<std::size_t>(Next(pos_[static_cast<std::size_t>(a)]))]; }
  int Pred(int a) const { return tour_[static_cast<std::size_t>(Prev(pos_[static_cast<std::size_t>(a)]))]; }

  // Reverses the tour between positions i and j (inclusive, going forward); the shorter side.
  void Reverse(int i, int j) {
    int len = (j - i + n_) % n_ + 1;
    if (2 * len > n_) {  // the complement gives the same cyclic tour
      const int ni = (j + 1) % n_, nj = (i + n_ - 1) % n_;
      i = ni;
      j = nj;
      len = n_ - len;
    }
    for (int k = 0, pi = i, pj = j; k < len / 2; ++k, pi = Next(pi), pj = Prev(pj)) {
      std::swap(tour_[static_cast<std::size_t>(pi)], tour_[static_cast<std::size_t>(pj)]);
      pos_[static_cast<std::size_t>(tour_[static_cast<std::size_t>(pi)])] = pi;
      pos_[static_cast<std::size_t>(tour_[static_cast<std::size_t>(pj)])] = pj;
    }
  }

  bool TwoOpt(int a, double& gain) {
    for (int dir = 0; dir < 2; ++dir) {
      const int b = dir == 0 ? Succ(a) : Pred(a);
      const double ab = g_(a, b);
      for (int c : neighbours_[static_cast<std::size_t>(a)]) {
        const double ac = g_(a, c);
        if (ac >= ab - kEps) break;
        const int d = dir == 0 ? Succ(c) : Pred(c);
        if (c == b || d == a) continue;
        const double delta = ac + g_(b, d) - ab - g_(c, d);
        if (delta < -kEps) {
          // succ: a b ... c d -> a c ... b d; pred: d c ... b a -> d b ... c a
          if (dir == 0) {
            Reverse(pos_[static_cast<std::size_t>(b)], pos_[static_cast<std::size_t>(c)]);
          } else {
            Reverse(pos_[static_cast<std::size_t>(c)], pos_[static_cast<std::size_t>(b)]);
          }
          for (int v : {a, b, c, d}) Push(v);
          gain = delta;
          return true;
        }
      }
    }
    return false;
  }

  // Moves a segment of 1-3 places that starts or ends at `a` between two neighbouring places,
  // either orientation.
  bool OrOpt(int a, double& gain) {
    for (int len = 1; len <= 3 && len + 2 < n_; ++len) {
      for (int side = 0; side < 2; ++side) {
        // The segment s0 .. s1 in tour order: starting at a (side 0) or ending at a (side 1).
        int s0 = a, s1 = a;
        for (int k = 1; k < len; ++k) (side == 0 ? s1 : s0) = side == 0 ? Succ(s1) : Pred(s0);
        const int p = Pred(s0), nx = Succ(s1);
        const double removal = g_(p, s0) + g_(s1, nx) - g_(p, nx);
        if (removal <= kEps) continue;
        auto inside = [&](int v) {
          int off = pos_[static_cast<std::size_t>(v)] - pos_[static_cast<std::size_t>(s0)];
          if (off < 0) off += n_;
          return off < len;
        };
        // Successor and predecessor in the tour without the segment.
        auto rs = [&](int v) { return v == p ? nx : Succ(v); };
        auto rp = [&](int v) { return v == nx ? p : Pred(v); };
        for (int end : {s0, s1}) {
          for (int c : neighbours_[static_cast<std::size_t>(end)]) {
            if (g_(end, c) >= removal - kEps) break;  // sorted: no later neighbour gains either
            if (inside(c)) continue;
            for (int e = 0; e < 2; ++e) {
              const int x = e == 0 ? c : rp(c), y = e == 0 ? rs(c) : c;  // insert between x and y
              if (inside(x) || inside(y)) continue;
              const double base = g_(x, y);
              const double fwd = g_(x, s0) + g_(s1, y) - base, rev = g_(x, s1) + g_(s0, y) - base;
              const bool reversed = rev < fwd;
              const double delta = std::min(fwd, rev) - removal;
              if (delta < -kEps) {
                Move(s0, s1, len, x, reversed);
                for (int v : {p, nx, s0, s1, x, y}) Push(v);
                gain = delta;
                return true;
              }
            }
          }
        }
      }
    }
    return false;
  }

  // Reverses `len` places from position i on, in place (no complement).
  void ReverseRun(int i, int len) {
    int j = i;
    for (int k = 1; k < len; ++k) j = Next(j);
    for (int k = 0; k < len / 2; ++k, i = Next(i), j = Prev(j)) {
      std::swap(tour_[static_cast<std::size_t>(i)], tour_[static_cast<std::size_t>(j)]);
      pos_[static_cast<std::size_t>(tour_[static_cast<std::size_t>(i)])] = i;
      pos_[static_cast<std::size_t>(tour_[static_cast<std::size_t>(j)])] = j;
    }
  }

  // Moves segment s0..s1 (len places) between x and the place after it (reversed: s1..s0 there)
  // by three reversals over the segment and the shorter run of places between it and x:
  // [S][M] -> [M][S] (x at M's end) or [M][S] -> [S][M] (x just before M).
  void Move(int s0, int s1, int len, int x, bool reversed) {
    const int p = Pred(s0);
    if (x == p) {
      if (reversed) ReverseRun(pos_[static_cast<std::size_t>(s0)], len);
      return;
    }
    const int y = Succ(x);  // x is outside the segment and is not p: y is outside too
    const int ps0 = pos_[static_cast<std::size_t>(s0)];
    int forward = pos_[static_cast<std::size_t>(x)] - pos_[static_cast<std::size_t>(s1)];
    if (forward < 0) forward += n_;
    const int backward = n_ - len - forward;
    if (forward <= backward) {
      const int pm = pos_[static_cast<std::size_t>(Succ(s1))];
      if (!reversed) ReverseRun(ps0, len);
      ReverseRun(pm, forward);
      ReverseRun(ps0, len + forward);
    } else {
      const int py = pos_[static_cast<std::size_t>(y)];
      ReverseRun(py, backward);
      if (!reversed) ReverseRun(ps0, len);
      ReverseRun(py, backward + len);
    }
  }

  void Adopt(const std::vector<int>& t) {
    tour_.assign(t.begin(), t.end());
    for (int i = 0; i < n_; ++i) pos_[static_cast<std::size_t>(tour_[static_cast<std::size_t>(i)])] = i;
  }

  int n_;
  std::vector<double> cost_;  ///< the graph's costs, dense (the dummy's too)
  std::vector<int> tour_, pos_, scratch_, segment_;
  std::vector<std::vector<int>> neighbours_;
  std::deque<int> queue_;
  std::vector<char> queued_;
};

// Greedy nearest neighbour from `first` over every place but `skip`, `last` (if any) held back
// for the end.
std::vector<int> NearestNeighbour(const Graph& g, int first, int last, int skip) {
  const int n = g.size();
  std::vector<char> used(static_cast<std::size_t>(n), 0);
  std::vector<int> t = {first};
  used[static_cast<std::size_t>(first)] = 1;
  if (last >= 0) used[static_cast<std::size_t>(last)] = 1;
  if (skip >= 0) used[static_cast<std::size_t>(skip)] = 1;
  const int want = n - (last >= 0 ? 1 : 0) - (skip >= 0 ? 1 : 0);
  while (static_cast<int>(t.size()) < want) {
    int best = -1;
    double bc = std::numeric_limits<double>::infinity();
    for (int v = 0; v < n; ++v) {
      if (!used[static_cast<std::size_t>(v)] && g(t.back(), v) < bc) bc = g(t.back(), v), best = v;
    }
    used[static_cast<std::size_t>(best)] = 1;
    t.push_back(best);
  }
  if (last >= 0) t.push_back(last);
  return t;
}

}  // namespace

double TourCost(const CostMatrix& m, const std::vector<int>& order, bool closed) {
  double c = 0;
  for (std::size_t i = 0; i + 1 < order.size(); ++i) c += m(static_cast<std::size_t>(order[i]), static_cast<std::size_t>(order[i + 1]));
  if (closed && order.size() > 1) c += m(static_cast<std::size_t>(order.back()), static_cast<std::size_t>(order.front()));
  return c;
}

Result<TspResult> SolveTsp(const CostMatrix& m, const TspProblem& p, const TspOptions& o) {
  const auto t0 = Steady::now();
  const int n = static_cast<int>(m.size());
  if (n == 0) return Error{"no places to visit"};
  if (p.start < -1 || p.start >= n) return Error{"start " + std::to_string(p.start) + " is not a place (0.." + std::to_string(n - 1) + ")"};
  if (p.end < -1 || p.end >= n) return Error{"end " + std::to_string(p.end) + " is not a place (0.." + std::to_string(n - 1) + ")"};
  if (p.end >= 0 && p.start < 0) return Error{"an end needs a start"};
  if (p.end >= 0 && p.end == p.start && n > 1) return Error{"start and end are the same place (ask for a closed tour)"};
  if (o.neighbours < 1) return Error{"neighbours must be at least 1"};
  if (!(o.budget_ms >= 0 && o.budget_ms <= 3.6e6)) return Error{"budget_ms must be in [0, 3.6e6]"};

  const Graph g(m, p);
  TspResult r;
  std::vector<int> tour;
  if (n <= std::max(3, o.exact_max_nodes) && g.size() <= 20) {
    tour = HeldKarp(g);
    r.exact = true;
  } else {
    LocalSearch ls(g, o.neighbours);
    // A closed tour from place 0; a path as D, start, ..., end.
    std::vector<int> t;
    if (g.dummy() < 0) {
      t = NearestNeighbour(g, 0, -1, -1);
    } else {
      t = {g.dummy()};
      const std::vector<int> path = NearestNeighbour(g, p.start, p.end, g.dummy());
      t.insert(t.end(), path.begin(), path.end());
    }
    ls.SetTour(t);
    ls.PushAll();
    double cost = Closed(g, t) + ls.Run();
    std::vector<int> best = ls.tour();
    double best_cost = cost;
    std::mt19937_64 rng(o.seed);
    const bool timed = o.budget_ms > 0;
    const auto deadline = t0 + std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double, std::milli>(o.budget_ms));
    std::vector<int> saved;
    while ((o.max_kicks == 0 || r.kicks < o.max_kicks) && (timed || o.max_kicks > 0)) {
      if (timed && Steady::now() >= deadline) break;
      ++r.kicks;
      saved = ls.tour();
      const double trial = cost + ls.Kick(rng, 50) + ls.Run();  // segments up to 50: ch150 0.46 -> 0.28 % mean gap at 5 ms
      if (trial <= cost + kEps) {
        cost = trial;
        if (cost < best_cost - kEps) {
          best_cost = cost;
          best = ls.tour();
        }
      } else {
        ls.SetTour(saved);
      }
    }
    tour = best;
  }

  // Back to the caller's places: closed tours from place 0; paths from the start, the dummy cut.
  if (g.dummy() < 0) {
    std::rotate(tour.begin(), std::find(tour.begin(), tour.end(), 0), tour.end());
    r.order = tour;
  } else {
    std::rotate(tour.begin(), std::find(tour.begin(), tour.end(), g.dummy()), tour.end());
    tour.erase(tour.begin());
    if (tour.front() != p.start) std::reverse(tour.begin(), tour.end());
    r.order = tour;
  }
  r.cost = TourCost(m, r.order, p.start < 0);
  r.milliseconds = std::chrono::duration<double, std::milli>(Steady::now() - t0).count();
  return r;
}

}  // namespace cairn::tsp
