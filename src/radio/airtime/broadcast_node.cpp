#include "broadcast_node.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "uwb_dstwr.h"

#include "../../adversary/adversary.h"
#include "../../errors/persistent_errors.h"
#include "../channel/channel.h"
#include "../twr_noise.h"
#include "uwbsim/ekf.h"

namespace uwbsim {

namespace {
constexpr double kWrapS = 1099511627776.0 / UWB_DW_TICKS_PER_S;  // the DW1000 clock wraps every 17.2 s
constexpr uint64_t kBcastJamEntity = 800000;  // the jammer's stream at each radio (Purpose::kAdversary)
}  // namespace

uint64_t BroadcastNode::ticks(double t_s) const {
  const double local_s = std::fmod((1.0 + drift) * t_s + offset_s, kWrapS);
  return static_cast<uint64_t>(local_s * UWB_DW_TICKS_PER_S) & UWB_DW_TICKS_MASK;
}

uint32_t BroadcastNode::ms(double t_s) const {
  return static_cast<uint32_t>(static_cast<uint64_t>(((1.0 + drift) * t_s + offset_s) * 1e3) & 0xFFFFFFFFu);
}

void broadcast_init(const Scenario& s, int id, BroadcastNode& b) {
  const Params& p = s.prefs;
  const uint64_t e = static_cast<uint64_t>(id);
  Rng clock(p.seed, e, Purpose::kBcastClock);
  // The channel's drift when it is on (the same crystal its TDMA exchanges use), else +-20 ppm.
  b.drift = s.channel ? channel::agent_clock_drift(*s.channel, p.seed, e) : (clock.uniform() * 2.0 - 1.0) * 20e-6;
  b.offset_s = clock.uniform() * kWrapS;
  b.jitter = Rng(p.seed, e, Purpose::kBcastJitter);
  b.noise = Rng(p.seed, e, Purpose::kBcastNoise);
  b.jam = Rng(p.seed, kBcastJamEntity + e, Purpose::kAdversary);
  b.sr = std::make_unique<uwb_sr_t>();
  const uint16_t period = static_cast<uint16_t>(s.bcast_period_ms);
  // A neighbour unheard for four periods is gone (its slot goes to a newcomer only then).
  if (uwb_sr_init(b.sr.get(), static_cast<uint16_t>(id), period, static_cast<uint16_t>(4 * period),
                  s.auth->on ? &s.auth->key : nullptr) != 0)
    throw std::logic_error("uwb_sr_init refused a validated configuration");
  // The plausibility area from the scenario's anchors would be the drone's; the default [-100, 100] m
  // area holds every shipped scenario (conf/large.xml spans +-44 m).
  const double period_s = s.bcast_period_ms * 1e-3;
  b.next_tx_s = period_s * b.jitter.uniform();  // unsynchronised start, somewhere in the first period
}

void broadcast_act(const Scenario& s, BroadcastNode& b, int64_t t, double true_x_m, double true_y_m, const Ekf& ekf) {
  const double t_s = static_cast<double>(t) * s.dt_s;
  if (b.next_tx_s >= t_s + s.dt_s) return;  // not in this tick
  airtime::AirFrame f;
  f.start_s = b.next_tx_s;
  f.end_s = f.start_s + s.airtime_s;  // a frame with fewer entries is shorter; the full length is the worst case
  f.sender = b.sr->my_id;
  f.tick = t;
  f.x_m = true_x_m;
  f.y_m = true_y_m;
  double x = ekf.px(), y = ekf.py(), pxx = ekf.pxx(), pxy = ekf.pxy(), pyy = ekf.pyy();
  const bool lying = s.adversary->lies(static_cast<int>(b.sr->my_id), t);
  if (lying) s.adversary->lie(t, x, y, pxx, pxy, pyy);
  const uwb_sr_state_t me{static_cast<float>(x), static_cast<float>(y), static_cast<float>(pxx), static_cast<float>(pxy),
                          static_cast<float>(pyy)};
  const int len = uwb_sr_build(b.sr.get(), b.ticks(f.start_s), b.ms(t_s), &me, f.bytes.data(), f.bytes.size());
  if (len <= 0) throw std::logic_error("uwb_sr_build failed on a valid state");
  if (lying) {  // a liar lies in what it sends, not to itself: its own ranges keep its estimate of that instant
    uwb_sr_t& sr = *b.sr;
    const unsigned h = (sr.frames - 1u) % UWB_SR_TX_HISTORY;  // the history slot uwb_sr_build just wrote
    sr.tx[h].x_m = static_cast<float>(ekf.px());
    sr.tx[h].y_m = static_cast<float>(ekf.py());
  }
  f.len = static_cast<uint8_t>(len);
  // Every receiver holds the swarm key: the tag is checked once here, not once per receiver (the result
  // is the one uwb_sr_receive would compute at each of them; uwb_sr_receive_opened).
  if (s.auth->on) f.opened.rc = uwb_auth_open(&s.auth->key, f.bytes.data(), f.len, 0u, &f.opened.ctr);
  const airtime::AirFrame& q = f;
  b.outbox.push_back(q);
  const Params& p = s.prefs;
  if (p.bcast_backoff == "adaptive") {  // the firmware's choice of its next instant, in its own clock
    const uint64_t tx = b.ticks(f.start_s);
    const uint64_t guard = static_cast<uint64_t>(s.bcast_guard_s * UWB_DW_TICKS_PER_S);
    const uint64_t next = uwb_sr_next_tx(b.sr.get(), tx, guard, static_cast<uint32_t>(b.jitter.uniform() * 4294967296.0));
    const double delta_local_s = static_cast<double>((next - tx) & UWB_DW_TICKS_MASK) / UWB_DW_TICKS_PER_S;
    b.next_tx_s += delta_local_s / (1.0 + b.drift);
  } else {
    b.next_tx_s += s.bcast_period_ms * 1e-3 + (p.bcast_jitter_ms > 0 ? p.bcast_jitter_ms * 1e-3 * b.jitter.uniform() : 0.0);
  }
}

void broadcast_input(const Scenario& s, BroadcastNode& b, int id, int64_t t, double true_x_m, double true_y_m,
                     const Ekf& est, std::vector<TwrDelivery>& pending, AgentResult& c) {
  if (b.inbox_next >= b.inbox.size() || b.inbox[b.inbox_next].deliver_tick != t) return;
  const uint32_t now_ms = b.ms(static_cast<double>(t) * s.dt_s);
  while (b.inbox_next < b.inbox.size() && b.inbox[b.inbox_next].deliver_tick == t) {
    const BcastRx& f = b.inbox[b.inbox_next++];
    if (s.adversary->jams(f.sender, id, t) && b.jam.uniform() < s.adversary->jam_loss) {
      ++c.twr_no_reply_lost;  // jammed (the summary's twr_lost): the protocol never sees the frame
      continue;
    }
    uwb_sr_range_t r{};
    const int rc = uwb_sr_receive_opened(b.sr.get(), f.frame->bytes.data(), f.frame->len, &f.frame->opened,
                                         b.ticks(f.rx_s), now_ms, &r);
    if (rc < 0) {
      ++b.refused;
      continue;
    }
    if (rc == 0) continue;
    TwrDelivery d{};
    d.deliver_tick = t;
    d.sender = f.sender;
    const Point2 me{true_x_m, true_y_m}, peer{f.frame->x_m, f.frame->y_m};
    d.range_m = r.range_m + (s.channel ? s.channel->twr_error_m(me, peer, b.noise) : twr_noise_law(s.prefs).sample_m(b.noise));
    if (s.errors) d.range_m += s.errors->twr_bias_m(f.sender, id);
    d.range_m = s.adversary->range_m(f.sender, id, t, d.range_m);  // what the DW1000 cannot see
    if (s.bcast_align) {  // the range against the two estimates of its instant (uwb_swarm_ranging.h)
      float ax = 0, ay = 0;
      uwb_sr_anchor_now(&r, static_cast<float>(est.px()), static_cast<float>(est.py()), &ax, &ay);
      d.peer_x_m = ax;
      d.peer_y_m = ay;
    } else {  // the latest frame's estimate
      d.peer_x_m = r.peer.x_m;
      d.peer_y_m = r.peer.y_m;
    }
    d.peer_pxx = r.peer.pxx_m2;
    d.peer_pxy = r.peer.pxy_m2;
    d.peer_pyy = r.peer.pyy_m2;
    ++c.ranges_obtained;
    // The radio gives more ranges than the schemes were built to fuse: every one re-uses the peer's
    // estimate, which the independence assumption counts again (docs/ranging.md). At most
    // bcast_fuse_hz of them reach the filter, round the neighbours (uwb_sr_fuse); the rest are counted.
    if (!uwb_sr_fuse(b.sr.get(), r.peer_id, now_ms, static_cast<float>(s.prefs.bcast_fuse_hz))) {
      ++c.ranges_unfused;
      continue;
    }
    pending.push_back(d);
  }
}

}  // namespace uwbsim
