// A recorded flight through the drone's own filter (src/realflight/crazyflie_replay.*, issue 21 item 4):
// the synthetic flight of synthetic_flight.h is recovered within its noise by upstream's Kalman filter fed
// as the drone would be; the tape is in the drone's units and frames; the replay is deterministic; the
// combinations it cannot mean exit 2 naming the key, with nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "realflight/crazyflie_replay.h"
#include "synthetic_flight.h"
#include "test_util.h"
#include "uwbsim/error.h"

namespace uwbsim {
namespace {

using namespace synthflight;

#ifdef UWBSIM_HAVE_CRAZYFLIE

std::shared_ptr<const Scenario> cf_scenario(std::initializer_list<std::string> extra = {}) {
  Params p = test::params();
  for (const char* s : {"estimator=crazyflie", "ekf_sigma_tdoa_m=0.05"}) apply_override(p, s, "test");
  for (const std::string& s : extra) apply_override(p, s, "test");
  return compile_scenario(p, "test");
}

class RealFlightCrazyflieBuild : public ::testing::TestWithParam<const char*> {};

// Both builds of upstream's filter: the quadrotor's (thrust along body z in the air) and the general-purpose
// tracker's (the whole accelerometer); the synthetic quadrotor has no drag, so both models hold exactly.
TEST_P(RealFlightCrazyflieBuild, SyntheticFlightIsRecoveredWithinItsNoise) {
  const std::string d = write_flight(std::string("rfcf_synth_") + GetParam());
  const realflight::Flight f = realflight::load_flight(d);
  const auto s = cf_scenario({std::string("real_cf_build=") + GetParam()});
  const realflight::Inputs in = realflight::from_flight(f, realflight::build_settings(s->prefs), "test");
  const realflight::FlightResult r = realflight::run_crazyflie(*s, f, in, true);
  EXPECT_EQ(r.estimator, "crazyflie");
  EXPECT_EQ(r.filter_resets, 0);
  EXPECT_GT(r.tof_applied, 500);  // 20 Hz over ~33 s
  // 100 Hz of 5 cm TDOA over 8 anchors with an exact IMU: centimetres (measured 1.8 cm, p95 3.4 cm).
  EXPECT_LT(r.rmse_m, 0.03) << "nees " << r.nees;
  EXPECT_LT(r.p95_err_m, 0.06);
  // The outlier filter keeps |error| < 2.5 sigma: 1.2 % of a Gaussian, plus what the 9 cm between the
  // ToF's height and the tag's (below) adds to the residuals (measured 5.2 %).
  EXPECT_LT(r.tdoa_rejected, r.tdoa_applied * 8 / 100) << r.tdoa_applied;
  EXPECT_GT(r.nees, 0.2);
  EXPECT_LT(r.nees, 8.0);
  EXPECT_GT(r.airborne_s, 30.0);
  // The filter's height is its own: upstream's models have no lever arm, and the ToF (sigma 2.5 mm,
  // zranger2.c) outweighs the TDOA, so z is the body's height the ToF sees, not the tag's 9 cm above.
  double ez = 0;
  int n = 0;
  for (const realflight::LogRow& row : r.log)
    if (row.airborne) {
      ez += (row.tag_z_m - row.true_z_m) * (row.tag_z_m - row.true_z_m);
      ++n;
    }
  EXPECT_LT(std::sqrt(ez / n), 0.01);
  // The same scores as the EKF's (one FlightScorer): the residuals against the truth are the written noise.
  EXPECT_NEAR(r.all_pairs.mad_sigma_m, kSigmaTdoa, 0.006);
}
INSTANTIATE_TEST_SUITE_P(Builds, RealFlightCrazyflieBuild, ::testing::Values("quadrotor", "general_purpose"));

TEST(RealFlightCrazyflie, TapeIsInTheDronesUnitsAndFrames) {
  const std::string d = write_flight("rfcf_tape");
  const realflight::Flight f = realflight::load_flight(d);
  const auto s = cf_scenario({"flow=off"});
  const realflight::Inputs in = realflight::from_flight(f, realflight::build_settings(s->prefs), "test");
  realflight::CrazyflieTapeCounts c;
  const crazyflie::RecordedTape t = realflight::crazyflie_tape(*s, f, in, c);
  // The start: the truth tag at take-off (the one use of the truth), the take-off of the EKF's rule.
  EXPECT_EQ(t.start_s, in.takeoff_s);
  const Vec3 tag = tag_of(in.takeoff_s);
  EXPECT_NEAR(t.x_m, tag.x, 2e-3);
  EXPECT_NEAR(t.y_m, tag.y, 2e-3);
  EXPECT_NEAR(t.z_m, tag.z, 2e-3);
  // The IMU after take-off, every sample, in g and deg/s, body frame as logged.
  ASSERT_FALSE(t.imu.empty());
  EXPECT_GT(t.imu.front().t_s, in.takeoff_s);
  size_t k = 0;
  while (f.imu[k].t_s <= in.takeoff_s) ++k;
  EXPECT_EQ(t.imu.size(), f.imu.size() - k);
  EXPECT_DOUBLE_EQ(t.imu[0].acc_g[2], f.imu[k].acc_mps2.z / 9.81);
  EXPECT_DOUBLE_EQ(t.imu[0].gyro_dps[1], f.imu[k].gyro_radps.y * 180.0 / M_PI);
  const auto& hover = t.imu[static_cast<size_t>((Path::kRest + Path::kClimb + 1.0 - in.takeoff_s) * 1000)];
  EXPECT_NEAR(hover.acc_g[2], 1.0, 1e-3);  // hovering: thrust = 1 g along body z
  // TDOA: anchor 0 = A, anchor 1 = B, distanceDiff as logged (|p - a_B| - |p - a_A|, mm_tdoa's d1 - d0).
  ASSERT_EQ(t.tdoa.size(), in.tdoa.size());
  const crazyflie::RecordedTdoa& m = t.tdoa[10];
  EXPECT_EQ(m.anchor0_m[2], in.anchors[static_cast<size_t>(in.tdoa[10].a)].z);
  EXPECT_EQ(m.anchor1_m[0], in.anchors[static_cast<size_t>(in.tdoa[10].b)].x);
  const Vec3 p = tag_of(m.t_s);
  const double d1 = std::hypot(p.x - m.anchor1_m[0], p.y - m.anchor1_m[1], p.z - m.anchor1_m[2]);
  const double d0 = std::hypot(p.x - m.anchor0_m[0], p.y - m.anchor0_m[1], p.z - m.anchor0_m[2]);
  EXPECT_NEAR(m.distance_diff_m, d1 - d0, 0.25);  // within 5 sigma of the written noise
  EXPECT_EQ(m.std_dev_m, 0.05);
  // ToF: the ranges as logged with zranger2's noise model; the estimate read at every step.
  EXPECT_TRUE(c.tof);
  ASSERT_FALSE(t.tof.empty());
  EXPECT_LT(t.tof.front().std_dev_m, 0.003);  // 2.5 mm below 2.5 m
  EXPECT_EQ(t.sample_t_s.size(), in.steps.size());
  // real_height_m replaces the ToF, as for the EKF.
  const auto s2 = cf_scenario({"real_height_m=1.2"});
  const realflight::Inputs in2 = realflight::from_flight(f, realflight::build_settings(s2->prefs), "test");
  EXPECT_TRUE(realflight::crazyflie_tape(*s2, f, in2, c).tof.empty());
  EXPECT_FALSE(c.tof);
}

TEST(RealFlightCrazyflie, IsDeterministic) {
  const std::string d = write_flight("rfcf_det");
  const realflight::Flight f = realflight::load_flight(d);
  const auto s = cf_scenario();
  const realflight::Inputs in = realflight::from_flight(f, realflight::build_settings(s->prefs), "test");
  const realflight::FlightResult a = realflight::run_crazyflie(*s, f, in, true);
  const realflight::FlightResult b = realflight::run_crazyflie(*s, f, in, true);
  EXPECT_EQ(realflight::result_log_csv(a), realflight::result_log_csv(b));
  EXPECT_EQ(a.rmse_m, b.rmse_m);
  EXPECT_EQ(a.nees, b.nees);
}

TEST(RealFlightCrazyflie, BadCombinationsExit2AndWriteNothing) {
  const std::string d = write_flight("rfcf_bad");
  const std::string sum = d + "/out.json";
  const std::string cf = " --set estimator=crazyflie --set ekf_sigma_tdoa_m=0.05 --summary '" + sum + "' --quiet";
  // The twin's inputs are the 2-D EKF's: refused naming 'estimator'.
  test::Proc r = test::run_binary("--twin '" + d + "' --seed 1" + cf);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("'estimator'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("twin"), std::string::npos) << r.out;
  // A robust mode: upstream has its own outlier filter (conf/real_flights.xml sets huber).
  r = test::run_binary("--conf conf/real_flights.xml --real-flight '" + d + "'" + cf);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("'robust'"), std::string::npos) << r.out;
  // flow=on without flow.csv, and no ToF without a commanded height (the take-off rule needs one).
  r = test::run_binary("--real-flight '" + d + "' --set flow=on" + cf);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("flow"), std::string::npos) << r.out;
  // A build of the drone's filter asked of the agent's EKF.
  r = test::run_binary("--real-flight '" + d + "' --set real_cf_build=general_purpose --summary '" + sum + "' --quiet");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("'real_cf_build'"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(sum).good());
  // The good run writes the same summary keys as the EKF's, and says which estimator ran.
  r = test::run_binary("--conf conf/real_flights.xml --set robust=off --real-flight '" + d + "'" + cf);
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string j = test::slurp(sum);
  for (const char* key : {"\"rmse_m\"", "\"nees\"", "\"airborne_s\"", "\"tdoa_applied\"", "\"tdoa_rejected\"",
                          "\"residual_per_pair\"", "\"estimator\": \"crazyflie\"", "\"filter_resets\": 0"})
    EXPECT_NE(j.find(key), std::string::npos) << key << "\n" << j;
}

#else

TEST(RealFlightCrazyflie, RefusesWithoutTheFixture) {
  const std::string d = write_flight("rfcf_nofixture");
  const test::Proc r = test::run_binary("--real-flight '" + d + "' --set estimator=crazyflie --quiet");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("fixture"), std::string::npos) << r.out;
}

#endif

}  // namespace
}  // namespace uwbsim
