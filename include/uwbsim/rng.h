// Seeded random streams. Every draw in a run comes from a stream keyed by
// (run seed, entity, purpose), so results never depend on thread scheduling.
#pragma once
#include <cmath>
#include <cstdint>

namespace uwbsim {

/// Purposes of random streams; the numbers are part of the reproducibility contract.
enum class Purpose : uint64_t {
  kAccelNoise = 1,
  kAccelBias = 2,
  kTorqueNoise = 3,
  kTdoaNoise = 4,
  kTwrNoise = 5,
  kInitError = 6,
  kTdmaOrder = 7,
};

inline uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// A stateless hash of three words, used to key streams and counter-based draws.
inline uint64_t hash3(uint64_t a, uint64_t b, uint64_t c) {
  uint64_t x = a;
  uint64_t h = splitmix64(x);
  x = h ^ b;
  h = splitmix64(x);
  x = h ^ c;
  return splitmix64(x);
}

/// xoshiro256** generator with a cached Marsaglia-polar normal sampler.
class Rng {
 public:
  Rng() : Rng(0, 0, 0) {}
  /// Stream for (seed, entity, purpose); entity is an agent id, anchor index, ...
  Rng(uint64_t seed, uint64_t entity, Purpose purpose) : Rng(seed, entity, static_cast<uint64_t>(purpose)) {}
  Rng(uint64_t seed, uint64_t entity, uint64_t purpose) {
    uint64_t x = hash3(seed, entity, purpose);
    for (auto& w : s_) w = splitmix64(x);
  }

  uint64_t next_u64() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  /// Uniform integer in [0, n).
  uint32_t below(uint32_t n) { return static_cast<uint32_t>((next_u64() >> 32) * n >> 32); }
  /// Standard normal N(0, 1).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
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
    has_spare_ = true;
    return u * f;
  }
  double normal(double sigma) { return sigma * normal(); }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace uwbsim
