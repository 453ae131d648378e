// Compiled into uwbsim_core with the other plug-in sources; empty without the fixture.
#ifdef UWBSIM_HAVE_CRAZYFLIE
#include "cf_filter.h"

namespace uwbsim::crazyflie {

std::mutex& upstream_lock() {
  static std::mutex m;
  return m;
}

}  // namespace uwbsim::crazyflie

#endif  // UWBSIM_HAVE_CRAZYFLIE
