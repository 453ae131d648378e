// Real flights (issue 19, src/realflight/): a synthetic flight written here (known 3-D anchors and path, a
// quadrotor's consistent attitude, TDOA noise of a known law) is recovered within its noise; the TDOA sign,
// the lever arm and the frames are each pinned; the twin's trajectory is the truth path; missing, truncated
// and malformed files exit 2 naming file:line:column with nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "realflight/attitude.h"
#include "realflight/estimate.h"
#include "realflight/flight.h"
#include "realflight/inputs.h"
#include "realflight/twin.h"
#include "core/obstacles_text.h"
#include "synthetic_flight.h"
#include "test_util.h"
#include "uwbsim/error.h"
#include "uwbsim/rng.h"

namespace uwbsim {
namespace {

using namespace synthflight;
using realflight::Quat;
using realflight::Vec3;

std::shared_ptr<const Scenario> filter_scenario(std::initializer_list<std::string> extra = {}) {
  // The IMU is exact, but the attitude filter is not: on the circle its tilt lags (the accelerometer of a
  // quadrotor only sees thrust), so the world acceleration misses part of the centripetal one. The bias
  // states absorb that slowly varying leak (docs/real_flights.md "Attitude"), as on the real flights.
  std::vector<std::string> sets = {"ekf_sigma_tdoa_m=0.05", "sigma_tdoa_m=0.05", "ekf_accel_noise_sigma_mps2=0.05",
                                   "ekf_accel_model_mps2=0.3", "ekf_bias_walk_mps2_sqrt_s=0.05", "ekf_accel_bias_sigma_mps2=0.1"};
  Params p = test::params();
  for (const std::string& s : sets) apply_override(p, s, "test");
  for (const std::string& s : extra) apply_override(p, s, "test");
  return compile_scenario(p, "test");
}

TEST(RealFlight, SyntheticFlightIsRecoveredWithinItsNoise) {
  const std::string d = write_flight("rf_synth");
  const realflight::Flight f = realflight::load_flight(d);
  const auto s = filter_scenario();
  const realflight::Inputs in = realflight::from_flight(f, realflight::build_settings(s->prefs), "test");
  // Take-off found from the ToF (0.2 m is reached ~0.7 s into the climb), never before the climb.
  EXPECT_GT(in.takeoff_s, Path::kRest + 0.3);
  EXPECT_LT(in.takeoff_s, Path::kRest + 1.2);
  const realflight::FlightResult r = realflight::run_estimator(*s, in, false);
  // The residuals against the truth are the written noise: median 0, MAD-sigma 0.05 (n ~ 3000: +-5 %).
  EXPECT_NEAR(r.all_pairs.median_m, 0.0, 0.005);
  EXPECT_NEAR(r.all_pairs.mad_sigma_m, kSigmaTdoa, 0.006);
  EXPECT_EQ(in.tdoa_impossible, 0);
  EXPECT_EQ(r.tdoa_rejected, 0);
  // The position within the noise: 100 Hz of 5 cm TDOA over 8 anchors gives ~1-2 cm; NEES near 2.
  EXPECT_LT(r.rmse_m, 0.04) << "nees " << r.nees;
  EXPECT_GT(r.nees, 0.3);
  EXPECT_LT(r.nees, 6.0);
  EXPECT_GT(r.airborne_s, 30.0);
}

TEST(RealFlight, TdoaSignIsBMinusA) {
  // tdoa_m = |p - a_B| - |p - a_A| (util-flights.md).
  const Vec3 p{0, 0, 0}, a{1, 0, 0}, b{3, 0, 0};
  EXPECT_DOUBLE_EQ(realflight::tdoa_model_m(p, a, b), 2.0);
  // The flipped file is far from the model: its residual MAD is many times the noise, and the fit fails.
  const std::string d = write_flight("rf_flip", true);
  const auto s = filter_scenario();
  const realflight::Flight f = realflight::load_flight(d);
  const realflight::FlightResult r =
      realflight::run_estimator(*s, realflight::from_flight(f, realflight::build_settings(s->prefs), "test"), false);
  EXPECT_GT(r.all_pairs.mad_sigma_m, 10 * kSigmaTdoa);
  EXPECT_GT(r.rmse_m, 0.3);
}

TEST(RealFlight, LeverArmIsRotatedFromTheBodyFrame) {
  // Yaw +90 deg: body x -> world y, body y -> world -x; z unchanged.
  const Quat yaw90{0, 0, std::sin(kPi / 4), std::cos(kPi / 4)};
  const Vec3 l = realflight::rotate(yaw90, realflight::kTagLeverBody_m);
  EXPECT_NEAR(l.x, -0.00127, 1e-12);
  EXPECT_NEAR(l.y, -0.01245, 1e-12);
  EXPECT_NEAR(l.z, 0.0908, 1e-12);
  // In the inputs: at rest (level, yaw 0) the step's lever is the body lever's horizontal part and the
  // tag's height is the ToF's plus 0.0908 m.
  const std::string d = write_flight("rf_lever");
  const auto s = filter_scenario();
  const realflight::Inputs in =
      realflight::from_flight(realflight::load_flight(d), realflight::build_settings(s->prefs), "test");
  const realflight::StepInput& st = in.steps.back();  // the circle: level within ~1.5 deg
  EXPECT_NEAR(std::hypot(st.lever_x_m, st.lever_y_m), std::hypot(-0.01245, 0.00127), 0.002);
  EXPECT_NEAR(st.tag_z_m, 1.2 + 0.0908, 0.01);
}

TEST(RealFlight, MahonyFindsTiltAndYawSense) {
  // A static IMU pitched +10 deg about +y (its specific force R^T g reads -g sin(pitch) on body x) converges to it.
  const double pitch = 10 * kPi / 180;
  const Vec3 f{-kG * std::sin(pitch), 0, kG * std::cos(pitch)};  // R^T g for q = pitch about +y
  realflight::Mahony m;
  m.init_from_accel({0, 0, kG});  // start level: the filter must find the tilt
  for (int k = 0; k < 20000; ++k) m.update({0, 0, 0}, f, 0.001);
  const Vec3 up = realflight::rotate(m.q(), f);  // the measured specific force in the world: straight up
  EXPECT_NEAR(up.x / kG, 0.0, 2e-3);
  EXPECT_NEAR(up.y / kG, 0.0, 2e-3);
  // A positive body z rate turns the yaw positive (counter-clockwise seen from above).
  realflight::Mahony y;
  y.init_from_accel({0, 0, kG});
  for (int k = 0; k < 1000; ++k) y.update({0, 0, 0.5}, {0, 0, kG}, 0.001);
  EXPECT_NEAR(realflight::yaw_of(y.q()), 0.5, 1e-6);
}

TEST(RealFlight, WorldAccelerationHasGravityRemoved) {
  const std::string d = write_flight("rf_acc");
  const auto s = filter_scenario();
  const realflight::Inputs in =
      realflight::from_flight(realflight::load_flight(d), realflight::build_settings(s->prefs), "test");
  // In the hover (level, at rest in the air) the world-frame acceleration is 0: gravity is removed.
  int n = 0;
  for (const realflight::StepInput& st : in.steps) {
    if (st.t_s < Path::kRest + Path::kClimb + 0.5 || st.t_s > Path::kRest + Path::kClimb + Path::kHover - 0.1) continue;
    EXPECT_LT(std::hypot(st.ax_mps2, st.ay_mps2), 0.02) << st.t_s;
    ++n;
  }
  EXPECT_GT(n, 300);
  // On the circle it points inward (centripetal), though the attitude filter's lag leaves only part of it.
  double dot = 0;
  for (const realflight::StepInput& st : in.steps) {
    if (st.t_s < 20) continue;
    const Vec3 p = Path::p(st.t_s);
    dot += -(p.x * st.ax_mps2 + p.y * st.ay_mps2);
  }
  EXPECT_GT(dot, 0);
}

TEST(RealFlight, BodyFrameGoesToTheWorldFrameThroughTheYaw) {
  // Yawed +90 deg by the gyro, a specific force along body x (a forward push of 1 m/s^2 on top of g, the
  // body level) is a world +y acceleration.
  realflight::Mahony m;
  m.init_from_accel({0, 0, kG});
  for (int k = 0; k < 1000; ++k) m.update({0, 0, kPi / 2}, {0, 0, kG}, 0.001);
  EXPECT_NEAR(realflight::yaw_of(m.q()), kPi / 2, 1e-6);
  const Vec3 a = realflight::rotate(m.q(), {1.0, 0, kG});
  EXPECT_NEAR(a.x, 0.0, 1e-6);
  EXPECT_NEAR(a.y, 1.0, 1e-6);
  EXPECT_NEAR(a.z, kG, 1e-6);
}

TEST(RealFlight, TwinTrajectoryIsTheTruthPath) {
  const std::string d = write_flight("rf_twin");
  const realflight::Flight f = realflight::load_flight(d);
  const std::vector<Waypoint> w = realflight::truth_waypoints(f, false);
  const Trajectory path(w);
  size_t h = 0;
  for (const Waypoint& k : w) {  // the knots are the truth
    const realflight::PoseSample p = realflight::truth_at(f, k.t_s, h);
    EXPECT_DOUBLE_EQ(k.x_m, p.p_m.x);
    EXPECT_DOUBLE_EQ(k.y_m, p.p_m.y);
  }
  double worst = 0;  // and between them the spline stays on the truth samples (but the last second: the
  // open spline ends at rest, where a real flight ends, and this synthetic one is still on its circle)
  for (const realflight::PoseSample& p : f.truth) {
    if (p.t_s > Path::kEnd - 1) break;
    const TrajSample s = path.sample(p.t_s);
    worst = std::max(worst, std::hypot(s.x_m - p.p_m.x, s.y_m - p.p_m.y));
  }
  EXPECT_LT(worst, 0.002);
  // The twin flies it: its scored truth is the path at the tag.
  const auto s = filter_scenario({"seed=3"});
  const realflight::Inputs in = realflight::twin_inputs(*s, f, realflight::build_settings(s->prefs), "test");
  for (size_t k = 0; k < in.steps.size(); k += 997) {
    const Vec3 t = tag_of(in.steps[k].t_s);
    EXPECT_NEAR(in.steps[k].truth_tag_x_m, t.x, 0.003);
    EXPECT_NEAR(in.steps[k].truth_tag_y_m, t.y, 0.003);
  }
  // Its TDOA residuals follow the preferences' law (sigma_tdoa_m = 0.05) and the filter recovers it.
  const realflight::FlightResult r = realflight::run_estimator(*s, in, false);
  EXPECT_NEAR(r.all_pairs.mad_sigma_m, kSigmaTdoa, 0.006);
  EXPECT_LT(r.rmse_m, 0.04);
  // Deterministic: the same seed gives the same bits, another seed other ones.
  const realflight::FlightResult again = realflight::run_estimator(*s, realflight::twin_inputs(*s, f, realflight::build_settings(s->prefs), "test"), false);
  EXPECT_EQ(again.rmse_m, r.rmse_m);
  const auto s4 = filter_scenario({"seed=4"});
  EXPECT_NE(realflight::run_estimator(*s4, realflight::twin_inputs(*s4, f, realflight::build_settings(s4->prefs), "test"), false).rmse_m,
            r.rmse_m);
}

TEST(RealFlight, TwinTakesTheConstellationsCalibrationInPlaceOfTheDraws) {
  // err_tdoa_calibration_file (docs/real_flights.md): every twin TDOA of pair (A, B) carries o_B - o_A + c_AB of
  // the file, the same for every seed, whatever err_tdoa_anchor_offset_sigma_m says; anchors by anchors.csv row.
  const std::string d = write_flight("rf_twin_cal");
  const realflight::Flight f = realflight::load_flight(d);
  const double o[8] = {0.11, -0.04, 0.02, 0.0, -0.09, 0.05, 0.01, -0.06};
  std::string body = "kind,a,b,offset_m\n";
  for (int j = 0; j < 8; ++j) body += "anchor," + std::to_string(j) + ",," + std::to_string(o[j]) + "\n";
  body += "pair,0,1,0.03\npair,1,0,-0.02\n";
  std::ofstream(d + "/cal.csv") << body;
  std::string anchors = "anchors=";  // the flight's anchors are the scenario's, as --twin sets them
  for (const realflight::Anchor& an : f.anchors)
    anchors += (anchors.size() > 8 ? "; " : "") + std::to_string(an.p_m.x) + "," + std::to_string(an.p_m.y);
  auto twin = [&](const std::string& seed, bool cal) {
    const auto s = filter_scenario({anchors, "sigma_tdoa_m=0", "err_tdoa_anchor_offset_sigma_m=0.3", "seed=" + seed,
                                    cal ? "err_tdoa_calibration_file=" + d + "/cal.csv" : "err_tdoa_calibration_file="});
    return realflight::twin_inputs(*s, f, realflight::build_settings(s->prefs), "test");
  };
  const realflight::Inputs a = twin("3", true), b = twin("4", true), c = twin("3", false);
  ASSERT_GT(a.tdoa.size(), 1000u);
  ASSERT_EQ(a.tdoa.size(), b.tdoa.size());
  int n01 = 0, n10 = 0;
  bool drawn_differ = false;
  for (size_t k = 0; k < a.tdoa.size(); ++k) {
    const realflight::TdoaInput& t = a.tdoa[k];
    const double c_ab = t.a == 0 && t.b == 1 ? 0.03 : t.a == 1 && t.b == 0 ? -0.02 : 0.0;
    n01 += t.a == 0 && t.b == 1;
    n10 += t.a == 1 && t.b == 0;
    EXPECT_NEAR(t.truth_residual_m, o[t.b] - o[t.a] + c_ab, 1e-9) << t.a << "-" << t.b;
    EXPECT_EQ(t.d_m, b.tdoa[k].d_m);  // the same for another seed
    drawn_differ = drawn_differ || std::fabs(c.tdoa[k].truth_residual_m - t.truth_residual_m) > 1e-6;
  }
  EXPECT_GT(n01 + n10, 0);  // the flight has pair 0-1 in one order or the other
  EXPECT_TRUE(drawn_differ);  // without the file the offsets are drawn (sigma 0.3 m)
  // A bad file: the program exits 2 naming it, and writes no summary.
  std::ofstream(d + "/bad.csv") << "kind,a,b,offset_m\nanchor,0,,0.1\n";
  const test::Proc r = test::run_binary("--twin '" + d + "' --seed 1 --set err_tdoa_calibration_file=" + d +
                                        "/bad.csv --summary '" + d + "/s.json' --quiet");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find(d + "/bad.csv"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("anchor 1 has no offset"), std::string::npos) << r.out;
  EXPECT_TRUE(test::slurp(d + "/s.json").empty());
}

void replace_line(const std::string& path, int line, const std::string& text) {
  std::ifstream in(path);
  std::string all, l;
  for (int k = 1; std::getline(in, l); ++k) all += (k == line ? text : l) + "\n";
  in.close();
  std::ofstream(path) << all;
}

TEST(RealFlight, ObstaclesCsvGivesTheChannelItsPrisms) {
  // Issue 19: obstacles.csv's z_bottom_m..z_top_m reach the channel as the obstacle's height range.
  const std::string d = write_flight("rf_prism");
  std::ofstream(d + "/obstacles.csv") << "obstacle,corner,x_m,y_m,z_bottom_m,z_top_m\n"
                                         "metal,0,-1,-1,0.0,1.12781\nmetal,1,1,-1,0.0,1.12781\nmetal,2,1,1,0.0,1.12781\n"
                                         "wood_shelf,0,2,2,0.5,2.0\nwood_shelf,1,3,2,0.5,2.0\nwood_shelf,2,3,3,0.5,2.0\n";
  const realflight::Flight f = realflight::load_flight(d);
  ASSERT_EQ(f.obstacles.size(), 2u);
  const std::vector<Obstacle> obs = channel::parse_obstacles_text(realflight::obstacles_preference(f, d), "test");
  ASSERT_EQ(obs.size(), 2u);
  EXPECT_EQ(obs[0].material, "metal");
  EXPECT_EQ(obs[0].z_bottom_m, 0.0);
  EXPECT_NEAR(obs[0].z_top_m, 1.12781, 1e-6);
  EXPECT_EQ(obs[1].material, "wooden_shelf");
  EXPECT_EQ(obs[1].z_bottom_m, 0.5);
  EXPECT_EQ(obs[1].z_top_m, 2.0);
  // Bad heights: exit 2 naming obstacles.csv, the line, the column and the key; nothing written.
  const std::string sum = d + "/s.json";
  auto run = [&]() { return test::run_binary("--twin '" + d + "' --seed 1 --set channel=fitted --summary '" + sum + "' --quiet"); };
  ASSERT_EQ(run().status, 0);
  std::remove(sum.c_str());
  replace_line(d + "/obstacles.csv", 5, "wood_shelf,0,2,2,2.0,2.0");  // z_top = z_bottom
  test::Proc r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("obstacles.csv:5:6: 'z_top_m'"), std::string::npos) << r.out;
  replace_line(d + "/obstacles.csv", 5, "wood_shelf,0,2,2,0.5,inf");  // not finite
  r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("obstacles.csv:5:6: 'z_top_m'"), std::string::npos) << r.out;
  replace_line(d + "/obstacles.csv", 5, "wood_shelf,0,2,2,0.5,2.0");
  replace_line(d + "/obstacles.csv", 6, "wood_shelf,1,3,2,0.4,2.0");  // a corner at another height
  r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("obstacles.csv:6:5: 'z_bottom_m'"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(sum).good());
}

TEST(RealFlight, BadFlightFilesExit2NamingFileLineColumnAndWriteNothing) {
  const std::string d = write_flight("rf_bad");
  const std::string sum = d + "/out.json", log = d + "/out.csv";
  auto run = [&]() {
    return test::run_binary("--real-flight '" + d + "' --summary '" + sum + "' --log '" + log + "' --quiet");
  };
  const test::Proc ok = run();
  ASSERT_EQ(ok.status, 0) << ok.out;
  std::remove(sum.c_str());
  std::remove(log.c_str());
  const std::string tdoa = test::slurp(d + "/tdoa.csv");
  replace_line(d + "/tdoa.csv", 5, "0.100000,1,2,abc");  // malformed: line 5, column 4
  test::Proc r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("tdoa.csv:5:4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tdoa_m"), std::string::npos) << r.out;
  replace_line(d + "/tdoa.csv", 5, "0.100000,1");  // truncated row: 2 fields
  r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("tdoa.csv:5:3"), std::string::npos) << r.out;
  replace_line(d + "/tdoa.csv", 5, "0.100000,1,9,0.5");  // an anchor that is not surveyed
  r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("tdoa.csv:5:3"), std::string::npos) << r.out;
  std::ofstream(d + "/tdoa.csv") << tdoa;
  std::rename((d + "/gt_pose.csv").c_str(), (d + "/gt.moved").c_str());  // missing
  r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("gt_pose.csv"), std::string::npos) << r.out;
  std::rename((d + "/gt.moved").c_str(), (d + "/gt_pose.csv").c_str());
  std::ofstream(d + "/imu.csv") << "t_s,acc_x_mps2,acc_y_mps2\n";  // wrong header
  r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("imu.csv:1:1"), std::string::npos) << r.out;
  std::ofstream(d + "/imu.csv") << "";  // empty (truncated to nothing)
  r = run();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("imu.csv:1"), std::string::npos) << r.out;
  // Nothing was written by any failed run.
  EXPECT_FALSE(std::ifstream(sum).good());
  EXPECT_FALSE(std::ifstream(log).good());
  // A flight without a ToF needs its commanded height.
  const std::string d2 = write_flight("rf_notof");
  std::remove((d2 + "/tof.csv").c_str());
  r = test::run_binary("--real-flight '" + d2 + "' --quiet");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("real_height_m"), std::string::npos) << r.out;
  r = test::run_binary("--real-flight '" + d2 + "' --set real_height_m=1.2 --quiet");
  EXPECT_EQ(r.status, 0) << r.out;
}

}  // namespace
}  // namespace uwbsim
