// estimator=crazyflie (issue 21, SPEC 4.1): the Crazyflie's own filter behind the estimator seam
// (src/estimators/estimator.h). Built when the crazyflie-firmware fixture is there (CMakeLists.txt
// here); without it the plug-in is registered and refuses to run, naming the fixture.
#include "../estimator.h"
#include "uwbsim/error.h"

#include <cmath>

#ifdef UWBSIM_HAVE_CRAZYFLIE
#include "crazyflie_estimator.h"
#endif

namespace uwbsim {

#ifdef UWBSIM_HAVE_CRAZYFLIE
namespace {

class CrazyflieAgentEstimator final : public AgentEstimator {
 public:
  CrazyflieAgentEstimator(const Scenario& s, int agent, const EstimatorStart& st) : s_(s) {
    crazyflie::validate(s);
    cf_.init(s, agent, st.x_m, st.y_m, st.vx_mps, st.vy_mps);
    refresh();
  }
  void step(const EstimatorInput& in, EstimatorBooks& books) override {
    crazyflie::CfTick t;
    t.tick = in.tick;
    t.acc.ax_mps2 = in.ax_mps2;
    t.acc.ay_mps2 = in.ay_mps2;
    t.acc.samples = in.dt_s > 0 ? static_cast<int>(std::lround(in.dt_s / s_.dt_s)) : 0;
    t.roll_rad = in.truth.roll_rad;
    t.pitch_rad = in.truth.pitch_rad;
    if (in.tdoa) t.tdoa = &in.tdoa_pair;
    t.twr = &in.twr;
    if (in.flow) t.flow = &in.flow_frame;
    t.tof_valid = in.tof_valid;
    t.tof_height_m = in.tof_height_m;
    t.tof_new = in.tick % s_.ticks_per_tof == 0;
    const int peer = cf_.step(s_, t, books.counts, books.events);
    if (peer >= 0) books.last_peer = peer;
    refresh();
  }
  const Ekf& estimate() const override { return view_; }
  bool begin_request(TwrRequest& req) override { return cf_.begin_request(req); }
  TwrRefusal respond(const TwrRequest& r, TwrRefusal why, TwrDelivery& d, EstimatorBooks& books,
                     NoReply& requester_aborts) override {
    return cf_.respond(s_, r, why, d, books.counts, requester_aborts);  // the half waits in the queue
  }
  void no_reply(NoReply how) override { cf_.no_reply(how); }

 private:
  void refresh() {
    Ekf::Vec x;
    Ekf::Mat P;
    cf_.view(x, P);
    view_.set(x, P);
  }
  const Scenario& s_;
  crazyflie::CrazyflieEstimator cf_;
  Ekf view_;
};

}  // namespace
#endif

void uwbsim_register_estimator_crazyflie(PluginRegistry& r) {
  EstimatorPlugin e;
  e.name = "crazyflie";
  e.what = "upstream crazyflie-firmware's 9-state Kalman filter built from the fixture, fed what the drone senses";
  e.make = [](const Scenario& s, int agent, const EstimatorStart& st) -> std::unique_ptr<AgentEstimator> {
#ifdef UWBSIM_HAVE_CRAZYFLIE
    return std::make_unique<CrazyflieAgentEstimator>(s, agent, st);
#else
    (void)s, (void)agent, (void)st;
    throw InputError("estimator=crazyflie", "estimator", "built without the crazyflie-firmware fixture",
                     "../shared/fixtures/crazyflie-firmware-2a18fc29-min.tar.gz at configure time (UWBSIM_CF_FIXTURE)");
#endif
  };
  r.estimators[e.name] = std::move(e);
}

}  // namespace uwbsim
