// Counter-based random numbers: a value is a pure function of (seed, stream, index), so results
// do not depend on thread scheduling or on the order in which rays or robots are processed.
#pragma once

#include <cmath>
#include <cstdint>
#include <string_view>

namespace cairn::sim {

/// SplitMix64 finaliser: a good 64-bit mix of x.
constexpr std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

constexpr std::uint64_t Hash(std::uint64_t a, std::uint64_t b) { return Mix64(a ^ Mix64(b)); }
constexpr std::uint64_t Hash(std::uint64_t a, std::uint64_t b, std::uint64_t c) { return Hash(Hash(a, b), c); }
constexpr std::uint64_t Hash(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d) {
  return Hash(Hash(a, b, c), d);
}

/// FNV-1a of a name (a world, a robot): a stream that is the same on every machine, where
/// std::hash need not be.
constexpr std::uint64_t HashName(std::string_view name) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : name) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

/// Uniform in [0, 1) from 53 bits of h.
inline double Uniform01(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

/// Standard normal from two hashes (Box-Muller).
inline double Normal(std::uint64_t h1, std::uint64_t h2) {
  const double u1 = 1.0 - Uniform01(h1);  // (0, 1]
  const double u2 = Uniform01(h2);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

/// A sequential stream on top of the hash, for code that draws numbers one after another.
class Stream {
 public:
  Stream(std::uint64_t seed, std::uint64_t stream) : key_(Hash(seed, stream)) {}
  std::uint64_t Next() { return Hash(key_, counter_++); }
  double Uniform() { return Uniform01(Next()); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  double Normal() {
    const std::uint64_t a = Next();
    return sim::Normal(a, Next());
  }
  /// Integer in [0, n).
  std::uint64_t Below(std::uint64_t n) { return n ? Next() % n : 0; }

 private:
  std::uint64_t key_;
  std::uint64_t counter_ = 0;
};

}  // namespace cairn::sim
