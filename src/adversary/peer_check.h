// The per-peer consistency test (SPEC 5.4, issue 24, docs/security.md): agent i keeps, for each
// peer j it hears, the normalised innovation squared (NIS) of j's last `window` ranges,
//   nu = d - |x_i - x_j|,   S = u^T P_i u + u^T P_j u + sigma_twr^2,   NIS = nu^2 / S
// (u the unit vector between the estimates; P_j what j claims, zero for the simple scheme, which
// sends none): the same statistic for every scheme, formed before the scheme's own update, so the
// decision never depends on how a scheme weighs the range. For a consistent pair NIS ~ chi2(1) and
// the window's sum ~ chi2(window).
//   block:    the sum over the last min(k, window) ranges exceeds window * nis_mean, i.e. even a
//             partial window already over the full window's bound (a gross liar is refused at
//             its first range, a marginal one once its window fills);
//   excluded: j's ranges are still received and tested (the innovation against i's own estimate,
//             which j no longer pulls) but not fused, and counted;
//   probes:   an excluded peer gets only every `probe_every`-th of its turns in the ranging
//             round-robin (the others go to the next peer), so the slots it would waste serve the
//             honest peers while it is still tested often enough to come back;
//   readmit:  the window is full and its sum is back under window * nis_mean.
// nis_mean = 20 (a window sum of 100 for 5 ranges; chi2(5) passes it with probability 5e-20) is far
// above chi2's mean of 1 because the range innovations of the simple, CU and CI-CU schemes are not
// chi2 (their filters are over-confident, SPEC 5; their largest honest NIS is 12-27 in 10 runs of
// 8 agents): the default is the lowest of {10, 20} with no false exclusion in 30 honest runs of every
// scheme (docs/security.md); a liar 5 m off with variance 1e-6 scores ~1000 per range.
#pragma once
#include <cstdint>
#include <vector>

namespace uwbsim {

struct PeerCheckSettings {
  bool on = false;
  int window = 5;
  double nis_mean = 20;
  int probe_every = 4;
};

/// One blocking episode: peer, when it was blocked and readmitted (simulated seconds; until < 0: never).
struct PeerBlock {
  int peer = -1;
  double at_s = 0, until_s = -1;
};

struct PeerCheckState {
  struct Window {
    int peer = -1;
    std::vector<double> nis;  // ring of the last `window` values
    int count = 0, head = 0;
    double sum = 0;
    bool blocked = false;
    int block_index = -1;  // into blocks
    int turns = 0;         // ranging turns while excluded (probes)
  };
  std::vector<Window> peers;      // sorted by peer id, one per peer heard
  std::vector<PeerBlock> blocks;  // every episode, in time order
  int64_t tested = 0, excluded = 0;
  double max_nis = 0;  // the largest NIS seen (what the default threshold is measured on)
};

/// The NIS of one range: measured d_m from the peer at (peer_x, peer_y) with covariance P_j,
/// own estimate (self_x, self_y) with P_i. Returns -1 when the estimates coincide (no direction).
double peer_nis(double d_m, double sigma_twr_m, double self_x_m, double self_y_m, double self_pxx, double self_pxy,
                double self_pyy, double peer_x_m, double peer_y_m, double peer_pxx, double peer_pxy, double peer_pyy);

/// Tests one range from `peer` at tick t with `nis` (< 0: not testable, passes untested); true if it
/// may be fused, false while the peer is excluded. Updates the window, the episodes and the counts.
bool peer_check(const PeerCheckSettings& s, PeerCheckState& st, int peer, int64_t tick, int sim_hz, double nis);

/// True if `peer` is currently excluded.
bool peer_blocked(const PeerCheckState& st, int peer);

/// The requester's round-robin reached `peer`: true if it should range with it now (it is not
/// excluded, or this is its probe turn), false to give the slot to the next peer.
bool peer_turn(const PeerCheckSettings& s, PeerCheckState& st, int peer);

}  // namespace uwbsim
