// The pairwise scheme in the simulator (SPEC 5.2, src/beacons/pairwise, src/beacons/pairwise/pairwise_link):
// both ends of every exchange update, the engines agree to the bit, and the filters stay
// consistent where the thesis schemes are not (limited coverage, two agents in the zone together;
// eight agents at 20 Hz, where plain Luft is not either).
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "test_util.h"
#include "uwbsim/error.h"
#include "uwbsim/sim.h"

namespace uwbsim {
namespace {

TEST(Pairwise, BothEndsOfEveryExchangeUpdate) {
  // 2 agents at 10 Hz each for 20 s: 400 exchanges, each applied at both ends.
  const RunResult r = test::run(test::params({"agents=2", "ranging_hz=10", "duration_s=20", "scheme=pairwise"}));
  int64_t applied = 0, skipped = 0;
  for (const AgentResult& a : r.per_agent) {
    applied += a.twr_applied;
    skipped += a.twr_skipped + a.twr_rejected + a.twr_no_reply_budget + a.twr_no_reply_range;
  }
  EXPECT_NEAR(static_cast<double>(applied), 800.0, 4.0);
  EXPECT_EQ(skipped, 0);
}

TEST(Pairwise, EnginesGiveTheSameBits) {
  uint64_t h = 0;
  for (const char* e : {"serial", "pool", "threads"}) {
    const RunResult r =
        test::run(test::params({"agents=4", "ranging_hz=20", "duration_s=10", "scheme=pairwise", std::string("engine=") + e}));
    if (h == 0) h = r.trace_hash;
    EXPECT_EQ(r.trace_hash, h) << e;
  }
}

TEST(Pairwise, ConsistentWithTwoAgentsInTheZoneTogether) {
  // The case the thesis schemes fail worst (mean NEES ~500, README): two agents half a loop apart.
  double nees = 0;
  const int seeds = 6;
  for (int s = 1; s <= seeds; ++s) {
    nees += test::run(test::params({"agents=2", "ranging_hz=10", "coverage=limited", "scheme=pairwise",
                                    "engine=serial", "seed=" + std::to_string(s)}))
                .nees;
  }
  nees /= seeds;
  EXPECT_LT(nees, 4.0) << "pairwise over-confident";
  EXPECT_GT(nees, 0.8) << "pairwise far too pessimistic";
}

TEST(Pairwise, EightAgentsAt20HzConsistentInLimitedCoverage) {
  // Where Luft's local correction alone re-counts the swarm's shared drift (seeds 1-6: mean NEES 8.7,
  // docs/ranging.md); the CI weight over time (uwb_pairwise.h) must keep it consistent (1.8).
  double nees = 0;
  const int seeds = 6;
  for (int s = 1; s <= seeds; ++s) {
    nees += test::run(test::params({"agents=8", "ranging_hz=20", "coverage=limited", "scheme=pairwise",
                                    "engine=serial", "seed=" + std::to_string(s)}))
                .nees;
  }
  nees /= seeds;
  EXPECT_LT(nees, 3.0) << "pairwise over-confident with 8 agents at 20 Hz";
  EXPECT_GT(nees, 1.0) << "pairwise far too pessimistic";
}

TEST(Pairwise, RefusesSwarmsBeyondTheFramesIds) {
  Params p = test::params({"agents=300", "ranging_hz=1", "duration_s=0.01", "scheme=pairwise"});
  EXPECT_THROW(test::run(p), InputError);
}

}  // namespace
}  // namespace uwbsim
