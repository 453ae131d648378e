#include "uwbsim/observers.h"

#include "uwbsim/error.h"

namespace uwbsim {

bool animation_available() {
#ifdef UWBSIM_ANIMATION
  return true;
#else
  return false;
#endif
}

std::vector<std::unique_ptr<Observer>> make_observers(const ViewOptions& v, const Params&) {
  std::vector<std::unique_ptr<Observer>> obs;
  if ((v.window || !v.screenshot_path.empty()) && !animation_available())
    throw InputError("command line", v.window ? "window" : "--screenshot", "this build has no animation",
                     "a build made with ANIMATION=ON");
  if (!v.lcm_url.empty()) throw InputError("command line", "--lcm", "this build has no LCM telemetry", "a build with LCM");
  return obs;
}

}  // namespace uwbsim
