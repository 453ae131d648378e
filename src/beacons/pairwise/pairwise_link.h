// The agent's side of the pairwise scheme (SPEC 5.2, Luft et al. 2018): the
// per-peer cross-covariance factors of the shared C code
// (firmware/include/uwb_pairwise.h), told about every prediction and private
// update of the agent's EKF, and the two-way exchange through the v2 frames
// (every request and report is encoded and decoded, as on the radio).
// Used when the scheme plug-in declares `cross_covariance`.
#pragma once
#include <cstdint>
#include <optional>
#include <vector>

#include "../../adversary/peer_check.h"
#include "../../radio/twr_measurement.h"
#include "uwb_pairwise.h"
#include "uwbsim/ekf.h"
#include "uwbsim/measurement.h"
#include "uwbsim/sim.h"

namespace uwbsim {

struct PairwiseLink {
  bool on = false;
  uwb_pw_agent_t pw{};
  std::vector<uwb_pw_peer_t> peers;  // peer index of agent j: j < self ? j : j - 1
  uint8_t seq = 0;
};

/// Sets the factors toward all n-1 peers to zero (independent initial errors). Throws InputError above 256
/// agents (the v2 frames carry 8-bit ids).
void pairwise_init(const Scenario& s, int self, PairwiseLink& l);

/// sigma <- F sigma after the EKF's prediction over dt.
void pairwise_predict(PairwiseLink& l, double dt_s);

/// Before a private update: the gain it will use (k = P H^T / S, on the prior). After it was applied:
/// sigma <- (I - k H) sigma.
struct PairwisePrior {
  bool valid = false;
  Ekf::Vec k = Ekf::Vec::Zero();
  Ekf::Row H = Ekf::Row::Zero();
};
PairwisePrior pairwise_prior(const PairwiseLink& l, const Ekf& ekf, const std::optional<ScalarMeasurement>& m);
void pairwise_applied(PairwiseLink& l, const PairwisePrior& p);

/// Requester, at the request tick: snapshot and the two request frames into `req`. False (nothing sent)
/// while the previous exchange is still in flight.
/// A liar (adversary = liar) puts its false position and covariance in REQ_A.
bool pairwise_begin(const Scenario& s, PairwiseLink& l, const Ekf& ekf, int self, TwrRequest& req);

/// The responder `resp`'s half, in the serial estimate stage after the epoch: its dynamic anchor
/// measured `d.range_m` for request `r` (why == kNone) and it applies its half to its EKF now; the
/// report travels in `d`. Returns the refusal the requester sees (kLink if a frame did not decode);
/// when the requester's exchange must end (any refusal of a pairwise request), `abort` gets whether
/// the responder may have applied its half (uwb_pw_abort's flag). With peer_check on, the responder
/// tests the request against `resp_check` first and refuses (kExcluded, nothing committed) while the
/// requester is excluded; a lying responder puts its lie in the Report.
TwrRefusal pairwise_respond(const Scenario& s, PairwiseLink& resp_link, Ekf& resp_ekf, AgentResult& resp_counts,
                            PeerCheckState& resp_check, const TwrRequest& r, TwrRefusal why, TwrDelivery& d, int& abort);

/// Requester: its exchange ended without a report (`maybe_applied`: the responder may have applied its half).
void pairwise_no_reply(PairwiseLink& l, int maybe_applied);

/// Requester, at the first EKF tick after the report arrived: our half into the EKF. Counts applied /
/// skipped (refused by the peer, degenerate) in `c`; true if applied. With peer_check on, a committed
/// Report from an excluded peer is tested, not fused: the exchange ends as if the Report was lost.
bool pairwise_finish(const Scenario& s, PairwiseLink& l, Ekf& ekf, const TwrDelivery& d, AgentResult& c,
                     PeerCheckState& check, int64_t tick);

}  // namespace uwbsim
