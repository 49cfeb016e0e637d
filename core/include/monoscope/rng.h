// Monoscope: the deterministic random-number generator.
//
//   Rng rng(seed);                     // from the `seed` parameter (42 by default)
//   Rng frameRng = rng.split(frame);   // an independent stream, e.g. per frame or per thread
//   double g = rng.gaussian(sigma), u = rng.uniform(a, b);
//
// Every random draw in Monoscope comes from an Rng seeded from the parameters. There is no
// global generator, no time-based seed, and no std::rand (so no Eigen::Random()). The generator
// and the distributions are written here, not taken from <random>, so that the same seed gives
// the same numbers bit for bit on every standard library.
#pragma once

#include <cmath>
#include <cstdint>

namespace monoscope {

// xoshiro256** (Blackman and Vigna, 2018), seeded through splitmix64.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 42) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& s : s_) s = splitmix64(x);
    hasSpare_ = false;
  }

  // A generator for an independent sub-stream, e.g. one per thread or per module.
  // Derived deterministically from this generator's seed state and `stream`.
  Rng split(std::uint64_t stream) const {
    std::uint64_t x = s_[0] ^ (s_[3] * 0x9E3779B97F4A7C15ull) ^ (stream * 0xD1B54A32D192ED03ull);
    return Rng(splitmix64(x));
  }

  std::uint64_t nextU64() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(nextU64() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), n > 0 (Lemire's nearly divisionless method, unbiased).
  std::uint64_t below(std::uint64_t n) {
    std::uint64_t x = nextU64();
    __uint128_t m = static_cast<__uint128_t>(x) * n;
    std::uint64_t l = static_cast<std::uint64_t>(m);
    if (l < n) {
      const std::uint64_t t = (0 - n) % n;
      while (l < t) {
        x = nextU64();
        m = static_cast<__uint128_t>(x) * n;
        l = static_cast<std::uint64_t>(m);
      }
    }
    return static_cast<std::uint64_t>(m >> 64);
  }

  // Standard normal N(0, 1): Marsaglia's polar method (uses only +, *, log, sqrt, which
  // IEEE 754 and glibc make reproducible).
  double gaussian() {
    if (hasSpare_) {
      hasSpare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    hasSpare_ = true;
    return u * f;
  }
  // N(0, sigma^2); sigma is a standard deviation. sigma == 0 returns exactly 0 and draws
  // nothing, so zero motion gives zero noise without shifting the stream.
  double gaussian(double sigma) { return sigma == 0.0 ? 0.0 : sigma * gaussian(); }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool hasSpare_ = false;
};

}  // namespace monoscope
