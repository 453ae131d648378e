// Centralised EKF scheme (SPEC 5.1; `--set scheme=central`): the joint filter (joint_filter.h) steering.
// Every engine's one loop (src/engine/step.cpp) then steps the whole swarm in ONE task, tick by tick:
// every agent's sense stage, the joint filter on all their inputs, each agent's view of its block
// (what its controller, its dynamic anchor and the metrics read), every agent's act stage. The same
// bits in every engine (the preference `engine` only names what was asked for).
#include <utility>

#include "joint_filter.h"
#include "uwbsim/plugins.h"

namespace uwbsim {

void uwbsim_register_beacon_central(PluginRegistry& r) {
  SchemePlugin s;
  s.name = "central";
  s.what = "one joint EKF over all agents, every range one update of both blocks (the optimum, SPEC 5.1)";
  s.peer_covariance = false;
  s.joint = true;
  // Not called: the joint filter forms a range's (z, R) itself (JointFilter::step: z = the range,
  // R = ekf_sigma_twr^2), the same values this gives.
  s.range_update = [](const RangeInput& in, double& z_m, double& r_m2) {
    z_m = in.range_m;
    r_m2 = in.sigma_twr_m * in.sigma_twr_m;
    return true;
  };
  r.schemes[s.name] = std::move(s);
}

}  // namespace uwbsim
