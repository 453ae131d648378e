#include "twr_measurement.h"

#include <algorithm>

#include "../adversary/adversary.h"
#include "channel/channel.h"
#include "channel/clock_drift.h"
#include "../errors/persistent_errors.h"
#include "peer_link.h"
#include "twr_noise.h"
#include "uwbsim/geometry.h"

namespace uwbsim {
namespace {
constexpr uint64_t kDynamicAnchorEntity = 1000;  // dynamic anchor j's streams use entity 1000 + j
}  // namespace

DynamicAnchor::DynamicAnchor(const Scenario& s, int id)
    : id_(id),
      noise_(s.prefs.seed, kDynamicAnchorEntity + static_cast<uint64_t>(id), Purpose::kTwrNoise),
      channel_error_(s.prefs.seed, kDynamicAnchorEntity + static_cast<uint64_t>(id), Purpose::kChannelTwr),
      channel_loss_(s.prefs.seed, kDynamicAnchorEntity + static_cast<uint64_t>(id), Purpose::kChannelLoss),
      jam_(s.prefs.seed, kDynamicAnchorEntity + static_cast<uint64_t>(id), Purpose::kAdversary) {}

TwrRefusal DynamicAnchor::answer(const Scenario& s, const TwrRequest& r, const AgentPub& pub, int neighbours,
                                 TwrDelivery& out, PeerRx* rx, PeerFrame* on_air) {
  const Params& p = s.prefs;
  // Token bucket for budget/|neighbourhood| packets per second: it holds one second of budget,
  // so no one-second window carries more than the budget plus the bucket's start.
  const double rate_per_tick = p.radio_budget_pps / neighbours / p.sim_hz;
  const double bucket = std::max(1.0, rate_per_tick * p.sim_hz);
  tokens_ = std::min(bucket, tokens_ + rate_per_tick * static_cast<double>(r.tick - last_tick_));
  last_tick_ = r.tick;
  if (tokens_ < 1.0) return TwrRefusal::kBudget;
  const double dist = distance_m(r.true_x_m - pub.true_x_m, r.true_y_m - pub.true_y_m);
  if (p.twr_range_m > 0 && dist > p.twr_range_m) return TwrRefusal::kOutOfRange;
  tokens_ -= 1.0;
  out.deliver_tick = r.tick + s.twr_latency_ticks;
  out.sender = id_;
  if (s.channel) {
    // SPEC 3.6: the exchange may be lost (it spent the responder's budget); DS-TWR with both
    // radios' drifting clocks, plus the LOS/NLOS error of the link.
    const Point2 a{r.true_x_m, r.true_y_m}, b{pub.true_x_m, pub.true_y_m};
    if (s.channel->lost(a, b, channel_loss_)) return TwrRefusal::kLost;
    const uint64_t seed = p.seed;
    const double ea = channel::agent_clock_drift(*s.channel, seed, static_cast<uint64_t>(r.from));
    const double eb = channel::agent_clock_drift(*s.channel, seed, static_cast<uint64_t>(id_));
    out.range_m = channel::ds_twr_range_m(dist, ea, eb, channel::kReplyDelayS, channel::kReplyDelayS) +
                  (s.channel->settings().placements ? s.channel->twr_error_placement_m(a, b, r.from, id_, channel_error_)
                                                    : s.channel->twr_error_m(a, b, channel_error_));
  } else {
    out.range_m = dist + twr_noise_law(p).sample_m(noise_);
  }
  if (s.errors) out.range_m += s.errors->twr_bias_m(r.from, id_);  // issue 20: the radios' antenna delays
  const AdversarySettings& adv = *s.adversary;  // issue 24: nothing changes with adversary = off
  if (adv.jams(r.from, id_, r.tick) && jam_.uniform() < adv.jam_loss) return TwrRefusal::kLost;
  out.range_m = adv.range_m(r.from, id_, r.tick, out.range_m);
  // The ids are the message's 8-bit address fields; the simulator delivers by index, so they wrap
  // harmlessly for swarms above 256.
  PeerState peer{};
  if (r.pairwise) return TwrRefusal::kNone;  // the pairwise exchange carries its own v2 frames (SPEC 5.2)
  PeerState sent{pub.est_x_m, pub.est_y_m, pub.pxx, pub.pxy, pub.pyy};
  if (adv.lies(id_, r.tick)) adv.lie(r.tick, sent.x_m, sent.y_m, sent.pxx, sent.pxy, sent.pyy);
  PeerFrame frame;
  PeerRx fresh;
  const PeerAuth& auth = *s.auth;
  if (!peer_link_seal(auth, static_cast<uint8_t>(id_ & 0xFF), static_cast<uint8_t>(r.from & 0xFF), seq_++,
                      s.scheme->peer_covariance, sent, auth.on ? uwb_auth_tx_next(&tx_) : 0, r.ctr, frame) ||
      peer_link_open(auth, frame, id_, r.ctr, rx ? *rx : fresh, peer) != PeerOpen::kOk)
    return TwrRefusal::kLink;
  if (on_air) *on_air = frame;
  out.peer_x_m = peer.x_m;
  out.peer_y_m = peer.y_m;
  out.peer_pxx = peer.pxx;
  out.peer_pxy = peer.pxy;
  out.peer_pyy = peer.pyy;
  return TwrRefusal::kNone;
}

TwrScheduler::TwrScheduler(const Scenario& s, int id) : id_(id), n_(s.n_agents()), period_ticks_(s.twr_period_ticks) {
  next_tick_ = period_ticks_ * (static_cast<double>(id) / n_);  // spread the agents over one period
  rr_next_ = (id + 1) % n_;
}

bool TwrScheduler::due(int64_t t, const std::vector<int>& neighbours, bool all, int& to) {
  if (static_cast<double>(t) < next_tick_) return false;
  next_tick_ += period_ticks_;
  return pick(neighbours, all, to);
}

bool TwrScheduler::pass_on(const std::vector<int>& neighbours, bool all, int& to) {
  const int was = to;
  return pick(neighbours, all, to) && to != was;
}

bool TwrScheduler::pick(const std::vector<int>& neighbours, bool all, int& to) {
  if (all) {
    to = rr_next_;
    rr_next_ = (rr_next_ + 1) % n_;
    if (rr_next_ == id_) rr_next_ = (rr_next_ + 1) % n_;
    return true;
  }
  // Round-robin over the peers heard: the first neighbour at or after rr_next_, cyclically.
  if (neighbours.empty()) return false;
  auto it = std::lower_bound(neighbours.begin(), neighbours.end(), rr_next_);
  if (it == neighbours.end()) it = neighbours.begin();
  to = *it;
  rr_next_ = (to + 1) % n_;
  if (rr_next_ == id_) rr_next_ = (rr_next_ + 1) % n_;
  return true;
}

}  // namespace uwbsim
