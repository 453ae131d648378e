// Determinism (SPEC 7): same preferences and seed => same trace_hash, whichever engine.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "app/log_observers.h"
#include "test_util.h"
#include "uwbsim/sim.h"

namespace uwbsim {
namespace {

RunResult run(std::initializer_list<std::string> sets) { return test::run(test::params(sets)); }

TEST(Determinism, SerialAndThreadedEnginesAgreeBitForBit) {
  for (const char* ranging : {"ranging_hz=0", "ranging_hz=20"}) {
    RunResult s = run({"agents=4", "duration_s=8", "engine=serial", ranging});
    RunResult t = run({"agents=4", "duration_s=8", "engine=threads", ranging});
    EXPECT_EQ(s.trace_hash, t.trace_hash) << ranging;
    EXPECT_EQ(s.rmse_m, t.rmse_m) << ranging;
    EXPECT_EQ(s.nees, t.nees) << ranging;
  }
}

TEST(Determinism, RunToRunAndThreadScheduleDoNotMatter) {
  RunResult a = run({"agents=3", "duration_s=5", "engine=threads"});
  for (int k = 0; k < 3; ++k) {
    RunResult b = run({"agents=3", "duration_s=5", "engine=threads"});
    EXPECT_EQ(a.trace_hash, b.trace_hash);
  }
}

TEST(Determinism, AnotherSeedGivesAnotherTrace) {
  RunResult a = run({"agents=2", "duration_s=3", "seed=1"});
  RunResult b = run({"agents=2", "duration_s=3", "seed=2"});
  EXPECT_NE(a.trace_hash, b.trace_hash);
}

TEST(Determinism, LoggingDoesNotChangeTheResult) {
  const std::string d = test::temp_dir("detlog");
  Params p = test::params({"agents=2", "duration_s=3"});
  const auto s = compile_scenario(p, "test");
  EXPECT_EQ(test::run(p).trace_hash, run_with_files(*s, {d + "/run.csv", d + "/flight.csv"}).trace_hash);
  EXPECT_GT(test::slurp(d + "/run.csv").size(), 1000u);
  EXPECT_GT(test::slurp(d + "/flight.csv").size(), 1000u);
}

TEST(Determinism, RealTimeFactorOnlyPaces) {
  RunResult a = run({"agents=2", "duration_s=0.5"});
  std::vector<double> due;
  RunOptions opt;
  opt.pace = [&](double s) { due.push_back(s); };
  RunResult b = test::run(test::params({"agents=2", "duration_s=0.5", "real_time_factor=5"}), opt);
  EXPECT_EQ(a.trace_hash, b.trace_hash);
  // Every epoch is held to its simulated end / 5, in order; the last one to 0.5 s / 5 = 0.1 s.
  ASSERT_FALSE(due.empty());
  EXPECT_TRUE(std::is_sorted(due.begin(), due.end()));
  EXPECT_DOUBLE_EQ(due.back(), 0.1);
  EXPECT_TRUE(run({"agents=2", "duration_s=0.5"}).trace_hash == a.trace_hash);
}

}  // namespace
}  // namespace uwbsim
