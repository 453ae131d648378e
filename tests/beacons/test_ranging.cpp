// Inter-agent ranging end to end (SPEC 3.5, 5): dynamic anchors, the schemes,
// the packet budget and the greenhouse scenario.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "test_util.h"
#include "uwbsim/sim.h"

namespace uwbsim {
namespace {

double median_rmse(std::vector<std::string> sets, int seeds) {
  std::vector<double> r;
  for (int s = 1; s <= seeds; ++s) {
    Params p = load_params_file("conf/parameters.xml");
    for (const std::string& kv : sets) apply_override(p, kv, "test");
    apply_override(p, "seed=" + std::to_string(s), "test");
    apply_override(p, "engine=serial", "test");
    r.push_back(test::run(p).rmse_m);
  }
  std::sort(r.begin(), r.end());
  return 0.5 * (r[(r.size() - 1) / 2] + r[r.size() / 2]);
}

TEST(Ranging, FourAgentsBeatTheSingleAgentBaselineInLimitedCoverageForEveryScheme) {
  const int seeds = 10;
  const double base = median_rmse({"agents=1", "coverage=limited"}, seeds);
  for (const char* scheme : {"simple", "cu", "cicu"}) {
    const double coop = median_rmse({"agents=4", "coverage=limited", "ranging_hz=10", std::string("scheme=") + scheme}, seeds);
    EXPECT_LT(coop, 0.6 * base) << scheme << ": median RMSE " << coop << " m vs baseline " << base << " m";
  }
}

double mean_nees(std::vector<std::string> sets, int seeds) {
  double sum = 0;
  for (int s = 1; s <= seeds; ++s) {
    Params p = load_params_file("conf/parameters.xml");
    for (const std::string& kv : sets) apply_override(p, kv, "test");
    apply_override(p, "seed=" + std::to_string(s), "test");
    apply_override(p, "engine=serial", "test");
    sum += test::run(p).nees;
  }
  return sum / seeds;
}

// scheme=ci (docs/ranging.md, "A consistent scheme for broadcast"): its covariance bounds the error where CU's,
// on the same ranges, does not (mean NEES of 2 degrees of freedom: at most 2 when the covariance is an upper
// bound); and it still beats the single-agent baseline.
TEST(Ranging, CovarianceIntersectionBoundsItsErrorOnBroadcastWhereCuDoesNot) {
  const int seeds = 5;
  const std::vector<std::string> bcast = {"agents=8", "coverage=limited", "ranging_protocol=broadcast"};
  auto with = [&](const char* scheme) {
    std::vector<std::string> v = bcast;
    v.push_back(std::string("scheme=") + scheme);
    return v;
  };
  const double ci = mean_nees(with("ci"), seeds), cu = mean_nees(with("cu"), seeds);
  EXPECT_LT(ci, 2.0) << "CU: " << cu;
  EXPECT_GT(cu, 2.78) << "the case does not discriminate";
  const double base = median_rmse({"agents=1", "coverage=limited"}, seeds);
  EXPECT_LT(median_rmse(with("ci"), seeds), 0.6 * base);
}

TEST(Ranging, EachAgentRangesAtItsRateRoundRobin) {
  RunResult r = test::run(test::params({"agents=4", "ranging_hz=10", "duration_s=20", "coverage=full"}));
  for (const AgentResult& a : r.per_agent) {
    EXPECT_NEAR(static_cast<double>(a.twr_applied + a.twr_rejected + a.twr_skipped), 200.0, 2.0) << a.id;
  }
}

TEST(Ranging, PacketBudgetCapsEachDynamicAnchor) {
  // budget 40 packets/s over 4 agents: each dynamic anchor answers at most 10 per second,
  // while its peers ask it 20 times per second.
  RunResult r = test::run(
      test::params({"agents=4", "ranging_hz=20", "duration_s=20", "coverage=full", "radio_budget_pps=40"}));
  int64_t total = 0;
  for (const AgentResult& a : r.per_agent) total += a.twr_applied + a.twr_rejected + a.twr_skipped;
  EXPECT_LE(total, 4 * (10 * 20 + 10));  // the budget plus one full bucket at most
  EXPECT_GE(total, 4 * (10 * 20) * 9 / 10);
}

TEST(Ranging, RangeLimitStopsExchanges) {
  RunResult r = test::run(test::params({"agents=4", "ranging_hz=10", "duration_s=5", "twr_range_m=1"}));
  for (const AgentResult& a : r.per_agent) EXPECT_EQ(a.twr_applied, 0);
}

TEST(Ranging, OffMeansNoExchanges) {
  RunResult r = test::run(test::params({"agents=4", "ranging_hz=0", "duration_s=5"}));
  for (const AgentResult& a : r.per_agent) EXPECT_EQ(a.twr_applied + a.twr_rejected + a.twr_skipped, 0);
}

Params greenhouse(std::initializer_list<std::string> sets) {
  Params p = load_params_file("conf/greenhouse.xml");
  for (const std::string& s : sets) apply_override(p, s, "test");
  apply_override(p, "engine=serial", "test");
  return p;
}

TEST(Greenhouse, RelaysCarryTheAnchorsToTheWorker) {
  RunResult on = test::run(greenhouse({"duration_s=60"}));
  RunResult off = test::run(greenhouse({"duration_s=60", "ranging_hz=0"}));
  ASSERT_EQ(on.groups.size(), 2u);
  EXPECT_EQ(on.groups[0].name, "relays");
  EXPECT_EQ(on.groups[1].name, "worker");
  EXPECT_EQ(on.groups[1].ids, std::vector<int>{3});
  EXPECT_LT(on.groups[1].rmse_m, 0.5);
  EXPECT_GT(off.groups[1].rmse_m, 3 * on.groups[1].rmse_m);
  EXPECT_EQ(on.per_agent[3].tdoa_applied, 0);  // the worker never hears an anchor
}

// The relays' hover keeps a margin from the blind field larger than the position error the measured persistent
// TDOA errors leave a hovering agent (0.3-0.6 m, docs/errors.md): alone, without ranging, they stay in coverage.
// (At the field's border, y = 4.5 m, they left it in 8 of seeds 1-10 and dead-reckoned away: 36-509 m.)
TEST(Greenhouse, RelaysHoldTheirHoverUnderTheMeasuredErrors) {
  for (const char* seed : {"seed=1", "seed=2"}) {
    RunResult r = test::run(greenhouse({"errors=measured", "ranging_hz=0", "duration_s=60", seed}));
    ASSERT_EQ(r.groups[0].name, "relays");
    EXPECT_LT(r.groups[0].rmse_m, 1.0) << seed;
  }
}

// Under the measured errors the consistent scheme carries the blind worker (seeds 1-10 of 176 s: 0.25-0.46 m);
// the thesis's over-confident schemes do not (docs/errors.md, "The large greenhouse").
TEST(Greenhouse, TheConsistentSchemeCarriesTheWorkerUnderTheMeasuredErrors) {
  RunResult r = test::run(greenhouse({"errors=measured", "scheme=ci", "duration_s=60", "seed=2"}));
  ASSERT_EQ(r.groups[1].name, "worker");
  EXPECT_LT(r.groups[1].rmse_m, 1.0);
  EXPECT_LT(r.groups[0].rmse_m, 1.0);
}

}  // namespace
}  // namespace uwbsim
