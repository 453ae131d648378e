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
  // The UWB channel (SPEC 3.6): its own streams, drawn from only when channel != off.
  kChannelTdoa = 20,  // TDOA error draws, per agent
  kChannelTwr = 21,   // TWR error draws, per dynamic anchor
  kChannelLoss = 22,  // packet-loss draws, per receiving agent / dynamic anchor
  kClockDrift = 23,   // each radio's clock drift, per agent
  // The Flowdeck v2 (issue 15): drawn from only when flow = on.
  kFlowNoise = 30,  // PMW3901 count noise, per agent
  kTofNoise = 31,   // VL53L1x height noise, per agent
  // Errors that persist (issue 20): drawn from only when their preference is non-zero.
  kErrSurvey = 40,        // anchor survey error, per anchor
  kErrAnchorOffset = 41,  // anchor TDOA clock/sync offset, per anchor
  kErrLinkBias = 42,      // the bias field of one agent-anchor link, per (agent, anchor)
  kErrTwrDelay = 43,      // antenna delay, per radio (agent)
  kErrAttitude = 44,      // attitude error process, per agent
  kErrFlow = 45,          // flow scale and gyro errors, per agent
  kErrNlosPlacement = 46, // the NLOS bias field of one (link, obstacle), keyed by both
  // The adversary model (issue 24, src/adversary/): drawn from only when adversary != off.
  kAdversary = 50,  // jam losses (per dynamic anchor), injected frames (the bystander)
  // Broadcast swarm ranging on the air-time radio (issue 23, src/radio/airtime/): drawn from only then.
  kBcastClock = 60,   // each radio's clock drift and offset (channel off), per agent
  kBcastJitter = 61,  // the random back-off of every period, per agent
  kBcastNoise = 62,   // range noise (channel off) or the channel's range error, per receiving agent
  kBcastLoss = 63,    // the channel's per-frame losses, per receiving agent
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
  /// Standard normal N(0, 1): Marsaglia-Tsang ziggurat (128 layers). The layer
  /// index and the value come from disjoint bits of one 64-bit draw.
  __attribute__((always_inline)) double normal() {
    const uint64_t u = next_u64();
    const int32_t hz = static_cast<int32_t>(u >> 32);
    const int iz = static_cast<int>(u & 127u);
    const ZigguratTables& z = ziggurat();
    const int64_t ahz = hz < 0 ? -static_cast<int64_t>(hz) : hz;
    if (ahz < z.kn[iz]) return hz * z.wn[iz];  // inside the layer's rectangle: ~99 % of draws
    return normal_edge(hz, iz);
  }
  double normal(double sigma) { return sigma * normal(); }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  // The rare part of the ziggurat: the tail beyond r, or a wedge between layers.
  __attribute__((noinline)) double normal_edge(int32_t hz, int iz) {
    const ZigguratTables& z = ziggurat();
    for (;;) {
      if (iz == 0) {
        double x, y;
        do {
          x = -std::log(1.0 - uniform()) / ZigguratTables::kR;
          y = -std::log(1.0 - uniform());
        } while (y + y < x * x);
        return hz > 0 ? ZigguratTables::kR + x : -ZigguratTables::kR - x;
      }
      const double x = hz * z.wn[iz];
      if (z.fn[iz] + uniform() * (z.fn[iz - 1] - z.fn[iz]) < std::exp(-0.5 * x * x)) return x;
      const uint64_t u = next_u64();
      hz = static_cast<int32_t>(u >> 32);
      iz = static_cast<int>(u & 127u);
      const int64_t ahz = hz < 0 ? -static_cast<int64_t>(hz) : hz;
      if (ahz < z.kn[iz]) return hz * z.wn[iz];
    }
  }
  struct ZigguratTables {
    static constexpr double kR = 3.442619855899;  // start of the tail
    int64_t kn[128];
    double wn[128], fn[128];
    ZigguratTables() {
      const double m1 = 2147483648.0, vn = 9.91256303526217e-3;
      double dn = kR, tn = dn;
      const double q = vn / std::exp(-0.5 * dn * dn);
      kn[0] = static_cast<int64_t>((dn / q) * m1);
      kn[1] = 0;
      wn[0] = q / m1;
      wn[127] = dn / m1;
      fn[0] = 1.0;
      fn[127] = std::exp(-0.5 * dn * dn);
      for (int i = 126; i >= 1; --i) {
        dn = std::sqrt(-2.0 * std::log(vn / dn + std::exp(-0.5 * dn * dn)));
        kn[i + 1] = static_cast<int64_t>((dn / tn) * m1);
        tn = dn;
        fn[i] = std::exp(-0.5 * dn * dn);
        wn[i] = dn / m1;
      }
    }
  };
  // Built once before main (an inline variable), so the hot path has no initialisation guard.
  static const ZigguratTables& ziggurat() { return kZiggurat; }
  static const ZigguratTables kZiggurat;
  uint64_t s_[4];
};

inline const Rng::ZigguratTables Rng::kZiggurat{};

}  // namespace uwbsim
