#include "real_flight_cli.h"

#include <cstdio>
#include <vector>

#include "../io/outputs.h"
#include "../realflight/crazyflie_replay.h"
#include "../realflight/estimate.h"
#include "../realflight/twin.h"
#include "uwbsim/error.h"
#include "uwbsim/scenario.h"

namespace uwbsim {

int real_flight_main(Params prefs, const RealFlightOptions& o) {
  const char* opt = o.twin ? "--twin" : "--real-flight";
  std::vector<NamedPath> outs, ins{{"--conf", o.conf}, {opt, o.dir}};
  if (!o.summary.empty()) outs.push_back({"--summary", o.summary});
  if (!o.log.empty()) outs.push_back({"--log", o.log});
  for (const NamedPath& p : outs) check_output_path(p.second, p.first);
  check_outputs_distinct(outs, ins);
  const realflight::Flight f = realflight::load_flight(o.dir);
  // The flight's surveyed anchors are the scenario's (x, y; their heights stay with the flight): the
  // persistent errors (errors=measured) and the channel see the flight's geometry.
  {
    std::string a;
    for (const realflight::Anchor& an : f.anchors)
      a += (a.empty() ? "" : "; ") + std::to_string(an.p_m.x) + "," + std::to_string(an.p_m.y);
    apply_override(prefs, "anchors=" + a, o.dir + "/anchors.csv");
  }
  // The flight's obstacles are the channel's (SPEC 10): the twin draws NLOS errors on them, nlos_map knows them.
  if (!f.obstacles.empty() && prefs.channel == "fitted" && prefs.obstacles.empty())
    apply_override(prefs, "obstacles=" + realflight::obstacles_preference(f, o.dir), o.dir + "/obstacles.csv");
  const std::shared_ptr<const Scenario> s = compile_scenario(prefs, o.conf);
  // The agent's EKF (estimate.h) or the drone's own filter (crazyflie_replay.h), scored alike.
  const bool cf = s->prefs.estimator == "crazyflie";
  if (cf)
    realflight::check_crazyflie(*s, o.twin);
  else if (s->prefs.estimator != "uwbsim")
    throw InputError(s->prefs.where_of("estimator", "command line"), "estimator",
                     "'" + s->prefs.estimator + "' is not run on a flight by " + opt, "estimator=uwbsim or crazyflie");
  else if (s->prefs.real_cf_build != "quadrotor")
    throw InputError(s->prefs.where_of("real_cf_build", "command line"), "real_cf_build",
                     "'" + s->prefs.real_cf_build + "' is a build of the drone's filter, not of estimator=uwbsim",
                     "estimator=crazyflie with it, or real_cf_build=quadrotor");
  const realflight::BuildSettings b = realflight::build_settings(s->prefs);
  const realflight::Inputs in = o.twin ? realflight::twin_inputs(*s, f, b, "command line")
                                       : realflight::from_flight(f, b, "command line");
  realflight::FlightResult r = cf ? realflight::run_crazyflie(*s, f, in, !o.log.empty())
                                  : realflight::run_estimator(*s, in, !o.log.empty());
  r.seed = s->prefs.seed;
  OutputTransaction files;  // all or nothing; older files untouched on failure (src/io/outputs.h)
  if (!o.log.empty()) files.text(o.log, realflight::result_log_csv(r));
  if (!o.summary.empty()) files.text(o.summary, realflight::result_json(*s, r));
  files.commit();
  if (!o.quiet) std::fputs(realflight::result_table(r).c_str(), stdout);
  return 0;
}

}  // namespace uwbsim
