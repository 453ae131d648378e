#include "air_medium.h"

#include <algorithm>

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

void AirMedium::hear(const AirFrame& f, uint32_t index, std::vector<AirPort>& ports, std::vector<Heard>& out) {
  out.push_back({f.sender, f.sender, f.start_s, f.end_s, f.start_s, f.x_m, f.y_m, index, true, false});  // half duplex: its own TX
  const double range = S.prefs.twr_range_m;
  auto consider = [&](int r) {
    if (r == f.sender) return;
    double x = 0, y = 0;
    ports[static_cast<size_t>(r)].position(f.tick, x, y);
    const double d = distance_m(x - f.x_m, y - f.y_m);
    if (range > 0 && d > range) return;
    out.push_back({r, f.sender, f.start_s, f.end_s, f.start_s + d / kC, x, y, index, false, false});
  };
  const std::vector<int>* nb = ports[static_cast<size_t>(f.sender)].neighbours;
  if (nb) {
    for (int r : *nb) consider(r);
  } else {
    for (int r = 0; r < static_cast<int>(ports.size()); ++r) consider(r);
  }
}

void AirMedium::epoch(int64_t k, std::vector<AirPort>& ports) {
  // Frames of epoch k, in (start, sender) order.
  cur_.clear();
  cur_heard_.clear();
  for (AirPort& p : ports) {
    for (const AirFrame& f : p.node->outbox) cur_.push_back(f);
    p.counts->frames_sent += static_cast<int64_t>(p.node->outbox.size());
    p.node->outbox.clear();
  }
  std::sort(cur_.begin(), cur_.end(), [](const AirFrame& a, const AirFrame& b) {
    return a.start_s != b.start_s ? a.start_s < b.start_s : a.sender < b.sender;
  });
  for (uint32_t i = 0; i < cur_.size(); ++i) hear(cur_[i], i, ports, cur_heard_);
  for (AirPort& p : ports) {
    p.node->inbox.clear();
    p.node->inbox_next = 0;
  }
  // Decide epoch k - 1's frames at every receiver against all it heard in epochs k - 1 and k.
  all_.clear();
  all_.insert(all_.end(), old_heard_.begin(), old_heard_.end());  // a frame of k - 2 may reach into k - 1
  for (Heard h : prev_heard_) {
    h.older = true;
    all_.push_back(h);
  }
  all_.insert(all_.end(), cur_heard_.begin(), cur_heard_.end());
  std::sort(all_.begin(), all_.end(), [](const Heard& a, const Heard& b) {
    if (a.receiver != b.receiver) return a.receiver < b.receiver;
    if (a.start_s != b.start_s) return a.start_s < b.start_s;
    return a.sender < b.sender;
  });
  const int64_t epoch_ticks = S.epoch_ticks, next_epoch = (k + 1) * epoch_ticks;
  for (size_t g = 0; g < all_.size();) {
    size_t e = g;
    while (e < all_.size() && all_[e].receiver == all_[g].receiver) ++e;
    const int r = all_[g].receiver;
    AgentResult& c = *ports[static_cast<size_t>(r)].counts;
    double end_other = -1e300, end_own = -1e300;  // latest end of the frames before, by kind
    for (size_t i = g; i < e; ++i) {
      const Heard& h = all_[i];
      if (h.older && !h.own) {
        bool own_overlap = end_own > h.start_s, other_overlap = end_other > h.start_s;
        for (size_t j = i + 1; j < e && all_[j].start_s < h.end_s; ++j) (all_[j].own ? own_overlap : other_overlap) = true;
        if (own_overlap) {
          ++c.frames_half_duplex;
        } else if (other_overlap) {
          ++c.frames_collided;
        } else {
          const AirFrame& f = prev_[h.frame];
          // SPEC 3.6: lost with distance and obstruction, per frame and receiver.
          const bool lost = S.channel && S.channel->lost({f.x_m, f.y_m}, {h.rx_x_m, h.rx_y_m}, loss_[static_cast<size_t>(r)]);
          if (lost) {
            ++c.frames_lost;
          } else {
            ++c.frames_received;
            BcastRx rx;
            rx.deliver_tick = std::max(f.tick + 2 * epoch_ticks, next_epoch);
            rx.sender = f.sender;
            rx.rx_s = h.rx_s;
            rx.sender_x_m = f.x_m;
            rx.sender_y_m = f.y_m;
            rx.bytes = f.bytes;
            rx.len = f.len;
            ports[static_cast<size_t>(r)].node->inbox.push_back(rx);
          }
        }
      }
      (h.own ? end_own : end_other) = std::max(h.own ? end_own : end_other, h.end_s);
    }
    g = e;
  }
  for (AirPort& p : ports) {
    auto& in = p.node->inbox;
    std::stable_sort(in.begin(), in.end(), [](const BcastRx& a, const BcastRx& b) {
      return a.deliver_tick != b.deliver_tick ? a.deliver_tick < b.deliver_tick : a.sender < b.sender;
    });
  }
  prev_.swap(cur_);
  old_heard_.swap(prev_heard_);
  for (Heard& h : old_heard_) h.older = false;
  prev_heard_.swap(cur_heard_);
}

}  // namespace uwbsim::airtime
