#include "air_medium.h"

#include <algorithm>
#include <stdexcept>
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

void AirMedium::feed(std::vector<AirPort>& ports) {
  const size_t n = ports.size();
  pos_.assign(static_cast<size_t>(S.epoch_ticks) * n, Point2{});
  for (size_t r = 0; r < n; ++r) {
    ports[r].node->air_pos = pos_.data() + r;
    ports[r].node->air_stride = n;
  }
}

void AirMedium::hear(const AirFrame& f, std::vector<AirPort>& ports, Epoch& e) {
  const double range = S.prefs.twr_range_m;
  const size_t n = ports.size();
  const Point2* at = pos_.data() + static_cast<size_t>(f.tick - f.tick / S.epoch_ticks * S.epoch_ticks) * n;
  const bool channel = S.channel != nullptr;
  const std::vector<int>* nb = ports[static_cast<size_t>(f.sender)].neighbours;
  // Room for every candidate, written through pointers and cut to those in range after.
  const size_t base = e.rx.size(), most = nb ? nb->size() : n;
  e.rx.resize(base + most);
  e.rx_s.resize(base + most);
  if (channel) e.rx_at.resize(base + most);
  uint32_t* rx = e.rx.data() + base;
  double* rx_s = e.rx_s.data() + base;
  Point2* rx_at = channel ? e.rx_at.data() + base : nullptr;
  size_t c = 0;
  auto consider = [&](int r) {
    if (r == f.sender) return;
    const Point2 p = at[static_cast<size_t>(r)];
    const double d = distance_m(p.x_m - f.x_m, p.y_m - f.y_m);
    if (range > 0 && d > range) return;
    rx[c] = static_cast<uint32_t>(r);
    rx_s[c] = f.start_s + d / kC;
    if (rx_at) rx_at[c] = p;
    ++c;
  };
  if (nb) {
    for (int r : *nb) consider(r);
  } else {
    for (int r = 0; r < static_cast<int>(n); ++r) consider(r);
  }
  e.rx.resize(base + c);
  e.rx_s.resize(base + c);
  if (channel) e.rx_at.resize(base + c);
}

void AirMedium::epoch(int64_t k, std::vector<AirPort>& ports) {
  const size_t n = ports.size();
  const size_t epoch_ticks = static_cast<size_t>(S.epoch_ticks);
  Epoch& cur = ep_[static_cast<size_t>(k % 3)];
  Epoch& dec = ep_[static_cast<size_t>((k + 2) % 3)];  // k - 1: decided now
  Epoch& old = ep_[static_cast<size_t>((k + 1) % 3)];  // k - 2: a frame of it may reach into k - 1
  // One pass over the agents' radios (their state is cold at 1,024 agents: fetched a few agents ahead):
  // the frames' keys, last epoch's inboxes emptied (the positions of the epoch's ticks are in pos_ already:
  // feed). Then the frames of epoch k in (start, sender) order (sorted by key, copied once
  // from the outboxes), and who hears each (positions at its tick, in epoch k).
  keys_.clear();
  if (pos_.size() != epoch_ticks * n) throw std::logic_error("AirMedium::epoch before feed");
  constexpr size_t kAhead = 16;
  const auto fetch = [](const void* p, size_t bytes) {
    for (size_t o = 0; o < bytes; o += 64) __builtin_prefetch(static_cast<const char*>(p) + o);
  };
  for (size_t r = 0; r < n; ++r) {
    if (r + kAhead < n) {  // the radio and its counters first; its outbox next
      const AirPort& a = ports[r + kAhead];
      fetch(a.node, sizeof(BroadcastNode));
      __builtin_prefetch(a.counts);
    }
    if (r + kAhead / 2 < n) {
      const AirPort& a = ports[r + kAhead / 2];
      fetch(a.node->outbox.data(), a.node->outbox.size() * sizeof(AirFrame));
    }
    AirPort& p = ports[r];
    const std::vector<AirFrame>& out = p.node->outbox;
    for (size_t q = 0; q < out.size(); ++q)
      keys_.push_back({out[q].start_s, out[q].sender, static_cast<uint32_t>(r), static_cast<uint32_t>(q)});
    p.counts->frames_sent += static_cast<int64_t>(out.size());
    p.node->inbox.clear();
    p.node->inbox_next = 0;
  }
  std::sort(keys_.begin(), keys_.end(), [](const Key& a, const Key& b) {
    return a.start_s != b.start_s ? a.start_s < b.start_s : a.sender < b.sender;
  });
  cur.frames.clear();
  cur.frames.reserve(keys_.size());
  for (const Key& q : keys_) cur.frames.push_back(ports[q.agent].node->outbox[q.index]);
  for (const Key& q : keys_) ports[q.agent].node->outbox.clear();
  cur.first.clear();
  cur.rx.clear();
  cur.rx_s.clear();
  cur.rx_at.clear();
  const size_t nf = cur.frames.size();
  for (size_t i = 0; i < nf; ++i) {
    // The senders' neighbour lists are cold at 1,024 agents: the list's vector two frames ahead, its ids
    // one frame ahead.
    if (i + 2 < nf) __builtin_prefetch(ports[static_cast<size_t>(cur.frames[i + 2].sender)].neighbours);
    if (i + 1 < nf) {
      if (const std::vector<int>* nb = ports[static_cast<size_t>(cur.frames[i + 1].sender)].neighbours)
        fetch(nb->data(), nb->size() * sizeof(int));
    }
    cur.first.push_back(static_cast<uint32_t>(cur.rx.size()));
    hear(cur.frames[i], ports, cur);
  }
  cur.first.push_back(static_cast<uint32_t>(cur.rx.size()));
  cur.overlap.assign(cur.rx.size(), 0);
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
  auto add = [&](Epoch& e, bool decided) {
    for (uint32_t i = 0; i < e.frames.size(); ++i) {
      const AirFrame& f = e.frames[i];
      if (decided || !proper || (f.end_s > lo && f.start_s < hi))
        order_.push_back({f.start_s, f.end_s, f.sender, e.rx.data() + e.first[i], e.first[i + 1] - e.first[i],
                          decided ? e.overlap.data() + e.first[i] : nullptr});
    }
  };
  add(old, false);
  const auto mid = static_cast<std::ptrdiff_t>(order_.size());
  add(dec, true);
  const auto mid2 = static_cast<std::ptrdiff_t>(order_.size());
  add(cur, false);
  const auto key_less = [](const SweepFrame& x, const SweepFrame& y) {
    return x.start_s != y.start_s ? x.start_s < y.start_s : x.sender < y.sender;
  };
  std::inplace_merge(order_.begin(), order_.begin() + mid, order_.begin() + mid2, key_less);
  std::inplace_merge(order_.begin(), order_.begin() + mid2, order_.end(), key_less);
  // dec.overlap[] are all 0 here (set so when epoch k - 1 was heard; the sweep marks the decided epoch's only).
  sweep_.run(order_, n);
  // The outcome at each receiver, in (start, sender) order there (its loss stream is drawn in that order).
  const int64_t next_epoch = (k + 1) * S.epoch_ticks;
  // Counted in tally_ first (one array) and added to the agents' counters once, not one agent's counters
  // touched per reception.
  tally_.assign(n, Tally{});
  Tally* tally = tally_.data();
  const uint32_t* first = dec.first.data();
  const uint32_t* rx = dec.rx.data();
  const uint8_t* overlap = dec.overlap.data();
  // By the marks: own overlap (half duplex) 0, other overlap (collided) 1, none (clear) 2.
  static constexpr uint8_t kOutcome[4] = {2, 0, 1, 0};
  received_.clear();
  for (uint32_t i = 0; i < dec.frames.size(); ++i) {
    const AirFrame& f = dec.frames[i];
    for (uint32_t j = first[i]; j < first[i + 1]; ++j) {
      const size_t r = rx[j];
      const uint8_t o = kOutcome[overlap[j] & 3u];
      ++tally[r].by_outcome[o];
      if (o != 2) continue;
      if (S.channel && S.channel->lost({f.x_m, f.y_m}, dec.rx_at[j], loss_[r]))
        ++tally[r].lost;  // SPEC 3.6: lost with distance and obstruction, per frame and receiver
      else
        received_.push_back({static_cast<uint32_t>(r), i, j});
    }
  }
  // The received frames grouped by receiver (in the order above within each), then each receiver's
  // inbox filled at once, the agents in id order (their radios fetched some agents ahead), and its
  // counters given the epoch's tallies.
  inbox_at_.resize(n + 1);
  inbox_at_[0] = 0;
  for (size_t r = 0; r < n; ++r)
    inbox_at_[r + 1] = inbox_at_[r] + static_cast<uint32_t>(tally[r].by_outcome[2] - tally[r].lost);
  staged_.resize(received_.size());
  for (const Received& q : received_) {
    const AirFrame& f = dec.frames[q.frame];
    staged_[inbox_at_[q.receiver]++] = {std::max(f.tick + 2 * S.epoch_ticks, next_epoch), f.sender, dec.rx_s[q.rx], &f};
  }
  const auto by_tick = [](const BcastRx& a, const BcastRx& b) {
    return a.deliver_tick != b.deliver_tick ? a.deliver_tick < b.deliver_tick : a.sender < b.sender;
  };
  uint32_t from = 0;  // inbox_at_[r] is now where receiver r's frames end
  for (size_t r = 0; r < n; ++r) {
    if (r + 16 < n) {
      fetch(ports[r + 16].node, sizeof(BroadcastNode));
      __builtin_prefetch(ports[r + 16].counts);
    }
    if (r + 8 < n && ports[r + 8].node->inbox.capacity() > 0) __builtin_prefetch(ports[r + 8].node->inbox.data(), 1);
    const Tally& t = tally[r];
    if (t.by_outcome[0] + t.by_outcome[1] + t.by_outcome[2] == 0) continue;
    AgentResult& c = *ports[r].counts;
    c.frames_half_duplex += t.by_outcome[0];
    c.frames_collided += t.by_outcome[1];
    c.frames_lost += t.lost;
    c.frames_received += t.by_outcome[2] - t.lost;
    const uint32_t to = inbox_at_[r];
    if (to == from) continue;
    std::vector<BcastRx>& in = ports[r].node->inbox;
    in.assign(staged_.begin() + from, staged_.begin() + to);
    from = to;
    if (std::is_sorted(in.begin(), in.end(), by_tick)) continue;
    if (in.size() > 64) {
      std::stable_sort(in.begin(), in.end(), by_tick);
      continue;
    }
    for (size_t q = 1; q < in.size(); ++q) {  // nearly sorted and short: insertion, which keeps ties in place
      const BcastRx v = in[q];
      size_t u = q;
      for (; u > 0 && by_tick(v, in[u - 1]); --u) in[u] = in[u - 1];
      in[u] = v;
    }
  }
}

}  // namespace uwbsim::airtime
