#include "air_medium.h"

#include <algorithm>
#include <utility>

#include "../channel/channel.h"
#include "uwbsim/geometry.h"

namespace uwbsim::airtime {

namespace {
constexpr double kC = 299792458.0;
}  // namespace

AirMedium::AirMedium(const Scenario& s) : S(s) {
  if (s.channel) {
    loss_.reserve(static_cast<size_t>(s.n_agents()));
    for (int i = 0; i < s.n_agents(); ++i) loss_.emplace_back(s.prefs.seed, static_cast<uint64_t>(i), Purpose::kBcastLoss);
  }
}

void AirMedium::hear(const AirFrame& f, std::vector<AirPort>& ports, std::vector<Rx>& out) {
  const double range = S.prefs.twr_range_m;
  const size_t at = static_cast<size_t>(f.tick - f.tick / S.epoch_ticks * S.epoch_ticks);
  auto consider = [&](int r) {
    if (r == f.sender) return;
    const AgentPub& p = pubs_[static_cast<size_t>(r)][at];
    const double x = p.true_x_m, y = p.true_y_m;
    const double d = distance_m(x - f.x_m, y - f.y_m);
    if (range > 0 && d > range) return;
    out.push_back({r, 0, f.start_s + d / kC, x, y});
  };
  const std::vector<int>* nb = ports[static_cast<size_t>(f.sender)].neighbours;
  if (nb) {
    for (int r : *nb) consider(r);
  } else {
    for (int r = 0; r < static_cast<int>(ports.size()); ++r) consider(r);
  }
}

// Frame g (of epoch e, index i) starts: at each receiver in range, and at its sender (half duplex), it
// overlaps exactly the frames still on air there (every frame swept before g precedes it in (start,
// sender) order, so a frame over by g's start is over for every later one too and leaves the list).
// Only receptions of the decided epoch are marked.
void AirMedium::sweep(const AirFrame& g, Epoch& e, uint32_t i, bool decided, Epoch& dec) {
  auto start = [&](std::vector<OnAir>& o, uint8_t as) {  // drops what is over; marks the rest; what g overlaps
    uint8_t mark = 0;
    size_t w = 0;
    for (size_t q = 0; q < o.size(); ++q) {
      const OnAir a = o[q];
      if (a.end_s <= g.start_s) continue;
      o[w++] = a;
      mark |= a.own ? kOwnOverlap : kOtherOverlap;
      if (a.decided && !a.own) dec.rx[a.rx].overlap |= as;
    }
    o.resize(w);
    return mark;
  };
  for (uint32_t j = e.first[i]; j < e.first[i + 1]; ++j) {
    std::vector<OnAir>& o = on_air_[static_cast<size_t>(e.rx[j].receiver)];
    const uint8_t mark = start(o, kOtherOverlap);
    if (decided) e.rx[j].overlap |= mark;
    o.push_back({g.end_s, j, decided, false});
  }
  std::vector<OnAir>& o = on_air_[static_cast<size_t>(g.sender)];
  start(o, kOwnOverlap);
  o.push_back({g.end_s, 0, false, true});
}

void AirMedium::epoch(int64_t k, std::vector<AirPort>& ports) {
  const size_t n = ports.size();
  Epoch& cur = ep_[static_cast<size_t>(k % 3)];
  Epoch& dec = ep_[static_cast<size_t>((k + 2) % 3)];  // k - 1: decided now
  Epoch& old = ep_[static_cast<size_t>((k + 1) % 3)];  // k - 2: a frame of it may reach into k - 1
  // Frames of epoch k, in (start, sender) order, and who hears each (positions at its tick, in epoch k).
  cur.frames.clear();
  cur.first.clear();
  cur.rx.clear();
  pubs_.resize(n);
  for (size_t r = 0; r < n; ++r) {  // one pass over the agents' radios: their frames out, last epoch's inboxes emptied
    AirPort& p = ports[r];
    pubs_[r] = p.pubs->data();  // one look-up per agent and epoch, not one per frame it may hear
    for (const AirFrame& f : p.node->outbox) cur.frames.push_back(f);
    p.counts->frames_sent += static_cast<int64_t>(p.node->outbox.size());
    p.node->outbox.clear();
    p.node->inbox.clear();
    p.node->inbox_next = 0;
  }
  const auto before = [](const AirFrame& a, const AirFrame& b) {
    return a.start_s != b.start_s ? a.start_s < b.start_s : a.sender < b.sender;
  };
  std::sort(cur.frames.begin(), cur.frames.end(), before);
  for (const AirFrame& f : cur.frames) {
    cur.first.push_back(static_cast<uint32_t>(cur.rx.size()));
    hear(f, ports, cur.rx);
  }
  cur.first.push_back(static_cast<uint32_t>(cur.rx.size()));
  if (dec.frames.empty()) return;
  // Decide epoch k - 1's frames against all frames of epochs k - 2, k - 1 and k, swept in (start, sender)
  // order (ties: the older epoch first). A frame of k - 2 or k that is over before the first of k - 1
  // starts, or starts after the last of k - 1 ends, overlaps none of them and is left out (when every
  // frame lasts longer than nothing; else all are swept).
  double lo = 1e300, hi = -1e300;
  bool proper = true;
  for (const AirFrame& f : dec.frames) {
    lo = std::min(lo, f.start_s);
    hi = std::max(hi, f.end_s);
  }
  for (const Epoch* e : {&old, &dec, &cur})
    for (const AirFrame& f : e->frames) proper = proper && f.end_s > f.start_s;
  order_.clear();
  auto add = [&](uint8_t slot, const Epoch& e, bool all) {
    for (uint32_t i = 0; i < e.frames.size(); ++i)
      if (all || !proper || (e.frames[i].end_s > lo && e.frames[i].start_s < hi)) order_.push_back({slot, i});
  };
  const uint8_t s_old = static_cast<uint8_t>((k + 1) % 3), s_dec = static_cast<uint8_t>((k + 2) % 3),
                s_cur = static_cast<uint8_t>(k % 3);
  add(s_old, old, false);
  const auto mid = static_cast<std::ptrdiff_t>(order_.size());
  add(s_dec, dec, true);
  const auto mid2 = static_cast<std::ptrdiff_t>(order_.size());
  add(s_cur, cur, false);
  const auto key_less = [this](const std::pair<uint8_t, uint32_t>& a, const std::pair<uint8_t, uint32_t>& b) {
    const AirFrame& x = ep_[a.first].frames[a.second];
    const AirFrame& y = ep_[b.first].frames[b.second];
    return x.start_s != y.start_s ? x.start_s < y.start_s : x.sender < y.sender;
  };
  std::inplace_merge(order_.begin(), order_.begin() + mid, order_.begin() + mid2, key_less);
  std::inplace_merge(order_.begin(), order_.begin() + mid2, order_.end(), key_less);
  on_air_.resize(n);
  for (std::vector<OnAir>& o : on_air_) o.clear();
  // dec.rx[].overlap are all 0 here: hear made them so, and the sweep of the call before marked only the
  // receptions of its own decided epoch (k - 2), never those of k - 1.
  for (const auto& [slot, i] : order_) {
    Epoch& e = ep_[slot];
    sweep(e.frames[i], e, i, slot == s_dec, dec);
  }
  // The outcome at each receiver, in (start, sender) order there (its loss stream is drawn in that order).
  const int64_t epoch_ticks = S.epoch_ticks, next_epoch = (k + 1) * epoch_ticks;
  // Counted in tally_ first (one array) and added to the agents' counters once, not one agent's counters
  // touched per reception.
  touched_.clear();
  tally_.assign(n, Tally{});
  for (uint32_t i = 0; i < dec.frames.size(); ++i) {
    const AirFrame& f = dec.frames[i];
    for (uint32_t j = dec.first[i]; j < dec.first[i + 1]; ++j) {
      const Rx& x = dec.rx[j];
      const size_t r = static_cast<size_t>(x.receiver);
      Tally& c = tally_[r];
      if (x.overlap & kOwnOverlap) {
        ++c.half_duplex;
      } else if (x.overlap & kOtherOverlap) {
        ++c.collided;
      } else if (S.channel && S.channel->lost({f.x_m, f.y_m}, {x.rx_x_m, x.rx_y_m}, loss_[r])) {
        ++c.lost;  // SPEC 3.6: lost with distance and obstruction, per frame and receiver
      } else {
        ++c.received;
        if (ports[r].node->inbox.empty()) touched_.push_back(x.receiver);
        ports[r].node->inbox.push_back({std::max(f.tick + 2 * epoch_ticks, next_epoch), f.sender, x.rx_s, &f});
      }
    }
  }
  for (size_t r = 0; r < n; ++r) {
    const Tally& t = tally_[r];
    if (t.half_duplex + t.collided + t.lost + t.received == 0) continue;
    AgentResult& c = *ports[r].counts;
    c.frames_half_duplex += t.half_duplex;
    c.frames_collided += t.collided;
    c.frames_lost += t.lost;
    c.frames_received += t.received;
  }
  const auto by_tick = [](const BcastRx& a, const BcastRx& b) {
    return a.deliver_tick != b.deliver_tick ? a.deliver_tick < b.deliver_tick : a.sender < b.sender;
  };
  for (int r : touched_) {
    auto& in = ports[static_cast<size_t>(r)].node->inbox;
    if (!std::is_sorted(in.begin(), in.end(), by_tick)) std::stable_sort(in.begin(), in.end(), by_tick);
  }
}

}  // namespace uwbsim::airtime
