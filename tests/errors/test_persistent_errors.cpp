// Errors that persist (issue 20): off draws nothing and changes no bit; each term is what its
// preference says (link fields with the stated spread and correlation, anchor offsets in d_ij,
// antenna delays in TWR); the preset applies its file and is deterministic in every engine.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include "errors/persistent_errors.h"
#include "radio/channel/channel.h"
#include "radio/tdoa_measurement.h"
#include "test_util.h"
#include "uwbsim/error.h"
#include "uwbsim/scenario.h"

namespace uwbsim {
namespace {

TEST(PersistentErrors, OffBuildsNoModelAndChangesNoBit) {
  EXPECT_EQ(test::scenario({})->errors, nullptr);
  EXPECT_EQ(test::scenario({"errors=off"})->errors, nullptr);
  // Knobs of terms that are off (a correlation length, an attitude time, calibration without residual) draw nothing.
  Params a = test::params({"duration_s=10"});
  Params b = test::params({"duration_s=10", "err_link_bias_corr_m=3", "err_attitude_tau_s=9", "err_twr_calibrated=true"});
  EXPECT_EQ(test::run(a).trace_hash, test::run(b).trace_hash);
}

TEST(PersistentErrors, LinkFieldHasItsSpreadAndCorrelation) {
  // Over many links: variance sigma^2 at one point, correlation exp(-(h/L)^2) between points h apart.
  Params p = test::params({"err_link_bias_sigma_m=0.2", "err_link_bias_corr_m=0.5"});
  const int n = 4000;
  double s00 = 0, s01 = 0, s11 = 0, far = 0;
  for (int k = 0; k < n; ++k) {
    const errors::LinkField f = errors::draw_link_field(p, static_cast<uint64_t>(k), k % 8);
    const double a = f.at(1.0, 2.0), b = f.at(1.5, 2.0), c = f.at(4.0, -3.0);
    s00 += a * a;
    s11 += b * b;
    s01 += a * b;
    far += a * c;
  }
  EXPECT_NEAR(std::sqrt(s00 / n), 0.2, 0.01);
  EXPECT_NEAR(s01 / std::sqrt(s00 * s11), std::exp(-1.0), 0.05);  // h = L
  EXPECT_NEAR(far / s00, 0.0, 0.06);
  // One link's field is smooth: 1 cm apart, nearly the same value.
  const errors::LinkField f = errors::draw_link_field(p, 3, 2);
  EXPECT_NEAR(f.at(0.0, 0.0), f.at(0.01, 0.0), 0.01);
}

TEST(PersistentErrors, AnchorOffsetsAndPairBiasEnterTheTdoaDifference) {
  // No noise, only offsets and the separation term: d_ij - truth = o_j - o_i + b(sep) (i < j), antisymmetric.
  auto s = test::scenario({"sigma_tdoa_m=0", "err_tdoa_anchor_offset_sigma_m=0.1", "err_tdoa_sep_bias_m=0.15",
                           "err_tdoa_sep_bias_per_m=-0.02", "err_tdoa_sep_min_m=2", "err_tdoa_sep_max_m=9"});
  ASSERT_NE(s->errors, nullptr);
  const errors::ErrorModel& e = *s->errors;
  EXPECT_NE(e.anchor_offset_m(0), e.anchor_offset_m(1));
  const std::vector<errors::LinkField> none;
  const double sep01 = std::hypot(s->prefs.anchors[1].x_m - s->prefs.anchors[0].x_m, s->prefs.anchors[1].y_m - s->prefs.anchors[0].y_m);
  const double b01 = 0.15 - 0.02 * std::min(9.0, std::max(2.0, sep01));
  EXPECT_NEAR(errors::tdoa_persistent_m(e, none, 0, 1, 0, 0), e.anchor_offset_m(1) - e.anchor_offset_m(0) + b01, 1e-12);
  EXPECT_NEAR(errors::tdoa_persistent_m(e, none, 1, 0, 0, 0), -errors::tdoa_persistent_m(e, none, 0, 1, 0, 0), 1e-12);
  // Through the receiver: two packets of one frame at a known position.
  TdoaReceiver rx(*s, 0);
  const int64_t t = 0;
  rx.receive(*s, {t, 0}, 8.0, 0.5, t);
  rx.receive(*s, {t + 1, 1}, 8.0, 0.5, t + 1);
  TdoaPair pr;
  ASSERT_TRUE(rx.take(*s, pr));
  const Point2 a0 = s->prefs.anchors[0], a1 = s->prefs.anchors[1];
  const double truth = std::hypot(8.0 - a1.x_m, 0.5 - a1.y_m) - std::hypot(8.0 - a0.x_m, 0.5 - a0.y_m);
  EXPECT_NEAR(pr.d_m - truth, errors::tdoa_persistent_m(e, none, 0, 1, 8.0, 0.5), 1e-9);
}

TEST(PersistentErrors, AntennaDelaysAndTheirCalibration) {
  auto raw = test::scenario({"err_twr_delay_mean_m=-0.3", "err_twr_delay_sigma_m=0.02"});
  auto cal = test::scenario({"err_twr_delay_mean_m=-0.3", "err_twr_delay_sigma_m=0.02", "err_twr_calibrated=true",
                             "err_twr_delay_residual_m=0.01"});
  double m_raw = 0, m_cal = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      if (a != b) {
        m_raw += raw->errors->twr_bias_m(a, b) / 12;
        m_cal += cal->errors->twr_bias_m(a, b) / 12;
        EXPECT_EQ(raw->errors->twr_bias_m(a, b), raw->errors->twr_bias_m(b, a));
      }
  EXPECT_NEAR(m_raw, -0.3, 0.05);
  EXPECT_NEAR(m_cal, 0.0, 0.03);
}

TEST(PersistentErrors, PresetAppliesItsFileAndLaterValuesWin) {
  Params p = test::params({"errors=measured"});
  EXPECT_EQ(p.errors, "measured");
  EXPECT_GT(p.err_link_bias_sigma_m, 0);
  EXPECT_GT(p.err_tdoa_anchor_offset_sigma_m, 0);
  EXPECT_NE(p.where_of("err_link_bias_sigma_m", "").find("conf/errors/measured.xml:"), std::string::npos);
  Params q = test::params({"errors=measured", "err_link_bias_sigma_m=0"});
  EXPECT_EQ(q.err_link_bias_sigma_m, 0);
  EXPECT_THROW(test::params({"errors=guessed"}), InputError);
}

TEST(PersistentErrors, Tdoa2PresetDiffersOnlyInItsTdoaTerms) {
  const Params m = test::params({"errors=measured"}), t2 = test::params({"errors=measured_tdoa2"});
  EXPECT_EQ(t2.errors, "measured_tdoa2");
  EXPECT_NE(t2.where_of("err_link_bias_sigma_m", "").find("conf/errors/measured_tdoa2.xml:"), std::string::npos);
  // The TDoA2 flight's fit (docs/channel/persistent_report.md): a shorter, weaker link field, a smaller nugget.
  EXPECT_LT(t2.err_link_bias_sigma_m, m.err_link_bias_sigma_m);
  EXPECT_LT(t2.err_link_bias_corr_m, m.err_link_bias_corr_m);
  EXPECT_LT(t2.sigma_tdoa_m, m.sigma_tdoa_m);
  EXPECT_LT(t2.ekf_sigma_tdoa_m, m.ekf_sigma_tdoa_m);
  // Everything that is not a TDOA term is the same preset.
  EXPECT_EQ(t2.accel_bias_sigma_mps2, m.accel_bias_sigma_mps2);
  EXPECT_EQ(t2.err_attitude_sigma_deg, m.err_attitude_sigma_deg);
  EXPECT_EQ(t2.err_tdoa_sep_bias_m, m.err_tdoa_sep_bias_m);
  EXPECT_EQ(t2.ekf_sigma_twr_m, m.ekf_sigma_twr_m);
  EXPECT_EQ(t2.ekf_tdoa_iterations, m.ekf_tdoa_iterations);
}

TEST(PersistentErrors, MeasuredRunIsTheSameInEveryEngineAndDiffers) {
  Params p = load_params_file("conf/cyberzoo.xml");
  p.duration_s = 20;
  apply_override(p, "errors=measured", "test");
  p.engine = "serial";
  const RunResult serial = test::run(p);
  p.engine = "pool";
  p.threads = 2;
  const RunResult pool = test::run(p);
  p.engine = "threads";
  const RunResult threads = test::run(p);
  EXPECT_EQ(serial.trace_hash, pool.trace_hash);
  EXPECT_EQ(serial.trace_hash, threads.trace_hash);
  Params off = load_params_file("conf/cyberzoo.xml");
  off.duration_s = 20;
  EXPECT_NE(serial.trace_hash, test::run(off).trace_hash);
  EXPECT_TRUE(std::isfinite(serial.rmse_m));
}

}  // namespace
}  // namespace uwbsim

namespace uwbsim {
namespace {

// The placement laws (conf/channel/util_placement.xml): a blocked link keeps one bias per (link, obstacle),
// its draws scatter by the within-placement noise, and the biases of many links have the placements' spread.
TEST(PersistentErrors, PlacementLawKeepsOneBiasPerLinkAndObstacle) {
  Params p = test::params({"channel=fitted", "channel_placement_file=conf/channel/util_placement.xml"});
  Obstacle box;
  box.ring = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}, {-0.5, -0.5}};
  box.material = "metal";
  box.where = "test";
  p.obstacles = {box};
  auto s = compile_scenario(p, "test");
  const channel::Channel& ch = *s->channel;
  ASSERT_TRUE(ch.settings().placements);
  const Point2 tag{-3, 0}, ai{-3, 5}, aj{3, 0};  // p-a_j crosses the box, p-a_i does not
  ASSERT_GE(ch.blocking_obstacle(tag, aj), 0);
  ASSERT_LT(ch.blocking_obstacle(tag, ai), 0);
  std::vector<double> biases;
  for (uint64_t agent = 0; agent < 300; ++agent) {
    Rng rng(7, agent, Purpose::kChannelTdoa);
    std::vector<double> x;
    for (int k = 0; k < 201; ++k) x.push_back(ch.tdoa_error_placement_m(tag, ai, aj, agent, 0, 1, rng));
    std::sort(x.begin(), x.end());
    biases.push_back(x[100]);
    if (agent == 0) {
      EXPECT_NEAR((x[150] - x[50]) / 1.349, 0.064, 0.02);  // IQR / 1.349: the noise's sigma
    }
  }
  double m = 0, v = 0;
  for (double b : biases) m += b / static_cast<double>(biases.size());
  for (double b : biases) v += (b - m) * (b - m) / static_cast<double>(biases.size() - 1);
  EXPECT_NEAR(m, 0.343, 0.03);          // bias_mean_m of anchor_tag/metal
  EXPECT_NEAR(std::sqrt(v), 0.148, 0.03);  // bias_sd_m
  // The same link and obstacle keep their bias for a given run; another seed draws another.
  Rng r1(1, 0, Purpose::kChannelTdoa), r2(1, 0, Purpose::kChannelTdoa);
  EXPECT_EQ(ch.tdoa_error_placement_m(tag, ai, aj, 5, 0, 1, r1), ch.tdoa_error_placement_m(tag, ai, aj, 5, 0, 1, r2));
}

}  // namespace
}  // namespace uwbsim

// err_tdoa_calibration_file (docs/real_flights.md, "The twin with its constellation's calibration"): a
// constellation's measured anchor offsets replace the draws, ordered pair constants add to d_ab, every
// other persistent term stays drawn per seed, and a bad file exits 2 naming file:line.
namespace uwbsim {
namespace {

std::string write_calibration(const std::string& name, const std::string& body) {
  const std::string d = test::temp_dir("calib_" + name);
  std::ofstream(d + "/c.csv") << body;
  return d + "/c.csv";
}

const char* const kCalib8 =
    "# a comment\nkind,a,b,offset_m\nanchor,0,,0.10\nanchor,1,,-0.05\nanchor,2,,0\nanchor,3,,0.02\n"
    "anchor,4,,0\nanchor,5,,0\nanchor,6,,0\nanchor,7,,-0.07\npair,0,1,0.03\npair,1,0,-0.01\n";

TEST(PersistentErrors, CalibrationFileSetsTheOffsetsAndOrderedPairConstants) {
  const std::string f = write_calibration("ok", kCalib8);
  // The offsets' spread is set too: the file wins over the draw, for every seed.
  auto s = test::scenario({"err_tdoa_anchor_offset_sigma_m=0.3", "err_tdoa_calibration_file=" + f, "seed=5"});
  ASSERT_NE(s->errors, nullptr);
  const errors::ErrorModel& e = *s->errors;
  EXPECT_EQ(e.anchor_offset_m(0), 0.10);
  EXPECT_EQ(e.anchor_offset_m(1), -0.05);
  EXPECT_EQ(e.anchor_offset_m(7), -0.07);
  const std::vector<errors::LinkField> none;
  // d_01 carries o_1 - o_0 + c_01, d_10 carries o_0 - o_1 + c_10 (ordered, not antisymmetrised); unlisted pairs 0.
  EXPECT_NEAR(errors::tdoa_persistent_m(e, none, 0, 1, 0, 0), -0.05 - 0.10 + 0.03, 1e-12);
  EXPECT_NEAR(errors::tdoa_persistent_m(e, none, 1, 0, 0, 0), 0.10 + 0.05 - 0.01, 1e-12);
  EXPECT_NEAR(errors::tdoa_persistent_m(e, none, 3, 7, 0, 0), -0.07 - 0.02, 1e-12);
  auto s2 = test::scenario({"err_tdoa_anchor_offset_sigma_m=0.3", "err_tdoa_calibration_file=" + f, "seed=6"});
  for (int j = 0; j < 8; ++j) EXPECT_EQ(s2->errors->anchor_offset_m(j), e.anchor_offset_m(j));
  // Alone it is an error model (errors otherwise off); the other terms keep their own draws.
  EXPECT_NE(test::scenario({"err_tdoa_calibration_file=" + f})->errors, nullptr);
  auto with = test::scenario({"err_anchor_survey_sigma_m=0.05", "err_tdoa_calibration_file=" + f, "seed=5"});
  auto without = test::scenario({"err_anchor_survey_sigma_m=0.05", "seed=5"});
  EXPECT_EQ(with->errors->true_anchor(2).x_m, without->errors->true_anchor(2).x_m);
  EXPECT_NE(with->errors->true_anchor(2).x_m, s->prefs.anchors[2].x_m);
  // Through the receiver (as in AnchorOffsetsAndPairBiasEnterTheTdoaDifference): anchor 0, then anchor 1.
  auto r = test::scenario({"sigma_tdoa_m=0", "err_tdoa_calibration_file=" + f});
  TdoaReceiver rx(*r, 0);
  rx.receive(*r, {0, 0}, 8.0, 0.5, 0);
  rx.receive(*r, {1, 1}, 8.0, 0.5, 1);
  TdoaPair pr;
  ASSERT_TRUE(rx.take(*r, pr));
  const Point2 a0 = r->prefs.anchors[0], a1 = r->prefs.anchors[1];
  const double truth = std::hypot(8.0 - a1.x_m, 0.5 - a1.y_m) - std::hypot(8.0 - a0.x_m, 0.5 - a0.y_m);
  EXPECT_NEAR(pr.d_m - truth, -0.05 - 0.10 + 0.03, 1e-9);
}

TEST(PersistentErrors, CalibrationRunIsDeterministicAndDefaultKeepsItsBits) {
  const std::string f = write_calibration("det", kCalib8);
  Params p = test::params({"duration_s=10", "err_link_bias_sigma_m=0.1", "err_tdoa_calibration_file=" + f});
  const RunResult a = test::run(p), b = test::run(p);
  EXPECT_EQ(a.trace_hash, b.trace_hash);
  Params q = test::params({"duration_s=10", "err_link_bias_sigma_m=0.1"});
  EXPECT_NE(a.trace_hash, test::run(q).trace_hash);
  // An empty name is the default: no model, the same bits as never setting it.
  EXPECT_EQ(test::scenario({"err_tdoa_calibration_file="})->errors, nullptr);
  EXPECT_EQ(test::run(test::params({"duration_s=10", "err_tdoa_calibration_file="})).trace_hash,
            test::run(test::params({"duration_s=10"})).trace_hash);
}

TEST(PersistentErrors, BadCalibrationFileThrowsNamingFileAndLine) {
  const std::string head = "kind,a,b,offset_m\n";
  std::string anchors;
  for (int j = 0; j < 8; ++j) anchors += "anchor," + std::to_string(j) + ",,0.01\n";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "no header"},
      {"kind,a,offset_m\n" + anchors, ":1: "},
      {head + "anchor,0,,x\n", ":2: "},
      {head + "anchor,0,,nan\n", ":2: "},
      {head + "anchor,0,,101\n", ":2: "},
      {head + "anchor,8,,0.1\n", ":2: "},
      {head + "anchor,-1,,0.1\n", ":2: "},
      {head + "anchor,0x1,,0.1\n", ":2: "},
      {head + "anchor,0,1,0.1\n", ":2: "},
      {head + "anchor,0,,0.1\nanchor,0,,0.2\n", ":3: "},
      {head + "anchor,0,,0.1,5\n", ":2: "},
      {head + anchors + "pair,2,2,0.1\n", ":10: "},
      {head + anchors + "pair,2,3,0.1\npair,2,3,0.1\n", ":11: "},
      {head + anchors + "pair,2,,0.1\n", ":10: "},
      {head + anchors + "link,2,3,0.1\n", ":10: "},
      {head + "anchor,0,,0.1\n", "anchor 1 has no offset"},
  };
  for (const auto& [body, where] : bad) {
    const std::string f = write_calibration("bad", body);
    try {
      test::scenario({"err_tdoa_calibration_file=" + f});
      ADD_FAILURE() << "accepted:\n" << body;
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(f), std::string::npos) << m;
      EXPECT_NE(m.find(where), std::string::npos) << where << " in " << m;
      EXPECT_NE(m.find("err_tdoa_calibration_file"), std::string::npos) << m;
    }
  }
  EXPECT_THROW(test::scenario({"err_tdoa_calibration_file=/no/such/calibration.csv"}), InputError);
  // The program: exit 2 with file:line, nothing written.
  const std::string d = test::temp_dir("calib_cli");
  std::ofstream(d + "/c.csv") << head << "anchor,0,,oops\n";
  const test::Proc r = test::run_binary("--quiet --set duration_s=1 --set err_tdoa_calibration_file=" + d + "/c.csv --summary " + d + "/s.json");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find(d + "/c.csv:2: "), std::string::npos) << r.out;
  EXPECT_TRUE(test::slurp(d + "/s.json").empty());
}

}  // namespace
}  // namespace uwbsim
