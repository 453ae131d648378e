// The joint filter (SPEC 5.1): one EKF over every agent's [p, v, b] block, stepping on every agent's
// EstimatorInput of one EKF tick. Steering, it is the central scheme (its blocks are what the
// controllers fly); on the tape and not steering, it is the oracle (src/reference/). Same code,
// same order: every agent's prediction, then the TDOA pairs, then the TWR ranges, agents in id order.
#pragma once
#include <vector>

#include "../../estimator/central_ekf.h"
#include "../../estimators/estimator.h"

namespace uwbsim {

class JointFilter {
 public:
  /// Starts from every agent's own initial filter; `r_twr_m2` is the variance given to a range (the
  /// scheme's sigma for the central scheme, the generator's for the oracle, which knows the sensor).
  JointFilter(const Scenario& s, const std::vector<Ekf>& initial, double r_twr_m2);
  /// One EKF tick on in[i] (agent i's input). With `books` (one per agent: steering), the outcomes are
  /// counted there and ranges go through the per-peer test (peer_check = on); without, rejections are
  /// counted in rejected().
  void step(const std::vector<const EstimatorInput*>& in, std::vector<EstimatorBooks>* books);
  const CentralEkf& filter() const { return f_; }
  int64_t rejected() const { return rejected_; }

 private:
  const Scenario& s_;
  CentralEkf f_;
  EkfNoise q_;
  double r_twr_m2_;
  int64_t rejected_ = 0;
};

}  // namespace uwbsim
