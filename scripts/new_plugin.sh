#!/usr/bin/env bash
# Makes a new plug-in folder (Swarmulator's make_new_agent.sh habit): adding a plug-in is one
# command and one folder; CMake finds the folder and registers it, nothing in the core names it.
#   scripts/new_plugin.sh beacon NAME      a ranging scheme in src/beacons/NAME/ (starts as `simple`: R = sigma^2)
#   scripts/new_plugin.sh controller NAME  a controller in src/controllers/NAME/ (starts as a PD on the estimate)
#   scripts/new_plugin.sh estimator NAME   an estimator in src/estimators/NAME/ (starts as the project's EKF;
#                                          the interface: src/estimators/estimator.h)
# Then: make BEACON=NAME (or --set scheme=NAME / estimator=NAME), and edit the file it prints.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:-}
name=${2:-}
if [[ ! $kind =~ ^(beacon|controller|estimator)$ || ! $name =~ ^[A-Za-z][A-Za-z0-9_]*$ ]]; then
  echo "usage: scripts/new_plugin.sh beacon|controller|estimator NAME   (NAME: a C identifier)" >&2
  exit 2
fi
dir=src/${kind}s/$name
[[ -e $dir ]] && { echo "new_plugin: $dir exists" >&2; exit 2; }
mkdir -p "$dir"
if [[ $kind == beacon ]]; then
  cat >"$dir/$name.cpp" <<CPP
// $name: an inter-agent ranging scheme (SPEC 5), made by scripts/new_plugin.sh. It starts as the
// simple scheme (z = the range, R = sigma^2); change range_update, and set peer_covariance when it
// uses the peer's covariance (the peer message then carries it).
#include "uwbsim/plugins.h"

namespace uwbsim {
void uwbsim_register_beacon_$name(PluginRegistry& r) {
  SchemePlugin s;
  s.name = "$name";
  s.what = "$name scheme (new plug-in; starts as simple: R = sigma^2)";
  s.peer_covariance = false;
  s.range_update = [](const RangeInput& in, double& z_m, double& r_m2) {
    if (!(in.range_m >= 0) || !(in.sigma_twr_m > 0)) return false;
    z_m = in.range_m;
    r_m2 = in.sigma_twr_m * in.sigma_twr_m;
    return true;
  };
  r.schemes[s.name] = s;
}
}  // namespace uwbsim
CPP
elif [[ $kind == estimator ]]; then
  cat >"$dir/$name.cpp" <<CPP
// $name: an estimator implementation (src/estimators/estimator.h says what one provides), made by
// scripts/new_plugin.sh. It starts as the project's EKF (it steps an UwbsimEstimator); replace step()
// and estimate() with your filter, keeping the order and the books of the interface.
#include <memory>

#include "../uwbsim/uwbsim.h"

namespace uwbsim {
namespace {
class Estimator_$name final : public AgentEstimator {
 public:
  Estimator_$name(const Scenario& s, int agent, const EstimatorStart& st) : ekf_(s, agent, st) {}
  void step(const EstimatorInput& in, EstimatorBooks& books) override { ekf_.step(in, books); }
  const Ekf& estimate() const override { return ekf_.estimate(); }
  bool begin_request(TwrRequest& req) override { return ekf_.begin_request(req); }
  TwrRefusal respond(const TwrRequest& r, TwrRefusal why, TwrDelivery& d, EstimatorBooks& books,
                     NoReply& requester_aborts) override {
    return ekf_.respond(r, why, d, books, requester_aborts);
  }
  void no_reply(NoReply how) override { ekf_.no_reply(how); }

 private:
  UwbsimEstimator ekf_;
};
}  // namespace

void uwbsim_register_estimator_$name(PluginRegistry& r) {
  EstimatorPlugin e;
  e.name = "$name";
  e.what = "$name estimator (new plug-in; starts as the project's EKF)";
  e.make = [](const Scenario& s, int agent, const EstimatorStart& st) -> std::unique_ptr<AgentEstimator> {
    return std::make_unique<Estimator_$name>(s, agent, st);
  };
  r.estimators[e.name] = e;
}
}  // namespace uwbsim
CPP
else
  cat >"$dir/$name.cpp" <<CPP
// $name: a controller (SPEC 3.2 outer loop), made by scripts/new_plugin.sh. It starts as a PD on the
// estimate toward the set-point with the set-point's acceleration as feed-forward.
#include <algorithm>
#include <cmath>

#include "uwbsim/params.h"
#include "uwbsim/plugins.h"

namespace uwbsim {
namespace {
class Controller_$name final : public Controller {
 public:
  explicit Controller_$name(const Params& p)
      : kp_(p.pos_kp), kd_(p.pos_kd), a_max_(p.gravity_mps2 * std::tan(p.max_tilt_deg * M_PI / 180.0)) {}
  void command(const TrajSample& sp, const Ekf& e, double, double& ax, double& ay) override {
    ax = std::clamp(sp.ax_mps2 + kp_ * (sp.x_m - e.px()) + kd_ * (sp.vx_mps - e.vx()), -a_max_, a_max_);
    ay = std::clamp(sp.ay_mps2 + kp_ * (sp.y_m - e.py()) + kd_ * (sp.vy_mps - e.vy()), -a_max_, a_max_);
  }

 private:
  double kp_, kd_, a_max_;
};
}  // namespace

void uwbsim_register_controller_$name(PluginRegistry& r) {
  r.controllers["$name"] = [](const Params& p) { return std::make_unique<Controller_$name>(p); };
}
}  // namespace uwbsim
CPP
fi
echo "new_plugin: made $dir/$name.cpp (rebuild: make; select: --set ${kind/beacon/scheme}=$name)"
