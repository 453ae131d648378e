#include "world.h"

#include <algorithm>
#include <cmath>

#include "../adversary/adversary.h"
#include "uwbsim/error.h"
#include "uwbsim/geometry.h"

namespace uwbsim {
namespace {

// Every enabled static anchor's packets with ticks in epoch k, merged in (tick, anchor) order.
void static_packets(World& w, int64_t k) {
  const Scenario& s = w.S;
  w.packets.clear();
  const int64_t t0 = k * s.epoch_ticks, t1 = std::min(t0 + s.epoch_ticks, s.total_ticks);
  if (t0 >= t1) return;
  for (int j = 0; j < s.n_anchors(); ++j) tdoa_anchor_packets(s, j, t0, t1, w.packets, w.tdma[static_cast<size_t>(j)]);
  std::sort(w.packets.begin(), w.packets.end(), [](const AnchorPacket& x, const AnchorPacket& y) {
    return x.tick != y.tick ? x.tick < y.tick : x.anchor < y.anchor;
  });
}

// Range-limited ranging: who hears whom at the end of the epoch, from the true positions, through a
// spatial hash with cells of the range limit (O(n) for a bounded density). The agents are laid out by
// bucket (ascending id within one) with their cells and positions, so a candidate costs one read of that
// array, and each of the nine cells around an agent gives its neighbours in ascending id: the list is
// those runs merged, not sorted.
void refresh_neighbours(World& w) {
  const Scenario& s = w.S;
  const int n = s.n_agents();
  const double r = s.prefs.twr_range_m;
  size_t buckets = 1;
  while (buckets < 2 * static_cast<size_t>(n)) buckets <<= 1;
  auto hash_cell = [buckets](int64_t cx, int64_t cy) {
    return static_cast<size_t>((static_cast<uint64_t>(cx) * 0x9E3779B97F4A7C15ULL) ^
                               (static_cast<uint64_t>(cy) * 0xC2B2AE3D27D4EB4FULL)) &
           (buckets - 1);
  };
  std::vector<World::GridAgent>& cell = w.grid_agent;  // per agent (its cell and position), then by bucket
  std::vector<World::GridAgent>& by = w.grid_sorted;
  cell.resize(static_cast<size_t>(n));
  by.resize(static_cast<size_t>(n));
  w.grid_start.assign(buckets + 1, 0);
  std::vector<uint32_t>& start = w.grid_start;
  std::vector<uint32_t>& bucket = w.grid_bucket;
  bucket.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Kinematics& k = w.agents[static_cast<size_t>(i)].vehicle->kin();
    const int64_t cx = static_cast<int64_t>(std::floor(k.x_m / r)), cy = static_cast<int64_t>(std::floor(k.y_m / r));
    cell[static_cast<size_t>(i)] = {cx, cy, k.x_m, k.y_m, i};
    const size_t h = hash_cell(cx, cy);
    bucket[static_cast<size_t>(i)] = static_cast<uint32_t>(h);
    ++start[h + 1];
  }
  for (size_t h = 0; h < buckets; ++h) start[h + 1] += start[h];
  {
    std::vector<uint32_t>& fill = w.grid_fill;
    fill.assign(start.begin(), start.end() - 1);
    for (size_t i = 0; i < static_cast<size_t>(n); ++i) by[fill[bucket[i]]++] = cell[i];
  }
  std::vector<int>& scratch = w.grid_scratch;
  for (int i = 0; i < n; ++i) {
    AgentSim& a = w.agents[static_cast<size_t>(i)];
    const World::GridAgent me = cell[static_cast<size_t>(i)];
    std::vector<int>& nb = a.neighbours;
    nb.clear();
    size_t runs[10];
    int n_runs = 0;
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy) {
        const int64_t cx = me.cx + dx, cy = me.cy + dy;
        const size_t h = hash_cell(cx, cy);
        const size_t from = nb.size();
        for (uint32_t q = start[h]; q < start[h + 1]; ++q) {
          const World::GridAgent& o = by[q];
          if (o.id == i || o.cx != cx || o.cy != cy) continue;
          if (distance_m(me.x_m - o.x_m, me.y_m - o.y_m) <= r) nb.push_back(o.id);
        }
        if (nb.size() > from) runs[n_runs++] = from;
      }
    runs[n_runs] = nb.size();
    // Merge the ascending runs pairwise until one is left.
    while (n_runs > 1) {
      scratch.resize(nb.size());
      int m = 0;
      for (int q = 0; q < n_runs; q += 2) {
        const size_t b0 = runs[q], b1 = runs[std::min(q + 1, n_runs)], b2 = runs[std::min(q + 2, n_runs)];
        std::merge(nb.begin() + static_cast<std::ptrdiff_t>(b0), nb.begin() + static_cast<std::ptrdiff_t>(b1),
                   nb.begin() + static_cast<std::ptrdiff_t>(b1), nb.begin() + static_cast<std::ptrdiff_t>(b2),
                   scratch.begin() + static_cast<std::ptrdiff_t>(b0));
        runs[m++] = b0;
      }
      runs[m] = nb.size();
      n_runs = m;
      nb.swap(scratch);
    }
    w.neighbour_count[static_cast<size_t>(i)] = static_cast<int>(nb.size()) + 1;
  }
}

void answer_buckets(World& w, int64_t k, size_t total);
void inject_frames(World& w, int64_t k);
void inject_reports(World& w, int64_t k);

// A frame refused by an agent's radio, counted by the reason (a bad tag or a frame that does not decode:
// forged; a counter seen or too old: replayed).
void count_drop(AgentSim& a, PeerOpen o) {
  if (o == PeerOpen::kReplayed)
    ++a.totals.counts.frames_replayed_dropped;
  else
    ++a.totals.counts.frames_forged_dropped;
}

// The responder's radio opens a pairwise request (peer_auth = on, as deck B's engine): REQ_A answers
// nothing, REQ_B is bound to REQ_A; each is checked (window, then tag), and the sender's window moves
// only when both open. On success the lengths are the bodies'. Auth off: nothing to check.
PeerOpen open_request(const PeerAuth& auth, PeerRx& rx, TwrRequest& r) {
  uint32_t ca = 0, cb = 0;
  const uint32_t said_a = uwb_auth_peek_ctr(r.pw_frame_a.data(), r.pw_len_a);
  const PeerOpen a = peer_link_open_bytes(auth, r.pw_frame_a.data(), r.pw_len_a, r.from, 0, rx, ca);
  const PeerOpen b =
      peer_link_open_bytes(auth, r.pw_frame_b.data(), r.pw_len_b, r.from, a == PeerOpen::kOk ? ca : said_a, rx, cb);
  if (a != PeerOpen::kOk) return a;
  if (b != PeerOpen::kOk) return b;
  peer_link_accept(auth, rx, r.from, ca);
  peer_link_accept(auth, rx, r.from, cb);
  return PeerOpen::kOk;
}

// What agent j broadcast last (the bystander's view of the swarm).
void last_broadcast(const World& w, int j, double& x, double& y) {
  const AgentSim& a = w.agents[static_cast<size_t>(j)];
  x = a.pubs.empty() ? a.estimate().px() : a.pubs.back().est_x_m;
  y = a.pubs.empty() ? a.estimate().py() : a.pubs.back().est_y_m;
}

// Counts a refusal against the requester, or puts the reply into its inbox.
void deliver(World& w, const TwrRequest& r, const TwrDelivery& d, TwrRefusal why, const PeerFrame* frame) {
  AgentSim& from = w.agents[static_cast<size_t>(r.from)];
  switch (why) {
    case TwrRefusal::kNone:
      if (from.inbox.empty()) w.touched.push_back(r.from);
      from.inbox.push_back(d);
      if (frame) w.bystander->overhear(w.S, r.from, d, *frame);
      break;
    case TwrRefusal::kBudget: ++from.totals.counts.twr_no_reply_budget; break;
    case TwrRefusal::kOutOfRange: ++from.totals.counts.twr_no_reply_range; break;
    case TwrRefusal::kLink: ++from.totals.counts.twr_no_reply_range; break;
    case TwrRefusal::kLost: ++from.totals.counts.twr_no_reply_lost; break;
    case TwrRefusal::kExcluded: break;  // counted by the responder (twr_excluded)
  }
}

// The dynamic anchors answer epoch k's requests: bucketed by target once (O(n + requests)), each
// bucket in (tick, requester) order so every anchor consumes its noise stream deterministically.
void answer_requests(World& w, int64_t k) {
  const int n = w.S.n_agents();
  w.bucket_start.assign(static_cast<size_t>(n) + 1, 0);
  size_t total = 0;
  for (const AgentSim& a : w.agents) {
    for (const TwrRequest& r : a.requests) ++w.bucket_start[static_cast<size_t>(r.to) + 1];
    total += a.requests.size();
  }
  w.touched.clear();
  w.exchanges.clear();
  if (total > 0) answer_buckets(w, k, total);
}

// Every request of epoch k answered by its target, in (target, tick, requester) order.
void answer_buckets(World& w, int64_t k, size_t total) {
  const Scenario& s = w.S;
  const int n = s.n_agents();
  const int64_t t0 = k * s.epoch_ticks;
  for (int j = 0; j < n; ++j) w.bucket_start[static_cast<size_t>(j) + 1] += w.bucket_start[static_cast<size_t>(j)];
  w.bucket_fill.assign(w.bucket_start.begin(), w.bucket_start.end() - 1);
  w.bucketed.resize(total);
  for (const AgentSim& a : w.agents)  // requesters in id order, each in tick order
    for (const TwrRequest& r : a.requests) w.bucketed[static_cast<size_t>(w.bucket_fill[static_cast<size_t>(r.to)]++)] = r;
  for (int j = 0; j < n; ++j) {
    const auto b = w.bucketed.begin() + w.bucket_start[static_cast<size_t>(j)];
    const auto e = w.bucketed.begin() + w.bucket_start[static_cast<size_t>(j) + 1];
    if (b == e) continue;
    std::stable_sort(b, e, [](const TwrRequest& x, const TwrRequest& y) { return x.tick < y.tick; });
    const AgentSim& target = w.agents[static_cast<size_t>(j)];
    const int neighbourhood = w.neighbour_count[static_cast<size_t>(j)];
    for (auto it = b; it != e; ++it) {
      const TwrRequest& r = *it;
      TwrDelivery d{};
      PeerFrame frame;
      AgentSim& from = w.agents[static_cast<size_t>(r.from)];
      const TwrRefusal why = w.dyn[static_cast<size_t>(j)].answer(
          s, r, target.pubs[static_cast<size_t>(r.tick - t0)], neighbourhood, d, &from.rx, w.bystander ? &frame : nullptr);
      if (r.pairwise)  // the responder's half is its estimator's, in the estimate stage (step.cpp); the report rides in d
        w.exchanges.push_back({r, d, why});
      else
        deliver(w, r, d, why, w.bystander ? &frame : nullptr);
    }
  }
}

// adversary = replay | forge: the bystander's frames of epoch k + 1, opened by their victims like any
// Final (src/radio/peer_link.h): what opens is delivered, what is refused is counted.
void inject_frames(World& w, int64_t k) {
  const Scenario& s = w.S;
  const int64_t t0 = (k + 1) * s.epoch_ticks, t1 = t0 + s.epoch_ticks;
  auto estimate = [&w](int j, double& x, double& y) { last_broadcast(w, j, x, y); };
  auto emit = [&w, &s](int victim, const TwrDelivery& sent, const PeerFrame& frame) {
    AgentSim& v = w.agents[static_cast<size_t>(victim)];
    ++v.totals.counts.frames_injected;
    TwrDelivery d = sent;
    PeerState st{};
    // Checked against the victim's latest request: the one a reply would answer.
    const PeerOpen o = peer_link_open(*s.auth, frame, d.sender, v.request_ctr, v.rx, st);
    if (o == PeerOpen::kReplayed) {
      ++v.totals.counts.frames_replayed_dropped;
      return;
    }
    if (o != PeerOpen::kOk) {  // a bad tag (or a frame that does not decode)
      ++v.totals.counts.frames_forged_dropped;
      return;
    }
    d.peer_x_m = st.x_m;
    d.peer_y_m = st.y_m;
    d.peer_pxx = st.pxx;
    d.peer_pxy = st.pxy;
    d.peer_pyy = st.pyy;
    if (v.inbox.empty()) w.touched.push_back(victim);
    v.inbox.push_back(d);
  };
  w.bystander->inject(s, t0, t1, estimate, emit);
}

// Pairwise, adversary = replay | forge: the bystander's Reports into its victims' live exchanges, epoch
// k + 1, opened by the victims' radios against the REQ_B they answer.
void inject_reports(World& w, int64_t k) {
  const Scenario& s = w.S;
  const int64_t t0 = (k + 1) * s.epoch_ticks, t1 = t0 + s.epoch_ticks;
  auto estimate = [&w](int j, double& x, double& y) { last_broadcast(w, j, x, y); };
  auto emit = [&w, &s](int victim, const TwrDelivery& sent, uint32_t reply_to) {
    AgentSim& v = w.agents[static_cast<size_t>(victim)];
    ++v.totals.counts.frames_injected;
    TwrDelivery d = sent;
    uint32_t ctr = 0;
    const PeerOpen o = peer_link_open_bytes(*s.auth, d.pw_report.data(), d.pw_report_len, d.sender, reply_to, v.rx, ctr);
    if (o != PeerOpen::kOk) {
      count_drop(v, o);
      return;
    }
    peer_link_accept(*s.auth, v.rx, d.sender, ctr);
    if (v.inbox.empty()) w.touched.push_back(victim);
    v.inbox.push_back(d);
  };
  w.bystander->inject_reports(s, t0, t1, estimate, emit);
}

}  // namespace

std::unique_ptr<World> make_world(const Scenario& s, bool logging) {
  auto w = std::make_unique<World>(s);
  const int n = s.n_agents();
  w->input.logging = logging;
  w->input.packets = &w->packets;
  w->input.ranging_all_peers = !(s.prefs.twr_range_m > 0);
  if (s.scheme->joint && s.flow)  // the joint filter fuses accelerometer, TDOA and TWR only
    throw InputError("preferences", "flow", "scheme=central does not fuse the Flowdeck", "flow=off with scheme=central");
  // The joint filter replaces the agents' estimators: another implementation would be silently unused.
  if (s.scheme->joint && s.prefs.estimator != "uwbsim")
    throw InputError(s.prefs.where_of("estimator", "estimator"), "estimator",
                     "'" + s.prefs.estimator + "' with scheme=central (the joint filter over every agent's "
                     "[p, v, b] is the project's; a drone runs its own filter only)",
                     "estimator=uwbsim with scheme=central");
  w->agents.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) agent_init(s, i, w->agents[static_cast<size_t>(i)], s.scheme->joint);
  std::vector<Ekf> initial;  // every agent's initial filter: where a joint filter starts
  for (const AgentSim& a : w->agents) initial.push_back(a.view);
  if (s.ranging) {
    w->dyn.reserve(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j) w->dyn.emplace_back(s, j);
  }
  w->neighbour_count.assign(static_cast<size_t>(n), n);
  if (s.ranging && (s.adversary->mode == AdversaryMode::kReplay || s.adversary->mode == AdversaryMode::kForge))
    w->bystander = std::make_unique<Bystander>(s);
  if (s.scheme->joint)
    w->joint = std::make_unique<JointFilter>(s, initial, s.prefs.ekf_sigma_twr_m * s.prefs.ekf_sigma_twr_m);
  if (s.prefs.oracle == "on") {
    w->reference = std::make_unique<Reference>(s, initial);
    w->input.tape = true;
  }
  if (s.prefs.reference == "smoother") {
    w->smoother = std::make_unique<SmootherReference>(s, initial);
    w->input.tape = true;
  }
  if (s.ranging && !w->input.ranging_all_peers) refresh_neighbours(*w);
  if (s.broadcast) {
    w->air = std::make_unique<airtime::AirMedium>(s);
    for (AgentSim& a : w->agents)
      w->ports.push_back({&a.bcast, w->input.ranging_all_peers ? nullptr : &a.neighbours, &a.totals.counts});
    w->air->feed(w->ports);
  }
  w->tdma.assign(static_cast<size_t>(s.n_anchors()), TdmaState{});
  static_packets(*w, 0);
  return w;
}

void radio_answer(World& w, int64_t k) {
  if (!w.S.ranging) return;
  if (w.air) {
    w.touched.clear();
    w.exchanges.clear();
    w.air->epoch(k, w.ports);
  } else {
    answer_requests(w, k);
  }
  const int64_t t0 = k * w.S.epoch_ticks, t1 = std::min(t0 + w.S.epoch_ticks, w.S.total_ticks);
  const double n = w.S.n_agents();
  double pairs = n * (n - 1);
  if (!w.input.ranging_all_peers) {
    pairs = 0;
    for (const AgentSim& a : w.agents) pairs += static_cast<double>(a.neighbours.size());
  }
  w.pair_s += pairs * static_cast<double>(std::max<int64_t>(0, t1 - t0)) * w.S.dt_s;
}

TwrRefusal radio_open_request(World& w, const World::Exchange& x, TwrRequest& heard) {
  heard = x.request;
  if (x.why != TwrRefusal::kNone || !x.request.pairwise) return x.why;
  AgentSim& resp = w.agents[static_cast<size_t>(x.request.to)];
  const PeerOpen o = open_request(*w.S.auth, resp.rx_req, heard);
  if (o == PeerOpen::kOk) return TwrRefusal::kNone;
  count_drop(resp, o);  // an honest request always opens: counted, never silently
  return TwrRefusal::kLink;
}

TwrRefusal radio_deliver_exchange(World& w, World::Exchange& x, TwrRefusal why) {
  const Scenario& s = w.S;
  TwrDelivery& d = x.reply;
  if (x.request.pairwise) {
    const bool answered = why == TwrRefusal::kNone && d.pairwise;
    if (answered) {  // the responder's radio seals its Report, bound to the REQ_B it answers
      d.ctr = s.auth->on ? w.dyn[static_cast<size_t>(x.request.to)].next_ctr() : 0;
      if (!peer_link_seal_bytes(*s.auth, d.pw_report.data(), d.pw_report_len, d.pw_report.size(), d.ctr,
                                x.request.ctr_b))
        why = TwrRefusal::kLink;
    }
    if (w.bystander) {  // it hears the request, and the Report as sent
      TwrDelivery heard = d;
      heard.pairwise = answered && why == TwrRefusal::kNone;
      w.bystander->overhear_pairwise(s, x.request, heard);
    }
    if (answered && why == TwrRefusal::kNone) {  // the requester's radio opens it
      AgentSim& from = w.agents[static_cast<size_t>(x.request.from)];
      uint32_t ctr = 0;
      const PeerOpen o =
          peer_link_open_bytes(*s.auth, d.pw_report.data(), d.pw_report_len, d.sender, x.request.ctr_b, from.rx, ctr);
      if (o == PeerOpen::kOk) {
        peer_link_accept(*s.auth, from.rx, d.sender, ctr);
      } else {
        count_drop(from, o);  // never for an honest Report: counted, never silently
        why = TwrRefusal::kLink;
      }
    }
  }
  deliver(w, x.request, d, why, nullptr);  // the v1 bystander records v1 Finals only
  return why;
}

void radio_inject_requests(World& w, int64_t k) {
  w.injected.clear();
  const Scenario& s = w.S;
  if (!w.bystander || w.air || !s.scheme->cross_covariance) return;
  const int64_t t0 = k * s.epoch_ticks, t1 = std::min(t0 + s.epoch_ticks, s.total_ticks);
  auto estimate = [&w](int j, double& x, double& y) { last_broadcast(w, j, x, y); };
  auto emit = [&w, &s](int victim, const TwrRequest& r, const TwrDelivery& d) {
    AgentSim& v = w.agents[static_cast<size_t>(victim)];
    v.totals.counts.frames_injected += 2;  // its REQ_A and REQ_B
    TwrRequest heard = r;
    const PeerOpen o = open_request(*s.auth, v.rx_req, heard);
    if (o != PeerOpen::kOk) {  // the two frames share their fate (REQ_B is bound to REQ_A)
      count_drop(v, o);
      count_drop(v, o);
      return;
    }
    w.injected.push_back({heard, d, TwrRefusal::kNone});
  };
  w.bystander->inject_requests(s, t0, t1, estimate, emit);
}

void radio_answered_injected(World& w, const World::Exchange& x) {
  // Its Report goes to the impersonated agent, which awaits none for this request (deck B drops such a
  // frame unchecked, as unexpected): only the bystander makes use of it, for the pair's count.
  if (w.bystander) w.bystander->overhear_pairwise(w.S, x.request, x.reply, true);
}

void radio_deliver(World& w, int64_t k) {
  if (w.S.ranging) {
    if (w.bystander && !w.air) {  // the bystander's frames (TDMA ranging): v1 Finals, or pairwise Reports
      if (w.S.scheme->cross_covariance)
        inject_reports(w, k);
      else
        inject_frames(w, k);
    }
    for (int i : w.touched) {
      auto& in = w.agents[static_cast<size_t>(i)].inbox;
      std::sort(in.begin(), in.end(), [](const TwrDelivery& x, const TwrDelivery& y) {
        return x.deliver_tick != y.deliver_tick ? x.deliver_tick < y.deliver_tick : x.sender < y.sender;
      });
    }
    // Who hears whom changes at walking pace: the lists are refreshed every 100 ms of simulated time.
    const int64_t every = std::max<int64_t>(1, w.S.prefs.sim_hz / 10 / w.S.epoch_ticks);
    if (!w.input.ranging_all_peers && (k + 1) % every == 0) refresh_neighbours(w);
  }
  static_packets(w, k + 1);
}

RunResult world_results(const World& w) {
  std::vector<AgentTotals> t;
  t.reserve(w.agents.size());
  for (const AgentSim& a : w.agents) t.push_back(a.totals);
  RunResult r = finish_results(w.S, t);
  r.adversary = w.S.prefs.adversary;
  r.peer_check = w.S.prefs.peer_check;
  r.security = r.adversary != "off" || r.peer_check != "off";
  for (size_t i = 0; i < w.agents.size(); ++i) {  // the exclusion episodes of peer_check (issue 24)
    for (const PeerBlock& b : w.agents[i].check.blocks) r.per_agent[i].blocked_peers.push_back({b.peer, b.at_s, b.until_s});
    r.per_agent[i].peer_nis_max = w.agents[i].check.max_nis;
  }
  if (w.reference) w.reference->fill(r);
  r.ranging = w.S.ranging;
  r.ranging_protocol = w.S.prefs.ranging_protocol;
  int64_t ranges = 0;
  for (size_t i = 0; i < w.agents.size(); ++i) {
    ranges += r.per_agent[i].ranges_obtained;
    if (w.S.broadcast) r.per_agent[i].frames_refused = w.agents[i].bcast.refused;
  }
  r.pair_range_hz = w.pair_s > 0 ? static_cast<double>(ranges) / w.pair_s : 0.0;
  if (w.smoother) w.smoother->fill(r);
  return r;
}

namespace {
// Moves every agent's buffered items (member `field`) into one vector sorted by (tick, agent):
// each agent's own items are already in tick order, so a stable sort by tick and agent suffices.
template <typename T, typename Key>
std::vector<T> gather(World& w, std::vector<T> AgentSim::*field, Key agent_of) {
  std::vector<T> out;
  for (AgentSim& a : w.agents) {
    auto& v = a.*field;
    out.insert(out.end(), v.begin(), v.end());
    v.clear();
  }
  std::stable_sort(out.begin(), out.end(), [&](const T& x, const T& y) {
    return x.tick != y.tick ? x.tick < y.tick : agent_of(x) < agent_of(y);
  });
  return out;
}
}  // namespace

std::vector<SampleView> take_log_rows(World& w) {
  return gather(w, &AgentSim::log_rows, [](const SampleView& r) { return r.id; });
}

std::vector<AgentView> agent_views(const World& w) {
  std::vector<AgentView> v;
  v.reserve(w.agents.size());
  for (const AgentSim& a : w.agents) {
    const Kinematics& k = a.vehicle->kin();
    const Ekf& e = a.estimate();
    v.push_back({a.id, k.x_m, k.y_m, e.px(), e.py(), a.setpoint.x_m, a.setpoint.y_m, e.pxx(), e.pxy(), e.pyy(), k.vx_mps,
                 k.vy_mps, e.vx(), e.vy(), a.last_peer});
  }
  return v;
}

std::vector<MeasurementEvent> take_events(World& w) {
  return gather(w, &AgentSim::events, [](const MeasurementEvent& e) { return e.receiver; });
}

}  // namespace uwbsim
