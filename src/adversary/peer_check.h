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
//   readmit:  the window is full and passes its bound again.
// The bound (peer_check_rule):
//   fixed (default): sum(NIS) > window * nis_mean for any k. nis_mean = 20 is the lowest of {10, 20} with no
//             false exclusion in 30 honest runs of every scheme (8 agents, limited, 10 Hz, seeds 1-30), and again
//             the lowest of {10, 15, 20, 25} on seeds 31-60, which the acceptance figures do not use
//             (docs/security.md). An empirical bound: it holds for the scenarios measured.
//   chi2:     a window of k values passes while sum(NIS) / c <= chi2_k^{-1}(1 - alpha), alpha derived from a
//             stated false-exclusion budget (peer_check_false_per_h per agent and hour over the tests an agent
//             makes in an hour) and c the agent's over-confidence: the mean NIS in the current windows of its
//             *other* non-excluded peers, at least 1 (leaving the tested peer out keeps a liar from excusing
//             itself). With k = 1 a peer's first range is tested at chi2_1's quantile before it is ever fused.
//             Measured, it excludes honest peers: their innovations are consistent on average (c = 1.0-1.5)
//             but come in episodes of one pair at a time with a window mean NIS of 10-16, which no Gaussian
//             quantile allows (docs/security.md). Kept so that the finding can be reproduced.
#pragma once
#include <cstdint>
#include <vector>

namespace uwbsim {

struct PeerCheckSettings {
  bool on = false;
  int window = 5;
  double nis_mean = 20;  // fixed rule
  int probe_every = 4;
  bool chi2 = false;           // the chi2 rule (else fixed)
  double alpha = 0;            // chi2: false-alarm probability per test
  std::vector<double> bound;   // chi2: bound[k - 1] = chi2_k^{-1}(1 - alpha), k = 1..window
};

/// Upper tail of chi-square with k degrees of freedom: P(X > x).
double chi2_upper_tail(int k, double x);
/// The x with P(X > x) = alpha for chi-square with k degrees of freedom (alpha in (0, 1)).
double chi2_quantile_upper(int k, double alpha);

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
  double max_nis = 0;  // the largest NIS seen
};

/// The chi2 rule's scale for `peer`: the mean NIS in the current windows of the agent's other
/// non-excluded peers (E[NIS] = 1 for a consistent pair), at least 1 (1 before any).
double peer_check_scale(const PeerCheckState& st, int peer);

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
