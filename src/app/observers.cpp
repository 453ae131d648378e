#include "observers.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "uwbsim/error.h"

#ifdef UWBSIM_ANIMATION
#include "../viz/viz.h"
#endif
#ifdef UWBSIM_LCM
#include "../telemetry/lcm_observer.h"
#endif

namespace uwbsim {

bool animation_available() {
#ifdef UWBSIM_ANIMATION
  return true;
#else
  return false;
#endif
}

std::vector<std::unique_ptr<Observer>> make_observers(const ViewOptions& v, const Scenario& s) {
  const Params& p = s.prefs;
  const std::string where = "command line";
  std::vector<std::unique_ptr<Observer>> obs;
  if ((v.window || !v.screenshot_path.empty()) && !animation_available())
    throw InputError(where, v.window ? "window" : "--screenshot", "this build has no animation", "a build made with ANIMATION=ON");
  if (v.screenshot_at_s >= 0 && v.screenshot_path.empty()) throw InputError(where, "--at", "given without --screenshot", "--screenshot FILE.png --at T");
  if (!v.screenshot_path.empty() && v.screenshot_at_s > p.duration_s) {
    char b[128];
    std::snprintf(b, sizeof b, "%g s is after the end of the run (duration_s = %g s)", v.screenshot_at_s, p.duration_s);
    throw InputError(where, "--at", b, "a time between 0 and duration_s");
  }
  if (v.lcm_hz != 0 && v.lcm_url.empty()) throw InputError(where, "--lcm-hz", "given without --lcm", "--lcm URL --lcm-hz HZ");
#ifdef UWBSIM_LCM
  // Telemetry first: it is opened before the window so that a bad URL fails before anything appears.
  if (!v.lcm_url.empty()) obs.push_back(telemetry::make_lcm_observer(v.lcm_url, {v.lcm_hz, resolved_params_xml(p)}, p));
#else
  if (!v.lcm_url.empty())
    throw InputError(where, "--lcm", "this build has no LCM telemetry", "a build with LCM (apt-get install liblcm-dev liblcm-bin)");
#endif
#ifdef UWBSIM_ANIMATION
  if (!v.screenshot_path.empty()) obs.push_back(viz::make_screenshot_observer(s, v.screenshot_path, v.screenshot_at_s));
  else if (v.window) {
    viz::WindowOptions wo;
    wo.stay_open_at_end = !v.exit_at_end;
    obs.push_back(viz::make_window_observer(s, wo));
  }
#endif
  return obs;
}

}  // namespace uwbsim
