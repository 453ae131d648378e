#include "bystander.h"

#include <cmath>

#include "adversary.h"
#include "uwbsim/geometry.h"

namespace uwbsim {
namespace {
constexpr uint64_t kBystanderEntity = 900000;  // its own stream (entity 900000, Purpose::kAdversary)
}  // namespace

Bystander::Bystander(const Scenario& s)
    : next_tick_(static_cast<size_t>(s.n_agents()), s.adversary->start_tick),
      rng_(s.prefs.seed, kBystanderEntity, Purpose::kAdversary) {}

void Bystander::overhear(const Scenario& s, int dest, const TwrDelivery& d, const PeerFrame& frame) {
  if (s.adversary->mode == AdversaryMode::kReplay && s.adversary->involves(d.sender)) captured_.push_back({dest, d, frame});
}

void Bystander::inject(const Scenario& s, int64_t t0, int64_t t1, const Estimate& estimate, const Emit& emit) {
  const AdversarySettings& adv = *s.adversary;
  const int64_t gap = std::max<int64_t>(1, std::llround(s.prefs.sim_hz / adv.rate_hz));  // per victim
  if (adv.mode == AdversaryMode::kReplay) {
    while (!captured_.empty() && captured_.front().d.deliver_tick + adv.delay_ticks < t1) {
      Captured c = captured_.front();
      captured_.pop_front();
      const int64_t at = c.d.deliver_tick + adv.delay_ticks;
      int64_t& next = next_tick_[static_cast<size_t>(c.dest)];
      if (at < t0 || at < next) continue;  // over its rate (or before the start): not sent
      next = at + gap;
      c.d.deliver_tick = at;
      emit(c.dest, c.d, c.frame);
    }
    return;
  }
  if (adv.mode != AdversaryMode::kForge) return;
  for (int v = 0; v < s.n_agents(); ++v) {
    if (adv.involves(v)) continue;  // the impersonated agents are not its victims
    int64_t& next = next_tick_[static_cast<size_t>(v)];
    for (; next < t1; next += gap) {
      if (next < t0) continue;
      const int j = adv.ids[static_cast<size_t>(impersonate_++ % static_cast<int>(adv.ids.size()))];
      double jx = 0, jy = 0, vx = 0, vy = 0;
      estimate(j, jx, jy);
      estimate(v, vx, vy);
      // The claim: j's broadcast estimate moved by the offset, with a small variance; the range the
      // victim expects from j's true broadcast, so the innovation is the offset's projection.
      PeerState claim{jx + adv.offset_m * std::cos(adv.angle_rad), jy + adv.offset_m * std::sin(adv.angle_rad),
                      adv.var_m2 > 0 ? adv.var_m2 : 1e-4, 0.0, adv.var_m2 > 0 ? adv.var_m2 : 1e-4};
      PeerFrame f;  // sealed without the key: the codec's CRC, then a trailer it cannot compute
      if (!peer_link_seal(PeerAuth{}, static_cast<uint8_t>(j & 0xFF), static_cast<uint8_t>(v & 0xFF), seq_++, true, claim, 0, 0, f))
        continue;
      peer_link_forge_trailer(*s.auth, f, rng_);
      TwrDelivery d{};
      d.deliver_tick = next;
      d.sender = j;
      d.range_m = distance_m(vx - jx, vy - jy);
      emit(v, d, f);
    }
  }
}

}  // namespace uwbsim
