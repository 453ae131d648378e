// DS-TWR time of flight: known distance -> range, clock drift, 40-bit wrap,
// inconsistent timestamps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

extern "C" {
#include "uwb_dstwr.h"
}

namespace {

constexpr double kTicksPerUs = UWB_DW_TICKS_PER_US;
constexpr uint64_t kMask = UWB_DW_TICKS_MASK;

// Synthesise an exchange: true ToF for d_m, reply delays in us, responder
// clock offset/drift relative to the initiator.
uwb_dstwr_timestamps_t Exchange(double d_m, uint64_t a0, uint64_t b0, double ppm_b, double reply_b_us = 400,
                                double reply_a_us = 1500) {
  const double tof = d_m / UWB_DW_METERS_PER_TICK;
  const double kb = 1.0 + ppm_b * 1e-6;
  // true times in initiator ticks
  const double t_poll = 0, t_poll_rx = tof;
  const double t_ans = t_poll_rx + reply_b_us * kTicksPerUs, t_ans_rx = t_ans + tof;
  const double t_fin = t_ans_rx + reply_a_us * kTicksPerUs, t_fin_rx = t_fin + tof;
  auto a = [&](double t) { return (a0 + static_cast<uint64_t>(std::llround(t))) & kMask; };
  auto b = [&](double t) { return (b0 + static_cast<uint64_t>(std::llround(t * kb))) & kMask; };
  uwb_dstwr_timestamps_t ts{};
  ts.t_tx_poll_ticks = a(t_poll);
  ts.t_rx_answer_ticks = a(t_ans_rx);
  ts.t_tx_final_ticks = a(t_fin);
  ts.t_rx_poll_ticks = b(t_poll_rx);
  ts.t_tx_answer_ticks = b(t_ans);
  ts.t_rx_final_ticks = b(t_fin_rx);
  return ts;
}

TEST(UwbDstwr, TicksDiffWraps) {
  EXPECT_EQ(uwb_dw_ticks_diff(5, kMask - 4), 10u);
  EXPECT_EQ(uwb_dw_ticks_add(kMask - 4, 10), 5u);
  EXPECT_EQ(uwb_dw_ticks_diff(100, 40), 60u);
}

TEST(UwbDstwr, KnownDistancesGiveRange) {
  for (double d : {0.0, 0.5, 3.0, 12.345, 40.0}) {
    const auto ts = Exchange(d, 1000, 777777, 0.0);
    float r = -1;
    ASSERT_EQ(uwb_dstwr_range_m(&ts, 0.0f, &r), UWB_DSTWR_OK) << d;
    EXPECT_NEAR(r, d, 0.01) << d;
  }
}

TEST(UwbDstwr, ClockDriftCancelsToFirstOrder) {
  // +-20 ppm crystals; SS-TWR would be off by ~ppm * reply time (1 ms -> 3 m * 1e-5 ...) while DS-TWR stays < 1 cm
  for (double ppm : {-20.0, -5.0, 5.0, 20.0}) {
    const auto ts = Exchange(7.5, 42, 123456789, ppm, 350, 1500);
    float r = 0;
    ASSERT_EQ(uwb_dstwr_range_m(&ts, 0.0f, &r), UWB_DSTWR_OK);
    EXPECT_NEAR(r, 7.5, 0.01) << ppm;
  }
}

TEST(UwbDstwr, FortyBitWrapInsideTheExchange) {
  // Both clocks wrap between Poll and Final.
  const uint64_t a0 = kMask - static_cast<uint64_t>(800 * kTicksPerUs);
  const uint64_t b0 = kMask - static_cast<uint64_t>(300 * kTicksPerUs);
  const auto ts = Exchange(5.0, a0, b0, 10.0);
  EXPECT_LT(ts.t_tx_final_ticks, ts.t_tx_poll_ticks);  // the initiator really wrapped
  EXPECT_LT(ts.t_rx_final_ticks, ts.t_rx_poll_ticks);
  float r = 0;
  ASSERT_EQ(uwb_dstwr_range_m(&ts, 0.0f, &r), UWB_DSTWR_OK);
  EXPECT_NEAR(r, 5.0, 0.01);
}

TEST(UwbDstwr, AntennaDelayIsRemoved) {
  auto ts = Exchange(2.0, 0, 0, 0.0);
  const uint64_t ant = 32872;  // path delay seen on both receptions
  ts.t_rx_answer_ticks = (ts.t_rx_answer_ticks + ant) & kMask;
  ts.t_rx_poll_ticks = (ts.t_rx_poll_ticks + ant) & kMask;
  ts.t_rx_final_ticks = (ts.t_rx_final_ticks + ant) & kMask;
  float r = 0;
  ASSERT_EQ(uwb_dstwr_range_m(&ts, static_cast<float>(ant), &r), UWB_DSTWR_OK);
  EXPECT_NEAR(r, 2.0, 0.01);
}

TEST(UwbDstwr, SmallNegativeClampsLargeNegativeRejected) {
  const auto ts = Exchange(0.2, 0, 0, 0.0);
  float r = -1;
  // antenna delay 0.5 m too large -> -0.3 m -> clamped to 0
  ASSERT_EQ(uwb_dstwr_range_m(&ts, static_cast<float>(0.5 / UWB_DW_METERS_PER_TICK), &r), UWB_DSTWR_OK);
  EXPECT_EQ(r, 0.0f);
  r = 42;
  EXPECT_EQ(uwb_dstwr_range_m(&ts, static_cast<float>(5.0 / UWB_DW_METERS_PER_TICK), &r), UWB_DSTWR_ERR_NEGATIVE);
  EXPECT_EQ(r, 42);
}

TEST(UwbDstwr, InconsistentTimestampsRejected) {
  auto ts = Exchange(3.0, 0, 0, 0.0);
  float tof = 0;
  auto bad = ts;
  bad.t_tx_final_ticks = bad.t_rx_answer_ticks;  // zero reply
  EXPECT_EQ(uwb_dstwr_tof_ticks(&bad, &tof), UWB_DSTWR_ERR_INTERVAL);
  bad = ts;
  bad.t_rx_final_ticks = (bad.t_tx_answer_ticks + (uint64_t(1) << 32)) & kMask;  // 67 ms: stale
  EXPECT_EQ(uwb_dstwr_tof_ticks(&bad, &tof), UWB_DSTWR_ERR_INTERVAL);
  bad = ts;
  bad.t_rx_answer_ticks = bad.t_tx_poll_ticks + 10;  // round shorter than the reply
  bad.t_tx_final_ticks = bad.t_rx_answer_ticks + 1000;
  EXPECT_EQ(uwb_dstwr_tof_ticks(&bad, &tof), UWB_DSTWR_ERR_ORDER);
  EXPECT_EQ(uwb_dstwr_tof_ticks(nullptr, &tof), UWB_DSTWR_ERR_ARG);
  EXPECT_EQ(uwb_dstwr_range_m(&ts, 0, nullptr), UWB_DSTWR_ERR_ARG);
}

}  // namespace
