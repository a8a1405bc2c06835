#include "cairn/mdvrp/mdvrp.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <tuple>

namespace cairn::mdvrp {
namespace {

using Steady = std::chrono::steady_clock;
constexpr int kEnd = -1;  ///< the end of an open route: leaving it costs nothing
constexpr double kEps = 1e-9;
const double kInf = std::numeric_limits<double>::infinity();

// The routes of every vehicle with per-position prefix sums, loads, lengths and the three
// longest routes (for L_max of a move in O(1)).
class State {
 public:
  explicit State(const Problem& p) : p_(p), V_(static_cast<int>(p.vehicles.size())) {
    const std::size_t n = p.costs.size();
    demand_.assign(n, 0.0);
    service_.assign(n, 0.0);
    for (std::size_t i = 0; i < p.tasks.size(); ++i) {
      if (!p.demand.empty()) demand_[static_cast<std::size_t>(p.tasks[i])] = p.demand[i];
      if (!p.service.empty()) service_[static_cast<std::size_t>(p.tasks[i])] = p.service[i];
    }
    routes_.assign(static_cast<std::size_t>(V_), {});
    prefix_.assign(static_cast<std::size_t>(V_), {});
    len_.assign(static_cast<std::size_t>(V_), 0.0);
    load_.assign(static_cast<std::size_t>(V_), 0.0);
    vehicle_of_.assign(n, -1);
    pos_of_.assign(n, -1);
    UpdateTop();
  }

  double C(int a, int b) const {
    if (a == kEnd || b == kEnd) return 0.0;
    return p_.costs(static_cast<std::size_t>(a), static_cast<std::size_t>(b));
  }
  int Depot(int k) const { return p_.vehicles[static_cast<std::size_t>(k)].depot; }
  int End(int k) const { return p_.closed ? Depot(k) : kEnd; }
  int Size(int k) const { return static_cast<int>(routes_[static_cast<std::size_t>(k)].size()); }
  /// The node at position i of route k: -1 is the depot, Size(k) the end.
  int At(int k, int i) const {
    if (i < 0) return Depot(k);
    if (i >= Size(k)) return End(k);
    return routes_[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)];
  }
  int VehicleOf(int node) const { return vehicle_of_[static_cast<std::size_t>(node)]; }
  int PosOf(int node) const { return pos_of_[static_cast<std::size_t>(node)]; }
  double Demand(int node) const { return demand_[static_cast<std::size_t>(node)]; }
  double Service(int node) const { return service_[static_cast<std::size_t>(node)]; }
  double Len(int k) const { return len_[static_cast<std::size_t>(k)]; }
  double Load(int k) const { return load_[static_cast<std::size_t>(k)]; }
  double Capacity(int k) const { return p_.vehicles[static_cast<std::size_t>(k)].capacity; }
  double MaxLength(int k) const { return p_.vehicles[static_cast<std::size_t>(k)].max_length; }
  int vehicles() const { return V_; }
  const std::vector<int>& Route(int k) const { return routes_[static_cast<std::size_t>(k)]; }
  /// Cost to reach position i including service up to and with i; Reach(k, -1) = 0.
  double Reach(int k, int i) const { return i < 0 ? 0.0 : prefix_[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)].cost; }
  double LoadTo(int k, int i) const { return i < 0 ? 0.0 : prefix_[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)].load; }

  double Sum() const { return sum_; }
  double Max() const { return top_[0].first; }
  /// The longest route other than a and b.
  double MaxExcept(int a, int b) const {
    for (const auto& [v, k] : top_) {
      if (k != a && k != b) return v;
    }
    return 0.0;
  }
  double Objective() const { return p_.sum_weight * sum_ + p_.max_weight * Max(); }
  /// The objective's change when routes a and b (b may be -1) get new lengths.
  double Delta(int a, double len_a, int b, double len_b) const {
    double d_sum = len_a - Len(a), m = std::max(MaxExcept(a, b), len_a);
    if (b >= 0) {
      d_sum += len_b - Len(b);
      m = std::max(m, len_b);
    }
    return p_.sum_weight * d_sum + p_.max_weight * (m - Max());
  }
  bool Fits(int k, double len, double load) const { return len <= MaxLength(k) + kEps && load <= Capacity(k) + kEps; }

  void SetRoute(int k, std::vector<int> r) {
    for (int v : routes_[static_cast<std::size_t>(k)]) {  // those not already moved to another route
      if (vehicle_of_[static_cast<std::size_t>(v)] == k) vehicle_of_[static_cast<std::size_t>(v)] = -1;
    }
    routes_[static_cast<std::size_t>(k)] = std::move(r);
    Refresh(k);
    UpdateTop();
  }
  void Insert(int k, int pos, int node) {  // before position pos
    auto& r = routes_[static_cast<std::size_t>(k)];
    r.insert(r.begin() + pos, node);
    Refresh(k);
    UpdateTop();
  }
  void Remove(int node) {
    const int k = VehicleOf(node);
    auto& r = routes_[static_cast<std::size_t>(k)];
    r.erase(r.begin() + PosOf(node));
    vehicle_of_[static_cast<std::size_t>(node)] = -1;
    Refresh(k);
    UpdateTop();
  }

  /// L_k of a candidate route of vehicle k.
  double LengthOf(int k, const std::vector<int>& r) const {
    if (r.empty()) return 0.0;
    double c = C(Depot(k), r.front()) + C(r.back(), End(k));
    for (std::size_t i = 0; i < r.size(); ++i) {
      c += Service(r[i]);
      if (i + 1 < r.size()) c += C(r[i], r[i + 1]);
    }
    return c;
  }

 private:
  struct Prefix {
    double cost, load;
  };
  void Refresh(int k) {
    const auto& r = routes_[static_cast<std::size_t>(k)];
    auto& pre = prefix_[static_cast<std::size_t>(k)];
    pre.resize(r.size());
    double c = 0, l = 0;
    int prev = Depot(k);
    for (std::size_t i = 0; i < r.size(); ++i) {
      c += C(prev, r[i]) + Service(r[i]);
      l += Demand(r[i]);
      pre[i] = {c, l};
      vehicle_of_[static_cast<std::size_t>(r[i])] = k;
      pos_of_[static_cast<std::size_t>(r[i])] = static_cast<int>(i);
      prev = r[i];
    }
    sum_ -= len_[static_cast<std::size_t>(k)];
    len_[static_cast<std::size_t>(k)] = r.empty() ? 0.0 : c + C(prev, End(k));
    load_[static_cast<std::size_t>(k)] = l;
    sum_ += len_[static_cast<std::size_t>(k)];
  }
  void UpdateTop() {
    top_.fill({0.0, -1});
    for (int k = 0; k < V_; ++k) {
      const std::pair<double, int> e{len_[static_cast<std::size_t>(k)], k};
      if (e.first > top_[0].first || top_[0].second < 0) {
        top_[2] = top_[1], top_[1] = top_[0], top_[0] = e;
      } else if (e.first > top_[1].first || top_[1].second < 0) {
        top_[2] = top_[1], top_[1] = e;
      } else if (e.first > top_[2].first || top_[2].second < 0) {
        top_[2] = e;
      }
    }
  }

  const Problem& p_;
  int V_;
  std::vector<double> demand_, service_;
  std::vector<std::vector<int>> routes_;
  std::vector<std::vector<Prefix>> prefix_;
  std::vector<double> len_, load_;
  std::vector<int> vehicle_of_, pos_of_;
  double sum_ = 0;
  std::array<std::pair<double, int>, 3> top_{};
};

// Cheapest feasible insertion of `node` into route k: (raw length change, position), or
// (inf, -1).
std::pair<double, int> BestInsertion(const State& s, int k, int node) {
  if (s.Load(k) + s.Demand(node) > s.Capacity(k) + kEps) return {kInf, -1};
  double best = kInf;
  int at = -1;
  const int m = s.Size(k);
  for (int i = 0; i <= m; ++i) {
    const int a = s.At(k, i - 1), b = s.At(k, i);
    double d = s.C(a, node) + s.C(node, b) - (m == 0 ? 0.0 : s.C(a, b)) + s.Service(node);
    if (m == 0) d = s.C(a, node) + s.C(node, s.End(k)) + s.Service(node);
    if (d < best && s.Len(k) + d <= s.MaxLength(k) + kEps) best = d, at = i;
  }
  return {best, at};
}

// Regret-2 insertion of `pending` (cached per vehicle; only the changed route is re-evaluated).
// Returns the tasks that fit nowhere.
// `noise` (with rng) perturbs each vehicle's insertion cost by up to that fraction, so that
// recreating the same ruin twice need not give the same routes.
std::vector<int> RegretInsert(State& s, std::vector<int> pending, double detour_weight, double noise = 0,
                              std::mt19937_64* rng = nullptr) {
  const int V = s.vehicles();
  std::uniform_real_distribution<double> jitter(1 - noise, 1 + noise);
  std::vector<std::vector<double>> factor(pending.size(), std::vector<double>(static_cast<std::size_t>(V), 1.0));
  if (rng && noise > 0) {
    for (auto& f : factor) {
      for (double& v : f) v = jitter(*rng);
    }
  }
  std::vector<std::vector<std::pair<double, int>>> cache(pending.size(), std::vector<std::pair<double, int>>(static_cast<std::size_t>(V)));
  for (std::size_t u = 0; u < pending.size(); ++u) {
    for (int k = 0; k < V; ++k) cache[u][static_cast<std::size_t>(k)] = BestInsertion(s, k, pending[u]);
  }
  std::vector<int> failed;
  while (!pending.empty()) {
    std::size_t pick = 0;
    int pick_k = -1, pick_pos = -1;
    double pick_regret = -kInf, pick_cost = kInf;
    for (std::size_t u = 0; u < pending.size(); ++u) {
      double best = kInf, second = kInf;
      int bk = -1;
      for (int k = 0; k < V; ++k) {
        const auto [raw, pos] = cache[u][static_cast<std::size_t>(k)];
        if (pos < 0) continue;
        // The objective's change, plus a weight on the detour itself: with a min-max objective an
        // insertion below the longest route would otherwise look free however far it strays.
        const double d = (s.Delta(k, s.Len(k) + raw, -1, 0) + detour_weight * raw) * factor[u][static_cast<std::size_t>(k)];
        if (d < best) {
          second = best, best = d, bk = k;
        } else if (d < second) {
          second = d;
        }
      }
      if (bk < 0) continue;
      const double regret = (second == kInf ? 1e18 : second - best);
      if (regret > pick_regret + kEps || (std::abs(regret - pick_regret) <= kEps && best < pick_cost)) {
        pick = u, pick_k = bk, pick_pos = cache[u][static_cast<std::size_t>(bk)].second, pick_regret = regret, pick_cost = best;
      }
    }
    if (pick_k < 0) {  // nothing fits anywhere any more
      failed.insert(failed.end(), pending.begin(), pending.end());
      break;
    }
    const int inserted = pending[pick];
    s.Insert(pick_k, pick_pos, inserted);
    pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(pick));
    cache.erase(cache.begin() + static_cast<std::ptrdiff_t>(pick));
    factor.erase(factor.begin() + static_cast<std::ptrdiff_t>(pick));
    // Only route pick_k changed: its edge (a, b) became (a, inserted) and (inserted, b). A cached
    // best elsewhere on the route stays the best of the old edges (shifted by one position) and
    // only the two new edges need a look, unless it was the split edge or a limit now binds.
    const int a = s.At(pick_k, pick_pos - 1), b = s.At(pick_k, pick_pos + 1);
    for (std::size_t u = 0; u < pending.size(); ++u) {
      auto& [raw, pos] = cache[u][static_cast<std::size_t>(pick_k)];
      const int node = pending[u];
      if (pos < 0 || pos == pick_pos || s.Size(pick_k) == 1 || s.Load(pick_k) + s.Demand(node) > s.Capacity(pick_k) + kEps ||
          s.Len(pick_k) + raw > s.MaxLength(pick_k) + kEps) {
        cache[u][static_cast<std::size_t>(pick_k)] = BestInsertion(s, pick_k, node);
        continue;
      }
      if (pos > pick_pos) ++pos;
      for (const auto& [x, y, at] : {std::tuple{a, inserted, pick_pos}, std::tuple{inserted, b, pick_pos + 1}}) {
        const double d = s.C(x, node) + s.C(node, y) - s.C(x, y) + s.Service(node);
        if (d < raw && s.Len(pick_k) + d <= s.MaxLength(pick_k) + kEps) raw = d, pos = at;
      }
    }
  }
  return failed;
}

class LocalSearch {
 public:
  LocalSearch(State& s, const Problem& p, int k) : s_(s) {
    const auto& tasks = p.tasks;
    for (int x : tasks) {
      std::vector<int> others;
      for (int y : tasks) {
        if (y != x) others.push_back(y);
      }
      const std::size_t kk = std::min<std::size_t>(static_cast<std::size_t>(k), others.size());
      std::partial_sort(others.begin(), others.begin() + static_cast<std::ptrdiff_t>(kk), others.end(), [&](int a, int b) {
        const double ca = s.C(x, a), cb = s.C(x, b);
        return ca != cb ? ca < cb : a < b;
      });
      others.resize(kk);
      neighbours_.resize(std::max<std::size_t>(neighbours_.size(), static_cast<std::size_t>(x) + 1));
      neighbours_[static_cast<std::size_t>(x)] = std::move(others);
    }
  }

  const std::vector<int>& Neighbours(int x) const { return neighbours_[static_cast<std::size_t>(x)]; }

  /// First-improvement descent over the given tasks until none improves.
  void Run(std::vector<int> active) {
    std::vector<char> queued(neighbours_.size(), 0);
    for (int x : active) queued[static_cast<std::size_t>(x)] = 1;
    std::size_t head = 0;
    while (head < active.size()) {
      const int x = active[head++];
      queued[static_cast<std::size_t>(x)] = 0;
      if (s_.VehicleOf(x) < 0) continue;
      touched_.clear();
      if (Relocate(x) || OrOpt(x) || Swap(x) || TwoOptStar(x) || TwoOptStarFront(x) || TwoOpt(x) || CrossExchange(x)) {
        touched_.push_back(x);
        for (int v : touched_) {
          if (v >= 0 && static_cast<std::size_t>(v) < queued.size() && !queued[static_cast<std::size_t>(v)] && s_.VehicleOf(v) >= 0) {
            queued[static_cast<std::size_t>(v)] = 1;
            active.push_back(v);
          }
        }
      }
      if (head > 4096 && head * 2 > active.size()) {  // keep the queue small
        active.erase(active.begin(), active.begin() + static_cast<std::ptrdiff_t>(head));
        head = 0;
      }
    }
  }

 private:
  void Touch(int k, int i) {
    for (int j = i - 1; j <= i + 1; ++j) {
      if (j >= 0 && j < s_.Size(k)) touched_.push_back(s_.At(k, j));
    }
  }

  // x moved next to y (before or after it), or to the front of any route.
  bool Relocate(int x) {
    const int r1 = s_.VehicleOf(x), p1 = s_.PosOf(x);
    const int px = s_.At(r1, p1 - 1), nx = s_.At(r1, p1 + 1);
    const double d1 = (s_.Size(r1) == 1 ? -s_.Len(r1) : s_.C(px, nx) - s_.C(px, x) - s_.C(x, nx) - s_.Service(x));
    auto try_at = [&](int r2, int pos) {  // insert before position pos of r2 (positions of r2 as it is now)
      if (r2 == r1) {
        if (pos == p1 || pos == p1 + 1) return false;
        // Within the route: the edges (px, x), (x, nx) and (a, b) are distinct, so O(1).
        const int a = s_.At(r1, pos - 1), b = s_.At(r1, pos);
        const double len = s_.Len(r1) + s_.C(px, nx) - s_.C(px, x) - s_.C(x, nx) + s_.C(a, x) + s_.C(x, b) - s_.C(a, b);
        if (len > s_.MaxLength(r1) + kEps || !(s_.Delta(r1, len, -1, 0) < -kEps)) return false;
        std::vector<int> r = s_.Route(r1);
        r.erase(r.begin() + p1);
        r.insert(r.begin() + (pos > p1 ? pos - 1 : pos), x);
        s_.SetRoute(r1, std::move(r));
        for (int v : {px, nx, a, b}) touched_.push_back(v);
        return true;
      }
      if (s_.Load(r2) + s_.Demand(x) > s_.Capacity(r2) + kEps) return false;
      const int a = s_.At(r2, pos - 1), b = s_.At(r2, pos);
      const double d2 = s_.Size(r2) == 0 ? s_.C(a, x) + s_.C(x, s_.End(r2)) + s_.Service(x)
                                          : s_.C(a, x) + s_.C(x, b) - s_.C(a, b) + s_.Service(x);
      const double len2 = s_.Len(r2) + d2, len1 = s_.Len(r1) + d1;
      // The donor's limit too: with costs that break the triangle inequality a removal can lengthen a route.
      if (len2 > s_.MaxLength(r2) + kEps || len1 > s_.MaxLength(r1) + kEps || !(s_.Delta(r1, len1, r2, len2) < -kEps)) return false;
      s_.Remove(x);
      s_.Insert(r2, pos, x);
      touched_.push_back(px), touched_.push_back(nx), touched_.push_back(a), touched_.push_back(b);
      return true;
    };
    for (int y : Neighbours(x)) {
      const int r2 = s_.VehicleOf(y);
      if (r2 < 0) continue;
      const int p2 = s_.PosOf(y);
      if (try_at(r2, p2 + 1) || try_at(r2, p2)) return true;
    }
    for (int k = 0; k < s_.vehicles(); ++k) {
      if (try_at(k, 0)) return true;
    }
    return false;
  }

  // A segment of 2-3 tasks starting at x moved next to a neighbour of either end in another
  // route (or to the front of an empty one), either orientation.
  bool OrOpt(int x) {
    const int r1 = s_.VehicleOf(x), p1 = s_.PosOf(x), m1 = s_.Size(r1);
    for (int L = 2; L <= 3 && p1 + L <= m1; ++L) {
      const int s0 = x, sl = s_.At(r1, p1 + L - 1), px = s_.At(r1, p1 - 1), nx = s_.At(r1, p1 + L);
      const double inner = s_.Reach(r1, p1 + L - 1) - s_.Reach(r1, p1) + s_.Service(s0);
      const double load = s_.LoadTo(r1, p1 + L - 1) - s_.LoadTo(r1, p1 - 1);
      const double len1 = L == m1 ? 0.0 : s_.Len(r1) - s_.C(px, s0) - inner - s_.C(sl, nx) + s_.C(px, nx);
      auto try_at = [&](int r2, int pos) {
        if (s_.Load(r2) + load > s_.Capacity(r2) + kEps) return false;
        const int a = s_.At(r2, pos - 1), b = s_.At(r2, pos);
        const double base = s_.Size(r2) == 0 ? 0.0 : s_.C(a, b);
        const double fwd = s_.C(a, s0) + s_.C(sl, b) - base, rev = s_.C(a, sl) + s_.C(s0, b) - base;
        const bool reversed = rev < fwd;
        const double len2 = s_.Len(r2) + inner + std::min(fwd, rev);
        if (len2 > s_.MaxLength(r2) + kEps || len1 > s_.MaxLength(r1) + kEps || !(s_.Delta(r1, len1, r2, len2) < -kEps)) return false;
        std::vector<int> seg(s_.Route(r1).begin() + p1, s_.Route(r1).begin() + p1 + L), n1 = s_.Route(r1), n2 = s_.Route(r2);
        if (reversed) std::reverse(seg.begin(), seg.end());
        n1.erase(n1.begin() + p1, n1.begin() + p1 + L);
        n2.insert(n2.begin() + pos, seg.begin(), seg.end());
        s_.SetRoute(r1, std::move(n1));
        s_.SetRoute(r2, std::move(n2));
        for (int v : {px, nx, a, b, sl}) touched_.push_back(v);
        return true;
      };
      for (int end : {s0, sl}) {
        for (int y : Neighbours(end)) {
          const int r2 = s_.VehicleOf(y);
          if (r2 < 0 || r2 == r1) continue;
          const int p2 = s_.PosOf(y);
          if (try_at(r2, p2 + 1) || try_at(r2, p2)) return true;
        }
      }
      for (int k = 0; k < s_.vehicles(); ++k) {
        if (k != r1 && s_.Size(k) == 0 && try_at(k, 0)) return true;
      }
    }
    return false;
  }

  bool Swap(int x) {
    const int r1 = s_.VehicleOf(x), p1 = s_.PosOf(x);
    const int px = s_.At(r1, p1 - 1), nx = s_.At(r1, p1 + 1);
    for (int y : Neighbours(x)) {
      const int r2 = s_.VehicleOf(y);
      if (r2 < 0 || r2 == r1) continue;
      const int p2 = s_.PosOf(y), py = s_.At(r2, p2 - 1), ny = s_.At(r2, p2 + 1);
      const double l1 = s_.Load(r1) - s_.Demand(x) + s_.Demand(y), l2 = s_.Load(r2) - s_.Demand(y) + s_.Demand(x);
      if (l1 > s_.Capacity(r1) + kEps || l2 > s_.Capacity(r2) + kEps) continue;
      const double len1 = s_.Len(r1) + s_.C(px, y) + s_.C(y, nx) - s_.C(px, x) - s_.C(x, nx) + s_.Service(y) - s_.Service(x);
      const double len2 = s_.Len(r2) + s_.C(py, x) + s_.C(x, ny) - s_.C(py, y) - s_.C(y, ny) + s_.Service(x) - s_.Service(y);
      if (len1 > s_.MaxLength(r1) + kEps || len2 > s_.MaxLength(r2) + kEps || !(s_.Delta(r1, len1, r2, len2) < -kEps)) continue;
      std::vector<int> a = s_.Route(r1), b = s_.Route(r2);
      a[static_cast<std::size_t>(p1)] = y;
      b[static_cast<std::size_t>(p2)] = x;
      s_.SetRoute(r1, std::move(a));
      s_.SetRoute(r2, std::move(b));
      for (int v : {px, nx, py, ny, y}) touched_.push_back(v);
      return true;
    }
    return false;
  }

  // Routes r1 = A x | B and r2 = C | y D become A x y D and C B (x followed by its neighbour y).
  bool TwoOptStar(int x) {
    const int r1 = s_.VehicleOf(x), p1 = s_.PosOf(x), m1 = s_.Size(r1);
    for (int y : Neighbours(x)) {
      const int r2 = s_.VehicleOf(y);
      if (r2 < 0 || r2 == r1) continue;
      const int p2 = s_.PosOf(y), m2 = s_.Size(r2);
      // A x y D on r1
      const double tail2 = s_.Reach(r2, m2 - 1) - s_.Reach(r2, p2);  // D after y: edges and service beyond y
      const double len1 = s_.Reach(r1, p1) + s_.C(x, y) + s_.Service(y) + tail2 + s_.C(s_.At(r2, m2 - 1), s_.End(r1));
      const double load1 = s_.LoadTo(r1, p1) + s_.Load(r2) - s_.LoadTo(r2, p2 - 1);
      // C B on r2
      double len2 = 0;
      const int c_last = s_.At(r2, p2 - 1);  // the depot when C is empty
      if (p1 + 1 < m1) {
        const int b0 = s_.At(r1, p1 + 1);
        const double tail1 = s_.Reach(r1, m1 - 1) - s_.Reach(r1, p1 + 1);
        len2 = s_.Reach(r2, p2 - 1) + s_.C(c_last, b0) + s_.Service(b0) + tail1 + s_.C(s_.At(r1, m1 - 1), s_.End(r2));
      } else if (p2 > 0) {
        len2 = s_.Reach(r2, p2 - 1) + s_.C(c_last, s_.End(r2));
      }
      const double load2 = s_.LoadTo(r2, p2 - 1) + s_.Load(r1) - s_.LoadTo(r1, p1);
      if (!s_.Fits(r1, len1, load1) || !s_.Fits(r2, len2, load2) || !(s_.Delta(r1, len1, r2, len2) < -kEps)) continue;
      const auto& A = s_.Route(r1);
      const auto& Cr = s_.Route(r2);
      std::vector<int> n1(A.begin(), A.begin() + p1 + 1), n2(Cr.begin(), Cr.begin() + p2);
      n1.insert(n1.end(), Cr.begin() + p2, Cr.end());
      n2.insert(n2.end(), A.begin() + p1 + 1, A.end());
      const int b0 = s_.At(r1, p1 + 1);
      s_.SetRoute(r1, std::move(n1));
      s_.SetRoute(r2, std::move(n2));
      for (int v : {y, c_last, b0}) touched_.push_back(v);
      return true;
    }
    return false;
  }

  // Cross-exchange: the segment S1 of 0-3 tasks after x (route r1 = A x S1 B) and a segment S2 of
  // 1-3 tasks starting at x's neighbour y (r2 = C S2 D) trade places: A x S2 B and C S1 D, so
  // that x is followed by y; S1 goes into r2 in the cheaper orientation.
  bool CrossExchange(int x) {
    const int r1 = s_.VehicleOf(x), p1 = s_.PosOf(x), m1 = s_.Size(r1);
    for (int y : Neighbours(x)) {
      const int r2 = s_.VehicleOf(y);
      if (r2 < 0 || r2 == r1) continue;
      const int p2 = s_.PosOf(y), m2 = s_.Size(r2), before2 = s_.At(r2, p2 - 1);
      for (int L2 = 1; L2 <= 3 && p2 + L2 <= m2; ++L2) {
        const int s2b = s_.At(r2, p2 + L2 - 1), after2 = s_.At(r2, p2 + L2);
        const double inner2 = s_.Reach(r2, p2 + L2 - 1) - s_.Reach(r2, p2) + s_.Service(y);
        const double load2 = s_.LoadTo(r2, p2 + L2 - 1) - s_.LoadTo(r2, p2 - 1);
        const double out2 = s_.C(before2, y) + inner2 + s_.C(s2b, after2);
        for (int L1 = 0; L1 <= 3 && p1 + L1 < m1; ++L1) {
          if (L1 == 0 && L2 == 1) continue;  // a relocate
          const int after1 = s_.At(r1, p1 + L1 + 1);
          double inner1 = 0, load1 = 0, out1 = s_.C(x, after1), in2 = s_.C(before2, after2);
          if (L1 > 0) {
            const int s1a = s_.At(r1, p1 + 1), s1b = s_.At(r1, p1 + L1);
            inner1 = s_.Reach(r1, p1 + L1) - s_.Reach(r1, p1 + 1) + s_.Service(s1a);
            load1 = s_.LoadTo(r1, p1 + L1) - s_.LoadTo(r1, p1);
            out1 = s_.C(x, s1a) + inner1 + s_.C(s1b, after1);
            in2 = inner1 + std::min(s_.C(before2, s1a) + s_.C(s1b, after2), s_.C(before2, s1b) + s_.C(s1a, after2));
          }
          // An open route's end costs nothing to leave, but a route cut to its depot alone is empty.
          const double len1 = s_.Len(r1) - out1 + s_.C(x, y) + inner2 + s_.C(s2b, after1);
          const double len2 = (L1 == 0 && L2 == m2) ? 0.0 : s_.Len(r2) - out2 + in2;
          if (!s_.Fits(r1, len1, s_.Load(r1) - load1 + load2) || !s_.Fits(r2, len2, s_.Load(r2) - load2 + load1) ||
              !(s_.Delta(r1, len1, r2, len2) < -kEps)) {
            continue;
          }
          const auto& A = s_.Route(r1);
          const auto& Cr = s_.Route(r2);
          std::vector<int> seg1(A.begin() + p1 + 1, A.begin() + p1 + 1 + L1), n1(A.begin(), A.begin() + p1 + 1), n2(Cr.begin(), Cr.begin() + p2);
          if (L1 > 0 && s_.C(before2, seg1.back()) + s_.C(seg1.front(), after2) < s_.C(before2, seg1.front()) + s_.C(seg1.back(), after2)) {
            std::reverse(seg1.begin(), seg1.end());
          }
          n1.insert(n1.end(), Cr.begin() + p2, Cr.begin() + p2 + L2);
          n1.insert(n1.end(), A.begin() + p1 + 1 + L1, A.end());
          n2.insert(n2.end(), seg1.begin(), seg1.end());
          n2.insert(n2.end(), Cr.begin() + p2 + L2, Cr.end());
          for (int v : {before2, after2, after1, s2b}) touched_.push_back(v);
          touched_.insert(touched_.end(), seg1.begin(), seg1.end());
          s_.SetRoute(r1, std::move(n1));
          s_.SetRoute(r2, std::move(n2));
          return true;
        }
      }
    }
    return false;
  }

  // Routes r1 = A x | B and r2 = D (any other vehicle, empty too) become A x D and B: the tail
  // after x moves to another depot (the 2-opt* cut at the start of r2, which neighbour lists
  // never propose; it is how a route is split onto an idle vehicle).
  bool TwoOptStarFront(int x) {
    const int r1 = s_.VehicleOf(x), p1 = s_.PosOf(x), m1 = s_.Size(r1);
    for (int r2 = 0; r2 < s_.vehicles(); ++r2) {
      if (r2 == r1) continue;
      const int m2 = s_.Size(r2);
      double len1 = s_.Reach(r1, p1);
      if (m2 > 0) {
        const int d0 = s_.At(r2, 0), dl = s_.At(r2, m2 - 1);
        len1 += s_.C(x, d0) + (s_.Len(r2) - s_.C(s_.Depot(r2), d0) - s_.C(dl, s_.End(r2))) + s_.C(dl, s_.End(r1));
      } else {
        len1 += s_.C(x, s_.End(r1));
      }
      double len2 = 0;
      if (p1 + 1 < m1) {
        const int b0 = s_.At(r1, p1 + 1);
        len2 = s_.C(s_.Depot(r2), b0) + s_.Service(b0) + (s_.Reach(r1, m1 - 1) - s_.Reach(r1, p1 + 1)) + s_.C(s_.At(r1, m1 - 1), s_.End(r2));
      }
      const double load1 = s_.LoadTo(r1, p1) + s_.Load(r2), load2 = s_.Load(r1) - s_.LoadTo(r1, p1);
      if (!s_.Fits(r1, len1, load1) || !s_.Fits(r2, len2, load2) || !(s_.Delta(r1, len1, r2, len2) < -kEps)) continue;
      const auto& A = s_.Route(r1);
      std::vector<int> n1(A.begin(), A.begin() + p1 + 1), n2(A.begin() + p1 + 1, A.end());
      n1.insert(n1.end(), s_.Route(r2).begin(), s_.Route(r2).end());
      if (m2 > 0) touched_.push_back(s_.At(r2, 0));
      if (p1 + 1 < m1) touched_.push_back(s_.At(r1, p1 + 1));
      s_.SetRoute(r1, std::move(n1));
      s_.SetRoute(r2, std::move(n2));
      return true;
    }
    return false;
  }

  // Within a route: x ... y reversed between them so that x is followed by y.
  bool TwoOpt(int x) {
    const int k = s_.VehicleOf(x), i = s_.PosOf(x);
    for (int y : Neighbours(x)) {
      if (s_.VehicleOf(y) != k) continue;
      int a = i, b = s_.PosOf(y);
      if (b == a + 1 || b == a - 1) continue;
      if (b < a) std::swap(a, b);  // reverse (a+1 .. b): edges (n_a, n_b), (n_{a+1}, n_{b+1})
      const int na = s_.At(k, a), na1 = s_.At(k, a + 1), nb = s_.At(k, b), nb1 = s_.At(k, b + 1);
      const double len = s_.Len(k) + s_.C(na, nb) + s_.C(na1, nb1) - s_.C(na, na1) - s_.C(nb, nb1);
      if (len > s_.MaxLength(k) + kEps || !(s_.Delta(k, len, -1, 0) < -kEps)) continue;
      std::vector<int> r = s_.Route(k);
      std::reverse(r.begin() + a + 1, r.begin() + b + 1);
      s_.SetRoute(k, std::move(r));
      for (int v : {na, na1, nb, nb1}) touched_.push_back(v);
      return true;
    }
    return false;
  }

  State& s_;
  std::vector<std::vector<int>> neighbours_;
  std::vector<int> touched_;
};

// Every order of the tasks split into consecutive groups, group g to vehicle g.
Solution Enumerate(const Problem& p) {
  State s(p);
  const int V = static_cast<int>(p.vehicles.size());
  // Tasks no vehicle can take even alone are left out first; the rest are enumerated.
  std::vector<int> order, alone_infeasible;
  for (int t : p.tasks) {
    bool fits = false;
    for (int k = 0; k < V && !fits; ++k) fits = s.Fits(k, s.LengthOf(k, {t}), s.Demand(t));
    (fits ? order : alone_infeasible).push_back(t);
  }
  const int T = static_cast<int>(order.size());
  std::sort(order.begin(), order.end());
  double best = kInf;
  std::vector<std::vector<int>> best_routes(static_cast<std::size_t>(V));
  std::vector<int> cut(static_cast<std::size_t>(V > 0 ? V - 1 : 0), 0);
  do {
    // Cuts 0 <= c_1 <= ... <= c_{V-1} <= T.
    std::fill(cut.begin(), cut.end(), 0);
    while (true) {
      std::vector<std::vector<int>> routes(static_cast<std::size_t>(V));
      int from = 0;
      for (int g = 0; g < V; ++g) {
        const int to = g + 1 < V ? cut[static_cast<std::size_t>(g)] : T;
        routes[static_cast<std::size_t>(g)].assign(order.begin() + from, order.begin() + to);
        from = to;
      }
      double sum = 0, mx = 0;
      bool ok = true;
      for (int g = 0; g < V && ok; ++g) {
        const auto& r = routes[static_cast<std::size_t>(g)];
        const double len = s.LengthOf(g, r);
        double load = 0;
        for (int v : r) load += s.Demand(v);
        ok = s.Fits(g, len, load);
        sum += len;
        mx = std::max(mx, len);
      }
      const double obj = p.sum_weight * sum + p.max_weight * mx;
      if (ok && obj < best - kEps) best = obj, best_routes = routes;
      int j = V - 2;
      while (j >= 0 && cut[static_cast<std::size_t>(j)] == T) --j;
      if (j < 0) break;
      ++cut[static_cast<std::size_t>(j)];
      for (int q = j + 1; q < V - 1; ++q) cut[static_cast<std::size_t>(q)] = cut[static_cast<std::size_t>(j)];
    }
  } while (std::next_permutation(order.begin(), order.end()));
  Solution out;
  out.unassigned = alone_infeasible;
  if (best == kInf) {  // together they fit nowhere: the exact answer is not known, say so
    out.unassigned.insert(out.unassigned.end(), order.begin(), order.end());
    out.routes.assign(static_cast<std::size_t>(V), {});
  } else {
    out.exact = true;
    out.routes = best_routes;
  }
  return out;
}

Result<void> Validate(const Problem& p, const Options& o) {
  const int n = static_cast<int>(p.costs.size());
  auto node = [&](int v) { return v >= 0 && v < n; };
  if (p.vehicles.empty()) return Error{"vehicles: none"};
  for (std::size_t k = 0; k < p.vehicles.size(); ++k) {
    const Vehicle& v = p.vehicles[k];
    const std::string name = "vehicles[" + std::to_string(k) + "]";
    if (!node(v.depot)) return Error{name + ".depot " + std::to_string(v.depot) + " is not a node (0.." + std::to_string(n - 1) + ")"};
    if (!(v.capacity > 0)) return Error{name + ".capacity must be > 0"};
    if (!(v.max_length > 0)) return Error{name + ".max_length must be > 0"};
  }
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  for (std::size_t i = 0; i < p.tasks.size(); ++i) {
    const int t = p.tasks[i];
    if (!node(t)) return Error{"tasks[" + std::to_string(i) + "] " + std::to_string(t) + " is not a node (0.." + std::to_string(n - 1) + ")"};
    if (seen[static_cast<std::size_t>(t)]) return Error{"tasks[" + std::to_string(i) + "] " + std::to_string(t) + " appears twice"};
    seen[static_cast<std::size_t>(t)] = 1;
  }
  for (const auto& [name, values] : {std::pair{"demand", &p.demand}, std::pair{"service", &p.service}}) {
    if (!values->empty() && values->size() != p.tasks.size()) {
      return Error{std::string(name) + " has " + std::to_string(values->size()) + " values for " + std::to_string(p.tasks.size()) + " tasks"};
    }
    for (std::size_t i = 0; i < values->size(); ++i) {
      if (!std::isfinite((*values)[i]) || (*values)[i] < 0) return Error{std::string(name) + "[" + std::to_string(i) + "] must be finite and >= 0"};
    }
  }
  if (!(p.sum_weight >= 0) || !(p.max_weight >= 0) || !std::isfinite(p.sum_weight + p.max_weight) || p.sum_weight + p.max_weight == 0) {
    return Error{"sum_weight and max_weight must be finite, >= 0 and not both 0"};
  }
  if (!p.warm_start.empty()) {
    if (p.warm_start.size() != p.vehicles.size()) {
      return Error{"warm_start has " + std::to_string(p.warm_start.size()) + " routes for " + std::to_string(p.vehicles.size()) + " vehicles"};
    }
  }
  if (!(o.budget_ms >= 0 && o.budget_ms <= 3.6e6)) return Error{"budget_ms must be in [0, 3.6e6]"};
  if (o.neighbours < 1) return Error{"neighbours must be at least 1"};
  for (double c : p.costs.flat()) {
    if (c > 1e12) return Error{"costs must be <= 1e12"};
  }
  return Ok();
}

}  // namespace

Problem MtspProblem(const tsp::CostMatrix& costs, int robots, bool minmax, int depot) {
  Problem p;
  p.costs = costs;
  p.closed = true;
  p.vehicles.assign(static_cast<std::size_t>(std::max(0, robots)), Vehicle{depot});
  for (int i = 0; i < static_cast<int>(costs.size()); ++i) {
    if (i != depot) p.tasks.push_back(i);
  }
  if (minmax) {
    p.sum_weight = 1e-6;
    p.max_weight = 1;
  }
  return p;
}

double RouteLength(const Problem& p, int vehicle, const std::vector<int>& route) { return State(p).LengthOf(vehicle, route); }

Result<Solution> Solve(const Problem& p, const Options& o) {
  const auto t0 = Steady::now();
  if (auto ok = Validate(p, o); !ok) return Error{ok.error()};
  const int V = static_cast<int>(p.vehicles.size()), T = static_cast<int>(p.tasks.size());
  Solution out;
  if (T <= std::min(o.exact_max_tasks, 8) && V <= 3 && p.warm_start.empty()) {
    out = Enumerate(p);
  } else {
    State s(p);
    std::vector<char> is_task(p.costs.size(), 0), placed(p.costs.size(), 0);
    for (int t : p.tasks) is_task[static_cast<std::size_t>(t)] = 1;
    // Warm start: the previous plan's routes, without tasks that are gone or repeated, cut where
    // they no longer fit.
    for (int k = 0; k < static_cast<int>(p.warm_start.size()); ++k) {
      std::vector<int> r;
      for (int v : p.warm_start[static_cast<std::size_t>(k)]) {
        if (v < 0 || v >= static_cast<int>(p.costs.size()) || !is_task[static_cast<std::size_t>(v)] || placed[static_cast<std::size_t>(v)]) continue;
        r.push_back(v);
        double load = 0;
        for (int u : r) load += s.Demand(u);
        if (!s.Fits(k, s.LengthOf(k, r), load)) {
          r.pop_back();
          continue;
        }
        placed[static_cast<std::size_t>(v)] = 1;
      }
      s.SetRoute(k, std::move(r));
    }
    std::vector<int> pending;
    for (int t : p.tasks) {
      if (!placed[static_cast<std::size_t>(t)]) pending.push_back(t);
    }
    const double detour_weight = std::max(0.0, 0.3 * p.max_weight - p.sum_weight);  // 0 unless max_weight dominates
    out.unassigned = RegretInsert(s, pending, detour_weight);
    LocalSearch ls(s, p, o.neighbours);
    ls.Run(p.tasks);
    // Ruin and recreate.
    std::mt19937_64 rng(o.seed);
    const bool timed = o.budget_ms > 0;
    const auto budget = std::chrono::duration<double, std::milli>(o.budget_ms);
    std::vector<std::vector<int>> best_routes(static_cast<std::size_t>(V)), current(static_cast<std::size_t>(V));
    for (int k = 0; k < V; ++k) best_routes[static_cast<std::size_t>(k)] = current[static_cast<std::size_t>(k)] = s.Route(k);
    double best_obj = s.Objective(), cur_obj = best_obj;
    const double threshold0 = 0.01 * best_obj;  // accept up to 1 % worse at first, nothing worse at the end
    const int max_ruin = std::max(1, std::min({40, T, std::max(5, T / 5)}));
    while (T >= 2 && out.unassigned.empty() && (o.max_iterations == 0 || out.iterations < o.max_iterations) && (timed || o.max_iterations > 0)) {
      const double elapsed = std::chrono::duration<double, std::milli>(Steady::now() - t0).count();
      if (timed && elapsed >= o.budget_ms) break;
      const double progress = o.max_iterations > 0 ? static_cast<double>(out.iterations) / static_cast<double>(o.max_iterations)
                                                   : elapsed / budget.count();
      ++out.iterations;
      // Ruin: a task and its nearest tasks, or (one round in two) tasks drawn at random.
      const int seed_task = p.tasks[std::uniform_int_distribution<int>(0, T - 1)(rng)];
      const int q = std::uniform_int_distribution<int>(std::min(2, max_ruin), max_ruin)(rng);
      std::vector<int> removed = {seed_task};
      if (std::uniform_int_distribution<int>(0, 1)(rng) == 0) {
        for (int y : ls.Neighbours(seed_task)) {
          if (static_cast<int>(removed.size()) >= q) break;
          removed.push_back(y);
        }
      } else {
        std::vector<int> pool = p.tasks;
        std::shuffle(pool.begin(), pool.end(), rng);
        for (int y : pool) {
          if (static_cast<int>(removed.size()) >= q) break;
          if (y != seed_task) removed.push_back(y);
        }
      }
      for (int v : removed) s.Remove(v);
      std::shuffle(removed.begin(), removed.end(), rng);
      const std::vector<int> failed = RegretInsert(s, removed, detour_weight, 0.05, &rng);
      bool accept = failed.empty();
      for (int k = 0; k < V && accept; ++k) accept = s.Len(k) <= s.MaxLength(k) + kEps;  // non-metric costs
      if (accept) {
        ls.Run(removed);  // the re-inserted tasks; improving moves queue the places they touch
        const double obj = s.Objective();
        accept = obj < cur_obj + threshold0 * std::max(0.0, 1.0 - progress) - kEps || obj < cur_obj - kEps;
        if (accept) {
          cur_obj = obj;
          for (int k = 0; k < V; ++k) current[static_cast<std::size_t>(k)] = s.Route(k);
          if (obj < best_obj - kEps) {
            best_obj = obj;
            best_routes = current;
          }
        }
      }
      if (!accept) {
        for (int k = 0; k < V; ++k) s.SetRoute(k, current[static_cast<std::size_t>(k)]);
      }
    }
    out.routes = out.unassigned.empty() ? best_routes : current;
    if (!out.unassigned.empty()) {
      for (int k = 0; k < V; ++k) out.routes[static_cast<std::size_t>(k)] = s.Route(k);
    }
  }
  State final_state(p);
  out.lengths.assign(static_cast<std::size_t>(V), 0.0);
  for (int k = 0; k < V; ++k) {
    final_state.SetRoute(k, out.routes[static_cast<std::size_t>(k)]);
    out.lengths[static_cast<std::size_t>(k)] = final_state.Len(k);
  }
  out.sum = final_state.Sum();
  out.max = final_state.Max();
  out.objective = final_state.Objective();
  out.milliseconds = std::chrono::duration<double, std::milli>(Steady::now() - t0).count();
  return out;
}

}  // namespace cairn::mdvrp
