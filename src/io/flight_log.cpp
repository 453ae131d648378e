#include "flight_log.h"

#include <string>

namespace uwbsim {

const std::vector<std::string>& flight_log_columns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c = {"t_s",    "id",     "true_x_m",   "true_y_m",   "est_x_m",     "est_y_m",
                                  "sp_x_m", "sp_y_m", "pxx_m2",     "pxy_m2",     "pyy_m2",      "est_vx_mps",
                                  "est_vy_mps", "bias_x_mps2", "bias_y_mps2", "in_zone", "acc_x_mps2", "acc_y_mps2"};
    for (int k = 0; k < 8; ++k) c.push_back("rng" + std::to_string(k) + "_m");
    for (int k = 0; k < 8; ++k) c.push_back("R" + std::to_string(k) + "_m2");
    for (const char* n : {"n_ok", "n_timeout", "n_late_tx", "health", "pred_dt_s", "tdoa_i", "tdoa_j", "tdoa_d_m",
                          "twr", "init_x_m", "init_y_m", "init_vx_mps", "init_vy_mps"})
      c.push_back(n);
    return c;
  }();
  return cols;
}

FlightLog::FlightLog(const std::string& path, const Scenario& s)
    : s_(s), own_(std::make_unique<CheckedFile>(path)), f_(own_.get()) {
  header();
}

FlightLog::FlightLog(CheckedFile& file, const Scenario& s) : s_(s), f_(&file) { header(); }

void FlightLog::start(const std::vector<AgentView>& agents) {
  initial_ = agents;
  started_.assign(agents.size(), false);
}

void FlightLog::header() {
  const Params& p = s_.prefs;
  f_->printf("# uwbsim flight log (ground-tool format + replay inputs): seed=%llu agents=%d scheme=%s\n",
             static_cast<unsigned long long>(p.seed), p.agents, p.scheme.c_str());
  std::string h;
  for (const std::string& c : flight_log_columns()) h += (h.empty() ? "" : ",") + c;
  f_->write(h + "\n");
}

void FlightLog::write(const SwarmTape& per_agent) {
  std::vector<size_t> next(per_agent.size(), 0);
  for (;;) {  // merge by tick; ties go to the lower id
    int best = -1;
    for (size_t i = 0; i < per_agent.size(); ++i)
      if (next[i] < per_agent[i]->size() &&
          (best < 0 || (*per_agent[i])[next[i]].input.tick < (*per_agent[static_cast<size_t>(best)])[next[static_cast<size_t>(best)]].input.tick))
        best = static_cast<int>(i);
    if (best < 0 || f_->failed()) return;  // the first error is kept; close() reports it
    const size_t b = static_cast<size_t>(best);
    row(best, (*per_agent[b])[next[b]++]);
  }
}

void FlightLog::row(int id, const TapeStep& r) {
  const EstimatorInput& in = r.input;
  // %.17g: every double reads back to the same bits, so a replay can reproduce the run exactly.
  {
    f_->printf("%.17g,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%.17g,%.17g",
               static_cast<double>(in.tick) / s_.prefs.sim_hz, id, in.truth.x_m, in.truth.y_m, r.est_x_m, r.est_y_m,
               r.sp_x_m, r.sp_y_m, r.pxx, r.pxy, r.pyy, r.est_vx_mps, r.est_vy_mps, r.bias_x_mps2, r.bias_y_mps2,
               r.in_zone, in.ax_mps2, in.ay_mps2);
    // Deck B's ranges, R and counters are the drone's: empty for a simulated flight.
    f_->write(",,,,,,,,,,,,,,,,,,,,");
    if (in.dt_s > 0)
      f_->printf(",%.17g", in.dt_s);
    else
      f_->write(",");
    if (in.tdoa)
      f_->printf(",%d,%d,%.17g", in.tdoa_pair.anchor_i, in.tdoa_pair.anchor_j, in.tdoa_pair.d_m);
    else
      f_->write(",,,");
    f_->write(",");
    for (size_t k = 0; k < in.twr.size(); ++k) {
      const TwrDelivery& w = in.twr[k];
      f_->printf("%s%d:%.17g:%.17g:%.17g:%.17g:%.17g:%.17g", k ? ";" : "", w.sender, w.range_m, w.peer_x_m, w.peer_y_m,
                 w.peer_pxx, w.peer_pxy, w.peer_pyy);
    }
    const size_t i = static_cast<size_t>(id);
    if (!started_[i]) {
      started_[i] = true;
      const AgentView& e = initial_[i];
      f_->printf(",%.17g,%.17g,%.17g,%.17g\n", e.est_x_m, e.est_y_m, e.est_vx_mps, e.est_vy_mps);
    } else {
      f_->write(",,,,\n");
    }
  }
}

void FlightLog::close() {
  if (own_) own_->finish();
}

}  // namespace uwbsim
