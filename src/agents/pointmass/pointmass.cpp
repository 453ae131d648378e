// Point mass that follows the commanded acceleration exactly (no attitude,
// no actuator noise): the reference vehicle for estimator and engine tests.
#include "uwbsim/params.h"
#include "uwbsim/plugins.h"

namespace uwbsim {
namespace {

class PointMass final : public Vehicle {
 public:
  explicit PointMass(const Params& p) : dt_(p.dt_s()) {}
  void step(double ax_cmd, double ay_cmd, Rng&) override {
    k_.ax_mps2 = ax_cmd;
    k_.ay_mps2 = ay_cmd;
    const double h = 0.5 * dt_ * dt_;
    k_.x_m += k_.vx_mps * dt_ + h * ax_cmd;
    k_.y_m += k_.vy_mps * dt_ + h * ay_cmd;
    k_.vx_mps += ax_cmd * dt_;
    k_.vy_mps += ay_cmd * dt_;
  }

 private:
  double dt_;
};

}  // namespace

void uwbsim_register_agent_pointmass(PluginRegistry& r) {
  r.vehicles["pointmass"] = [](const Params& p) { return std::make_unique<PointMass>(p); };
}

}  // namespace uwbsim
