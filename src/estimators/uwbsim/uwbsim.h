// The project's EKF as an estimator implementation (`--set estimator=uwbsim`, the default): the
// 6-state filter of SPEC 4 (src/estimator/ekf.cpp, one measurement model per file), the robust
// updates (src/estimator/robust.h), the scheme's (z, R) for a peer range (SPEC 5), the per-peer
// consistency test (issue 24), and the pairwise scheme's factors (SPEC 5.2) when the scheme tracks
// them. The agent's step and the offline replay (src/replay/) both step this class.
#pragma once
#include "../../beacons/pairwise/pairwise_link.h"
#include "../../estimator/robust.h"
#include "../estimator.h"

namespace uwbsim {

/// The initial filter of an agent from its initial estimate (Ekf::init: zero bias, diagonal P).
Ekf initial_ekf(const EstimatorStart& st);

class UwbsimEstimator final : public AgentEstimator {
 public:
  UwbsimEstimator(const Scenario& s, int agent, const EstimatorStart& st);
  void step(const EstimatorInput& in, EstimatorBooks& books) override;
  const Ekf& estimate() const override { return ekf_; }
  bool begin_request(TwrRequest& req) override;
  TwrRefusal respond(const TwrRequest& r, TwrRefusal why, TwrDelivery& d, EstimatorBooks& books,
                     NoReply& requester_aborts) override;
  void no_reply(NoReply how) override;

 private:
  void tdoa(const EstimatorInput& in, EstimatorBooks& b);
  void flow(const EstimatorInput& in, EstimatorBooks& b);
  void twr(const EstimatorInput& in, const TwrDelivery& d, EstimatorBooks& b);

  const Scenario& s_;
  int id_;
  Ekf ekf_;
  EkfNoise q_;
  RobustState robust_tdoa_, robust_twr_;  // the recovery rule's run of rejections, per stream
  RobustCounts robust_counts_;
  TdoaRecovery tdoa_recovery_;  // ekf_tdoa_recover_sigma's run and counts (off unless set)
  PairwiseLink pw_;  // cross-covariance factors, when the scheme tracks them (SPEC 5.2)
};

}  // namespace uwbsim
