#include "cf_filter.h"

namespace uwbsim::crazyflie {

std::mutex& upstream_lock() {
  static std::mutex m;
  return m;
}

}  // namespace uwbsim::crazyflie
