// The shared scheme code built as on the Crazyflie (UWB_REAL_IS_FLOAT).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

extern "C" {
#include "uwb_scheme.h"
}

static_assert(sizeof(uwb_real) == sizeof(float), "firmware flavour must be single precision");

namespace {

TEST(UwbSchemeF32, CicuHandComputedInFloat) {
  const uwb_pos_estimate_t self{4, 0, 0.1f, 0.3f, 0.7f};
  const uwb_pos_estimate_t peer{0, 0, 0.0744f, -0.2f, 0.5f};
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CICU, 4.6f, 0.16f, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_NEAR(m.r_m2, 0.12f, 1e-6f);
  EXPECT_NEAR(m.z_m, 4.48f, 1e-5f);
}

TEST(UwbSchemeF32, FloatOverflowIsSkippedNotNaN) {
  const uwb_pos_estimate_t self{2, 0, 3e38f, 0, 3e38f};
  const uwb_pos_estimate_t peer{0, 0, 3e38f, 0, 3e38f};
  uwb_range_meas_t m{};
  const auto st = uwb_scheme_range_meas(UWB_SCHEME_CICU, 2, 0.16f, &self, &peer, &m);
  if (st == UWB_SCHEME_OK) {
    EXPECT_TRUE(std::isfinite(m.z_m) && std::isfinite(m.r_m2));
  } else {
    EXPECT_EQ(st, UWB_SCHEME_SKIP_NONFINITE);
  }
}

}  // namespace
