#include "tdoa_anchor.h"

#include "uwbsim/plugins.h"
#include "uwbsim/rng.h"

namespace uwbsim {
namespace {

// Slot of anchor j in frame f: position of j in a Fisher-Yates shuffle keyed by (seed, f).
int slot_of(uint64_t seed, int64_t frame, int n, int j) {
  int order[32];
  for (int i = 0; i < n; ++i) order[i] = i;
  Rng r(seed, static_cast<uint64_t>(frame), Purpose::kTdmaOrder);
  for (int i = n - 1; i > 0; --i) {
    int k = static_cast<int>(r.below(static_cast<uint32_t>(i + 1)));
    int tmp = order[i];
    order[i] = order[k];
    order[k] = tmp;
  }
  for (int i = 0; i < n; ++i)
    if (order[i] == j) return i;
  return 0;
}

}  // namespace

int64_t tdoa_frame_ticks(const Params& p) { return p.sim_hz / p.anchor_rate_hz; }

void tdoa_anchor_packets(const Params& p, int j, int64_t t0, int64_t t1, std::vector<AnchorPacket>& out) {
  if (!p.anchor_enabled[static_cast<size_t>(j)]) return;
  const int64_t n = static_cast<int64_t>(p.anchors.size());
  const int64_t per_s = static_cast<int64_t>(p.anchor_rate_hz) * n;  // packets per second, all anchors
  // Packet m (frame m / n, slot m % n) is sent at tick floor(m * sim_hz / per_s).
  const int64_t f_first = (t0 * per_s / p.sim_hz) / n - 1;
  const int64_t f_last = (t1 * per_s / p.sim_hz) / n + 1;
  for (int64_t f = f_first < 0 ? 0 : f_first; f <= f_last; ++f) {
    const int64_t m = f * n + slot_of(p.seed, f, static_cast<int>(n), j);
    const int64_t tick = m * p.sim_hz / per_s;
    if (tick >= t0 && tick < t1) out.push_back({tick, j});
  }
}

void uwbsim_register_beacon_tdoa_anchor(PluginRegistry& r) {
  r.beacons["tdoa_anchor"] = "static LPS anchors sending TDoA packets in randomised TDMA slots";
}

}  // namespace uwbsim
