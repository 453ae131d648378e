#include "real_flight_cli.h"

#include <cstdio>
#include <vector>

#include "../io/outputs.h"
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
  // The flight's obstacles are the channel's (SPEC 10): the twin draws NLOS errors on them, nlos_map knows them.
  if (!f.obstacles.empty() && prefs.channel == "fitted" && prefs.obstacles.empty())
    apply_override(prefs, "obstacles=" + realflight::obstacles_preference(f, o.dir), o.dir + "/obstacles.csv");
  const std::shared_ptr<const Scenario> s = compile_scenario(prefs, o.conf);
  const realflight::BuildSettings b = realflight::build_settings(s->prefs);
  const realflight::Inputs in = o.twin ? realflight::twin_inputs(*s, f, b, "command line")
                                       : realflight::from_flight(f, b, "command line");
  realflight::FlightResult r = realflight::run_estimator(*s, in, !o.log.empty());
  r.seed = s->prefs.seed;
  if (!o.log.empty()) write_file_atomically(o.log, realflight::result_log_csv(r));
  if (!o.summary.empty()) {
    try {
      write_file_atomically(o.summary, realflight::result_json(*s, r));
    } catch (...) {
      if (!o.log.empty()) std::remove(o.log.c_str());  // all or nothing
      throw;
    }
  }
  if (!o.quiet) std::fputs(realflight::result_table(r).c_str(), stdout);
  return 0;
}

}  // namespace uwbsim
