// The channel model (src/radio/channel/): fitted laws reproduced by the samplers,
// LOS/NLOS geometry, packet loss, and bad channel files / obstacles rejected.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "radio/channel/channel.h"
#include "radio/channel/obstacles.h"
#include "uwbsim/error.h"
#include "uwbsim/rng.h"

namespace uwbsim::channel {
namespace {

constexpr const char* kUtil = "conf/channel/util.xml";

std::map<std::string, std::map<std::string, double>> read_fit_stats() {
  std::ifstream in("docs/channel/fit_stats.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) head.push_back(c);
  std::map<std::string, std::map<std::string, double>> out;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<std::string> cells;
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    for (size_t k = 2; k < cells.size() && k < head.size(); ++k) out[cells[0]][head[k]] = std::stod(cells[k]);
  }
  return out;
}

const ErrorLaw& law_of(const ChannelLaws& laws, const std::string& group) {
  if (group == "los") return laws.los;
  const size_t slash = group.find('/');
  std::string material = group.substr(slash + 1);
  std::replace(material.begin(), material.end(), '-', '_');
  const Material& m = laws.materials.at(static_cast<size_t>(laws.find(material)));
  return group.rfind("anchor_tag", 0) == 0 ? m.anchor_tag : m.anchor_anchor;
}

double quantile(std::vector<double> v, double q) {
  // Type-7 (linear) quantile, as numpy's default that fit_stats.csv uses.
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * q;
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

TEST(ChannelLaws, SamplersReproduceTheFittedQuantilesOver1e5Draws) {
  const ChannelLaws laws = load_channel_laws(kUtil);
  const auto stats = read_fit_stats();
  ASSERT_EQ(stats.size(), 14u);
  uint64_t entity = 0;
  for (const auto& [group, row] : stats) {
    const ErrorLaw& law = law_of(laws, group);
    Rng rng(7, entity++, 99);
    std::vector<double> draws(100000);
    for (double& d : draws) d = law.sample(rng);
    for (const char* q : {"05", "25", "50", "75", "95"}) {
      const double p = std::stod(q) / 100.0;
      const double got = quantile(draws, p);
      // The fitted law's own quantile (the script's) within 5 mm: sampling error at 1e5 draws is < 2 mm.
      EXPECT_NEAR(got, row.at(std::string("q") + q + "_fit_m"), 0.005) << group << " q" << q;
      // And the acceptance of issue 12 against the data: 5 cm or 10 %.
      const double data = row.at(std::string("q") + q + "_data_m");
      EXPECT_LE(std::fabs(got - data), std::max(0.05, 0.1 * std::fabs(data))) << group << " q" << q;
    }
  }
}

TEST(ChannelLaws, DrawsAreReproducibleFromTheStream) {
  const ChannelLaws laws = load_channel_laws(kUtil);
  Rng a(3, 1, 99), b(3, 1, 99);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(laws.los.sample(a), laws.los.sample(b));
}

TEST(ChannelLaws, GrossErrorsAtTheirRate) {
  ErrorLaw law;
  law.family = Family::kNormal;
  law.scale_m = 0.01;
  law.gross_rate = 0.2;
  law.gross_median_m = 0.0;
  law.gross_lo_m = 3.0;
  law.gross_hi_m = 4.0;
  law.gross_pos_frac = 1.0;
  Rng rng(1, 2, 99);
  int gross = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double x = law.sample(rng);
    if (x > 1.0) {
      ++gross;
      ASSERT_GE(x, 3.0);
      ASSERT_LE(x, 4.0);
    }
  }
  EXPECT_NEAR(gross / double(n), 0.2, 4 * std::sqrt(0.2 * 0.8 / n));
}

TEST(ChannelLaws, BodyMomentsAreTheSamplersMoments) {
  // The mean and variance robust=nlos_map / nlos assume (ErrorLaw::body_mean_m, body_variance_m2)
  // against 1e5 draws of the body of every law of the channel file, one law of each family.
  const ChannelLaws laws = load_channel_laws(kUtil);
  std::vector<const ErrorLaw*> all = {&laws.los};
  for (const Material& m : laws.materials) {
    all.push_back(&m.anchor_tag);
    if (m.has_anchor_anchor) all.push_back(&m.anchor_anchor);
  }
  std::map<Family, int> families;
  Rng rng(1, 3, 99);
  const int n = 100000;
  for (const ErrorLaw* law : all) {
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
      const double x = law->sample_body(rng);
      sum += x;
      sum2 += x * x;
    }
    const double mean = sum / n, var = sum2 / n - mean * mean;
    const double v = law->body_variance_m2();
    EXPECT_NEAR(mean, law->body_mean_m(), 5 * std::sqrt(v / n));
    // The sample variance of a Student-t with dof <= 4 has no finite variance itself: mean only.
    if (law->family != Family::kStudentT || law->shape > 6) {
      EXPECT_NEAR(var, v, 0.03 * v);
    }
    ++families[law->family];
  }
  EXPECT_EQ(families.size(), 3u);  // student_t, exgauss, skew_normal are all in the file
}

Channel make_channel(ChannelSettings s = {}) {
  Obstacle wall;
  wall.ring = parse_ring("-1,-0.1; 1,-0.1; 1,0.1; -1,0.1; -1,-0.1", "test", "obstacle");
  wall.material = "metal";
  wall.where = "test:1";
  return Channel(load_channel_laws(kUtil), {wall}, s);
}

TEST(ChannelGeometry, ALinkCrossingAnObstacleIsNlosAndOneBesideItIsNot) {
  const Channel ch = make_channel();
  const int metal = ch.laws().find("metal");
  EXPECT_EQ(ch.blocking({0, -2}, {0, 2}), metal);        // through the wall
  EXPECT_EQ(ch.blocking({1.5, -2}, {1.5, 2}), -1);       // beside it
  EXPECT_EQ(ch.blocking({-3, 0.5}, {3, 0.5}), -1);       // parallel, above it
  EXPECT_EQ(ch.blocking({0, 0}, {0, 5}), metal);         // a radio inside the obstacle
  EXPECT_EQ(ch.blocking({-2, -2}, {2, 2}), metal);       // diagonal through
  EXPECT_EQ(ch.blocking({1, -2}, {1, 2}), metal);        // grazing the end edge counts
}

// --- obstacles as vertical prisms (issue 19) --------------------------------------------

Channel prism_channel(double z_bottom, double z_top, ChannelSettings s = {}) {
  Obstacle box;
  box.ring = parse_ring("-1,-0.5; 1,-0.5; 1,0.5; -1,0.5; -1,-0.5", "test", "obstacle");
  box.material = "metal";
  box.where = "test:1";
  box.z_bottom_m = z_bottom;
  box.z_top_m = z_top;
  return Channel(load_channel_laws(kUtil), {box}, s);
}

TEST(ChannelPrism, ALinkOverOrUnderThePrismIsLosThroughItsSideNlos) {
  const Channel ch = prism_channel(1.0, 2.0);
  const int metal = ch.laws().find("metal");
  EXPECT_EQ(ch.blocking_3d(Point3{0, -2, 1.5}, Point3{0, 2, 1.5}), metal);  // through its side
  EXPECT_EQ(ch.blocking_3d(Point3{0, -2, 2.5}, Point3{0, 2, 3.0}), -1);     // over it
  EXPECT_EQ(ch.blocking_3d(Point3{0, -2, 0.5}, Point3{0, 2, 0.2}), -1);     // under it
  EXPECT_EQ(ch.blocking_3d(Point3{0, -2, 0.0}, Point3{0, 2, 4.0}), metal);  // climbing: in the footprint at z 1.5..2.5
  EXPECT_EQ(ch.blocking_3d(Point3{3, -2, 1.5}, Point3{3, 2, 1.5}), -1);     // beside it at its height
  // A radio inside the footprint: blocked at the prism's heights, not above them.
  EXPECT_EQ(ch.blocking_3d(Point3{0, 0, 1.5}, Point3{0, 5, 3.0}), metal);
  EXPECT_EQ(ch.blocking_3d(Point3{0, 0, 2.5}, Point3{0, 5, 2.5}), -1);
  // A vertical link: through the prism inside the footprint, beside it outside.
  EXPECT_EQ(ch.blocking_3d(Point3{0, 0, 0}, Point3{0, 0, 3}), metal);
  EXPECT_EQ(ch.blocking_3d(Point3{0, 0, 2.5}, Point3{0, 0, 3}), -1);
  EXPECT_EQ(ch.blocking_3d(Point3{0, 2, 0}, Point3{0, 2, 3}), -1);
  // The same in every sense of the link.
  EXPECT_EQ(ch.blocking_3d(Point3{0, 2, 4.0}, Point3{0, -2, 0.0}), metal);
  EXPECT_EQ(ch.blocking_3d(Point3{0, 2, 3.0}, Point3{0, -2, 2.5}), -1);
}

TEST(ChannelPrism, TheHeightTestIsExactNotSampled) {
  // z = y + 2 along the link: it enters the footprint (y = -0.5) at z = 1.5 exactly and leaves at 2.5.
  const Point3 a{0, -2, 0}, b{0, 2, 4};
  const int metal = prism_channel(0.0, 1.0).laws().find("metal");
  EXPECT_EQ(prism_channel(0.0, 1.5).blocking_3d(a, b), metal);              // touches the top edge: counts
  EXPECT_EQ(prism_channel(0.0, std::nextafter(1.5, 0.0)).blocking_3d(a, b), -1);  // one ulp below: clear
  EXPECT_EQ(prism_channel(2.5, 3.0).blocking_3d(a, b), metal);              // leaves through the bottom edge
  EXPECT_EQ(prism_channel(std::nextafter(2.5, 3.0), 3.0).blocking_3d(a, b), -1);
  EXPECT_EQ(prism_channel(1.9, 1.9 + 1e-9).blocking_3d(a, b), metal);       // a thin slab crossed inside
}

TEST(ChannelPrism, GrazingACornerCountsOnlyAtThePrismsHeights) {
  // The line through the corner (1, -0.5) with slope 1 touches the footprint there only.
  const Channel ch = prism_channel(0.0, 1.0);
  const int metal = ch.laws().find("metal");
  EXPECT_EQ(ch.blocking_3d(Point3{0, -1.5, 0.5}, Point3{2, 0.5, 0.5}), metal);
  EXPECT_EQ(ch.blocking_3d(Point3{0, -1.5, 1.5}, Point3{2, 0.5, 1.5}), -1);
  // Rising 0 -> 2: at the corner (halfway) z = 1 = the top: touching, blocked; a lower top misses.
  EXPECT_EQ(ch.blocking_3d(Point3{0, -1.5, 0}, Point3{2, 0.5, 2}), metal);
  EXPECT_EQ(prism_channel(0.0, 0.99).blocking_3d(Point3{0, -1.5, 0}, Point3{2, 0.5, 2}), -1);
  EXPECT_EQ(ch.blocking_3d(Point3{0.1, -1.5, 0.5}, Point3{2.1, 0.5, 0.5}), -1);  // a hair beside the corner
}

TEST(ChannelPrism, UnboundedIsTheOld2dAnswerAndATallPrismAgrees) {
  // The default obstacle (no height range) takes the 2-D test verbatim, whatever the radios' heights; the
  // prism code with a range that holds every link gives the same answer on random links.
  const Channel flat = make_channel(), tall = [] {
    Obstacle wall;
    wall.ring = parse_ring("-1,-0.1; 1,-0.1; 1,0.1; -1,0.1; -1,-0.1", "test", "obstacle");
    wall.material = "metal";
    wall.where = "test:1";
    wall.z_bottom_m = -1e6;
    wall.z_top_m = 1e6;
    return Channel(load_channel_laws(kUtil), {wall}, {});
  }();
  const std::vector<Point2> ring = flat.obstacles()[0].ring;
  EXPECT_FALSE(flat.obstacles()[0].bounded());
  Rng rng(7, 0, 99);
  int nlos = 0;
  for (int k = 0; k < 20000; ++k) {
    const Point2 a{rng.uniform() * 6 - 3, rng.uniform() * 2 - 1}, b{rng.uniform() * 6 - 3, rng.uniform() * 2 - 1};
    const bool old = segment_crosses_ring(ring, a, b) || point_in_ring(ring, a) || point_in_ring(ring, b);
    const Point3 a3{a.x_m, a.y_m, rng.uniform() * 4 - 2}, b3{b.x_m, b.y_m, rng.uniform() * 4 - 2};
    EXPECT_EQ(flat.blocking_obstacle_3d(a3, b3) >= 0, old) << k;
    EXPECT_EQ(flat.blocking_obstacle(a, b) >= 0, old) << k;
    EXPECT_EQ(tall.blocking_obstacle_3d(a3, b3) >= 0, old) << k;
    nlos += old;
  }
  EXPECT_GT(nlos, 2000);
  EXPECT_LT(nlos, 18000);
}

TEST(ChannelPrism, TheSimulatorsRadiosStandAtTheRadioHeight) {
  // The Point2 calls (the 2-D simulator) lift both radios to settings().radio_height_m (flow_height_m).
  ChannelSettings low, high;
  low.radio_height_m = 0.5;
  high.radio_height_m = 2.5;
  const int metal = prism_channel(0.0, 1.0).laws().find("metal");
  EXPECT_EQ(prism_channel(0.0, 1.0, low).blocking(Point2{0, -2}, Point2{0, 2}), metal);
  EXPECT_EQ(prism_channel(0.0, 1.0, high).blocking(Point2{0, -2}, Point2{0, 2}), -1);
  Params p = Params{};
  p.flow_height_m = 2.5;
  p.channel = "fitted";
  p.channel_file = kUtil;
  p.obstacles = parse_obstacles_text("metal: -1,-0.5; 1,-0.5; 1,0.5; -1,0.5; -1,-0.5 @ 0,1", "test");
  EXPECT_EQ(build_channel(p)->blocking(Point2{0, -2}, Point2{0, 2}), -1);
  p.flow_height_m = 0.7;
  EXPECT_EQ(build_channel(p)->blocking(Point2{0, -2}, Point2{0, 2}), metal);
}

TEST(ChannelGeometry, BlockedAnchorLinkShiftsTheTdoaDifferenceWithTheRightSign) {
  const Channel ch = make_channel();
  // Agent at (0, -2); anchor A below (LOS), anchor B above the wall (NLOS through metal).
  const Point2 p{0, -2}, a{0, -5}, b{0, 3};
  Rng rng(1, 1, 99);
  double sum_j = 0, sum_i = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) sum_j += ch.tdoa_error_m(p, a, b, rng);  // a_j = b blocked: d_ij longer
  for (int k = 0; k < n; ++k) sum_i += ch.tdoa_error_m(p, b, a, rng);  // a_i = b blocked: d_ij shorter
  const double median_metal = 0.306;                                     // fit_report.md, anchor_tag/metal
  EXPECT_GT(sum_j / n, median_metal);
  EXPECT_LT(sum_i / n, -median_metal);
}

TEST(ChannelGeometry, ErrorPriorIsTheBlockedLinksLaw) {
  // What robust=nlos_map assumes: the same links and signs as tdoa_error_m, as the laws' body moments.
  const Channel ch = make_channel();
  const ErrorLaw& metal = ch.laws().materials[static_cast<size_t>(ch.laws().find("metal"))].anchor_tag;
  const Point2 p{0, -2}, a{-3, -5}, b{0, 3}, c{3, -5};  // only p-b crosses the wall (a-b passes it at x = -1.1)
  const Channel::ErrorPrior j = ch.tdoa_error_prior(p, a, b);  // a_j = b blocked: d_ij longer
  EXPECT_TRUE(j.nlos);
  EXPECT_EQ(j.mean_m, metal.body_mean_m());
  EXPECT_EQ(j.variance_m2, metal.body_variance_m2());
  const Channel::ErrorPrior i = ch.tdoa_error_prior(p, b, a);  // a_i = b blocked: d_ij shorter
  EXPECT_EQ(i.mean_m, -metal.body_mean_m());
  const Channel::ErrorPrior los = ch.tdoa_error_prior(p, a, c);
  EXPECT_FALSE(los.nlos);
  EXPECT_EQ(los.mean_m, 0.0);
  EXPECT_EQ(los.variance_m2, 0.0);
  // With the anchors' own link through the wall too, the metal's anchor-anchor law is added.
  const ErrorLaw& metal_aa = ch.laws().materials[static_cast<size_t>(ch.laws().find("metal"))].anchor_anchor;
  const Channel::ErrorPrior both = ch.tdoa_error_prior(p, {0, -5}, b);
  EXPECT_DOUBLE_EQ(both.mean_m, metal.body_mean_m() + metal_aa.body_mean_m());
  EXPECT_DOUBLE_EQ(both.variance_m2, metal.body_variance_m2() + metal_aa.body_variance_m2());
  EXPECT_TRUE(ch.twr_error_prior(p, b).nlos);
  EXPECT_EQ(ch.twr_error_prior(p, b).mean_m, metal.body_mean_m());
  EXPECT_FALSE(ch.twr_error_prior(p, a).nlos);
  // The metal body mean is the fitted exGaussian's mu + tau (conf/channel/util.xml).
  EXPECT_NEAR(metal.body_mean_m(), 0.18965 + 0.15088, 1e-12);
}

TEST(ChannelLoss, LossRateAsConfigured) {
  ChannelSettings s;
  s.loss_los = 0.1;
  s.loss_nlos = 0.4;
  const Channel ch = make_channel(s);
  Rng rng(5, 0, 99);
  const int n = 100000;
  int lost_los = 0, lost_nlos = 0;
  for (int k = 0; k < n; ++k) lost_los += ch.lost({3, -2}, {3, 2}, rng);
  for (int k = 0; k < n; ++k) lost_nlos += ch.lost({0, -2}, {0, 2}, rng);
  EXPECT_NEAR(lost_los / double(n), 0.1, 4 * std::sqrt(0.1 * 0.9 / n));
  EXPECT_NEAR(lost_nlos / double(n), 0.4, 4 * std::sqrt(0.4 * 0.6 / n));
  ChannelSettings d;
  d.loss_per_m = 0.05;
  const Channel ch2 = make_channel(d);
  EXPECT_DOUBLE_EQ(ch2.loss_probability({3, 0}, {3, 4}), 0.2);
  EXPECT_DOUBLE_EQ(ch2.loss_probability({3, 0}, {3, 40}), 1.0);
}

TEST(ChannelLoss, TwrLosIsTheGaussianNlosTheMaterialLaw) {
  ChannelSettings s;
  s.twr_los.sigma_m = 0.16;
  const Channel ch = make_channel(s);
  Rng rng(9, 0, 99);
  double sum = 0, sum2 = 0;
  const int n = 50000;
  for (int k = 0; k < n; ++k) {
    const double e = ch.twr_error_m({3, -2}, {3, 2}, rng);
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.005);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.16, 0.003);
  double nlos = 0;
  for (int k = 0; k < n; ++k) nlos += ch.twr_error_m({0, -2}, {0, 2}, rng);
  EXPECT_GT(nlos / n, 0.3);  // metal's excess
}

// --- bad input: file, line and key in one message --------------------------------------

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::vector<Obstacle> parse_xml(const std::string& xml) {
  pugi::xml_document doc;
  EXPECT_TRUE(doc.load_string(xml.c_str()));
  auto where_of = [&xml](ptrdiff_t off) {
    return "obst.xml:" + std::to_string(1 + std::count(xml.begin(), xml.begin() + off, '\n'));
  };
  return parse_obstacles(doc.document_element(), where_of);
}

TEST(ChannelInput, ObstaclesParseAndRoundTrip) {
  const auto obs = parse_xml("<obstacles>\n  <obstacle material=\"foam\">0,0; 1,0; 1,1; 0,0</obstacle>\n</obstacles>");
  ASSERT_EQ(obs.size(), 1u);
  EXPECT_EQ(obs[0].material, "foam");
  EXPECT_EQ(obs[0].ring.size(), 4u);
  EXPECT_EQ(obs[0].where, "obst.xml:2");
  EXPECT_EQ(obstacles_xml(obs, ""), "<obstacle material=\"foam\">0,0; 1,0; 1,1; 0,0</obstacle>\n");
}

TEST(ChannelInput, ObstacleHeightsParseAndRoundTrip) {
  const auto obs = parse_xml(
      "<obstacles>\n  <obstacle material=\"metal\" z_bottom=\"0\" z_top=\"1.12781\">0,0; 1,0; 1,1; 0,0</obstacle>\n"
      "  <obstacle material=\"foam\">0,0; 1,0; 1,1; 0,0</obstacle>\n</obstacles>");
  ASSERT_EQ(obs.size(), 2u);
  EXPECT_TRUE(obs[0].bounded());
  EXPECT_EQ(obs[0].z_bottom_m, 0.0);
  EXPECT_EQ(obs[0].z_top_m, 1.12781);
  EXPECT_FALSE(obs[1].bounded());
  EXPECT_EQ(obstacles_xml(obs, ""),
            "<obstacle material=\"metal\" z_bottom=\"0\" z_top=\"1.12781\">0,0; 1,0; 1,1; 0,0</obstacle>\n"
            "<obstacle material=\"foam\">0,0; 1,0; 1,1; 0,0</obstacle>\n");
  // The text form: "ring @ z_bottom,z_top", written back the same.
  const std::string text = "metal: 0,0; 1,0; 1,1; 0,0 @ -0.5,2.03284 | foam: 0,0; 1,0; 1,1; 0,0";
  const auto t = parse_obstacles_text(text, "test");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].z_bottom_m, -0.5);
  EXPECT_EQ(t[0].z_top_m, 2.03284);
  EXPECT_EQ(t[0].ring.size(), 4u);
  EXPECT_FALSE(t[1].bounded());
  EXPECT_EQ(obstacles_text(t), text);
}

TEST(ChannelInput, BadObstacleHeightsAreRejectedWithLineAndKey) {
  auto xml = [](const std::string& attrs) {
    return message_of([&] {
      parse_xml("<obstacles>\n\n  <obstacle material=\"metal\" " + attrs + ">0,0; 1,0; 1,1; 0,0</obstacle>\n</obstacles>");
    });
  };
  std::string m = xml("z_bottom=\"1\" z_top=\"1\"");
  EXPECT_NE(m.find("obst.xml:3: 'z_top': z_top 1 is not above z_bottom 1"), std::string::npos) << m;
  m = xml("z_bottom=\"2\" z_top=\"1\"");
  EXPECT_NE(m.find("obst.xml:3: 'z_top'"), std::string::npos) << m;
  m = xml("z_bottom=\"nan\" z_top=\"1\"");
  EXPECT_NE(m.find("obst.xml:3: 'z_bottom'"), std::string::npos) << m;
  EXPECT_NE(m.find("not finite"), std::string::npos) << m;
  m = xml("z_bottom=\"0\" z_top=\"inf\"");
  EXPECT_NE(m.find("obst.xml:3: 'z_top'"), std::string::npos) << m;
  EXPECT_NE(m.find("not finite"), std::string::npos) << m;
  m = xml("z_top=\"1\"");
  EXPECT_NE(m.find("obst.xml:3: 'z_bottom': only one end"), std::string::npos) << m;
  m = xml("z_bottom=\"0\" z_top=\"1m\"");
  EXPECT_NE(m.find("obst.xml:3: 'z_top': '1m' is not a number"), std::string::npos) << m;
  auto text = [](const std::string& t) { return message_of([&] { parse_obstacles_text(t, "cmd"); }); };
  m = text("metal: 0,0; 1,0; 1,1; 0,0 @ 1,0.5");
  EXPECT_NE(m.find("cmd: 'obstacles': z_top 0.5 is not above z_bottom 1"), std::string::npos) << m;
  m = text("metal: 0,0; 1,0; 1,1; 0,0 @ 1");
  EXPECT_NE(m.find("'obstacles': height range '1' is not 'z_bottom,z_top'"), std::string::npos) << m;
  m = text("metal: 0,0; 1,0; 1,1; 0,0 @ 0,nan");
  EXPECT_NE(m.find("'obstacles'"), std::string::npos) << m;
  EXPECT_NE(m.find("not finite"), std::string::npos) << m;
}

TEST(ChannelInput, OpenPolygonIsRejectedWithLineAndKey) {
  const std::string m = message_of(
      [] { parse_xml("<obstacles>\n\n  <obstacle material=\"foam\">0,0; 1,0; 1,1; 0,1</obstacle>\n</obstacles>"); });
  EXPECT_NE(m.find("obst.xml:3"), std::string::npos) << m;
  EXPECT_NE(m.find("'obstacle'"), std::string::npos) << m;
  EXPECT_NE(m.find("open polygon"), std::string::npos) << m;
}

TEST(ChannelInput, OtherBadObstaclesAreRejected) {
  EXPECT_NE(message_of([] { parse_xml("<obstacles><obstacle material=\"foam\">0,0; 1,0; 0,0</obstacle></obstacles>"); })
                .find("vertices given"),
            std::string::npos);
  EXPECT_NE(message_of([] { parse_xml("<obstacles><obstacle material=\"foam\">0,0; 1,x; 1,1; 0,0</obstacle></obstacles>"); })
                .find("'x' is not a number"),
            std::string::npos);
  EXPECT_NE(message_of([] { parse_xml("<obstacles><obstacle>0,0; 1,0; 1,1; 0,0</obstacle></obstacles>"); })
                .find("'material'"),
            std::string::npos);
  EXPECT_NE(message_of([] { parse_xml("<obstacles><obstacle material=\"foam\">0,0; 1,1; 2,2; 0,0</obstacle></obstacles>"); })
                .find("no area"),
            std::string::npos);
  EXPECT_NE(message_of([] { parse_xml("<obstacles><wall material=\"foam\">0,0; 1,0; 1,1; 0,0</wall></obstacles>"); })
                .find("'wall'"),
            std::string::npos);
}

TEST(ChannelInput, UnknownMaterialIsRejectedNamingTheObstacle) {
  const auto obs = parse_xml("<obstacles>\n<obstacle material=\"glass\">0,0; 1,0; 1,1; 0,0</obstacle>\n</obstacles>");
  const std::string m = message_of([&] { Channel(load_channel_laws(kUtil), obs, {}); });
  EXPECT_NE(m.find("obst.xml:2"), std::string::npos) << m;
  EXPECT_NE(m.find("'material'"), std::string::npos) << m;
  EXPECT_NE(m.find("glass"), std::string::npos) << m;
  EXPECT_NE(m.find("wooden_shelf"), std::string::npos) << m;  // the known ones are listed
}

class TempFile {
 public:
  explicit TempFile(const std::string& text) : path_(testing::TempDir() + "chan_test.xml") {
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

TEST(ChannelInput, BadChannelFilesAreRejectedWithFileLineAndKey) {
  const std::string los = "  <law group=\"los\" family=\"normal\" mu_m=\"0\" sigma_m=\"0.05\"/>\n";
  struct Case {
    std::string body, needle;
  } cases[] = {
      {"<channel>\n  <law group=\"los\" family=\"cauchy\" mu_m=\"0\" sigma_m=\"1\"/>\n</channel>", ":2: 'family'"},
      {"<channel>\n  <law group=\"los\" family=\"normal\" mu_m=\"0\" sigma_m=\"-1\"/>\n</channel>", ":2: 'sigma_m'"},
      {"<channel>\n  <law group=\"los\" family=\"normal\" mu_m=\"0\"/>\n</channel>", ":2: 'sigma_m': missing"},
      {"<channel>\n" + los + "  <law group=\"anchor_tag/x\" family=\"normal\" mu_m=\"0\" sigma_m=\"1\" gross_rate=\"1.5\"/>\n</channel>",
       ":3: 'gross_rate'"},
      {"<channel>\n" + los + "  <law group=\"anchor_tag/x\" family=\"student_t\" loc_m=\"0\" scale_m=\"1\" dof=\"0\"/>\n</channel>",
       ":3: 'dof'"},
      {"<channel>\n" + los + "  <law group=\"sideways/x\" family=\"normal\" mu_m=\"0\" sigma_m=\"1\"/>\n</channel>", ":3: 'group'"},
      {"<channel>\n" + los + "  <law group=\"anchor_anchor/x\" family=\"normal\" mu_m=\"0\" sigma_m=\"1\"/>\n</channel>",
       "'group': material 'x' has no anchor_tag law"},
      {"<channel>\n" + los + "  <law group=\"anchor_tag/x\" family=\"normal\" mu_m=\"0\" sigma_m=\"1\" tau_m=\"1\"/>\n</channel>",
       ":3: 'tau_m': unknown attribute"},
      {"<channel>\n  <law group=\"anchor_tag/x\" family=\"normal\" mu_m=\"0\" sigma_m=\"1\"/>\n</channel>", "no 'los' law"},
      {"<channel>\n<law group=\"los\"", "malformed XML"},
      {"<parameters/>", "wrong root element"},
  };
  for (const Case& c : cases) {
    TempFile f(c.body);
    const std::string m = message_of([&] { load_channel_laws(f.path()); });
    EXPECT_NE(m.find(f.path()), std::string::npos) << m;
    EXPECT_NE(m.find(c.needle), std::string::npos) << "expected '" << c.needle << "' in: " << m;
  }
  EXPECT_NE(message_of([] { load_channel_laws("no/such/channel.xml"); }).find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace uwbsim::channel
