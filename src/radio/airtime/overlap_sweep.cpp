#include "overlap_sweep.h"

namespace uwbsim::airtime {

void OverlapSweep::run(const std::vector<SweepFrame>& frames, size_t n_agents) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  at_.assign(n_agents, Agent{-kInf, -kInf, -kInf, kInf, nullptr, kNone});
  // Each sender's frames in sweep order, linked; its first one is its next.
  next_same_.resize(frames.size());
  for (size_t p = frames.size(); p-- > 0;) {
    Agent& s = at_[static_cast<size_t>(frames[p].sender)];
    next_same_[p] = s.next_own;
    s.next_own = static_cast<uint32_t>(p);
  }
  for (Agent& a : at_)
    if (a.next_own != kNone) a.next_own_start_s = frames[a.next_own].start_s;
  for (size_t p = 0; p < frames.size(); ++p) {
    const SweepFrame& g = frames[p];
    for (uint32_t q = 0; q < g.n_rx; ++q) {
      Agent& r = at_[g.rx[q]];
      uint8_t m = 0;
      if (r.heard_end_s > g.start_s) m |= kOtherOverlap;  // an earlier frame heard here is still on air
      if (r.own_end_s > g.start_s) m |= kOwnOverlap;      // r is still sending
      if (r.last_mark && r.last_end_s > g.start_s) *r.last_mark |= kOtherOverlap;  // g overlaps the last one
      if (g.mark) {
        if (r.next_own_start_s < g.end_s) m |= kOwnOverlap;  // r starts sending before g ends
        g.mark[q] |= m;
        r.last_mark = &g.mark[q];
      } else {
        r.last_mark = nullptr;
      }
      if (g.end_s > r.heard_end_s) r.heard_end_s = g.end_s;
      r.last_end_s = g.end_s;
    }
    Agent& s = at_[static_cast<size_t>(g.sender)];
    if (g.end_s > s.own_end_s) s.own_end_s = g.end_s;
    s.next_own = next_same_[p];
    s.next_own_start_s = s.next_own != kNone ? frames[s.next_own].start_s : kInf;
  }
}

}  // namespace uwbsim::airtime
