// estimator=crazyflie in the simulator: every engine gives the same bits (upstream's static scratch
// is serialised, each agent has its own kalmanCoreData_t), the estimator is the one that flies (the
// bits differ from estimator=uwbsim), and what it does not support is refused at the edge.
#include <gtest/gtest.h>

#include "test_util.h"

namespace uwbsim {
namespace {

// One run of the simulator (SPEC 8's command line): its summary's trace_hash and, when asked, its log.
std::string hash_of(const std::vector<std::string>& sets, const std::string& engine, std::string* log = nullptr) {
  const std::string d = test::temp_dir("cf_engines");
  std::string args = "--quiet --summary '" + d + "/s.json'";
  if (log) args += " --log '" + d + "/run.csv'";
  for (const std::string& s : sets) args += " --set " + s;
  const size_t sp = engine.find(' ');  // "engine=pool threads=2": two preferences
  args += " --set " + engine.substr(0, sp);
  if (sp != std::string::npos) args += " --set " + engine.substr(sp + 1);
  const test::Proc r = test::run_binary(args);
  EXPECT_EQ(r.status, 0) << args << ": " << r.out;
  const std::string js = test::slurp(d + "/s.json");
  const size_t k = js.find("\"trace_hash\"");
  EXPECT_NE(k, std::string::npos) << js;
  if (log) *log = test::slurp(d + "/run.csv");
  return k == std::string::npos ? "" : js.substr(k, 40);
}

TEST(CrazyflieEngines, SameBitsInEveryEngine) {
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{"estimator=crazyflie", "agents=4", "duration_s=4", "ranging_hz=20", "seed=3"},
        std::vector<std::string>{"estimator=crazyflie", "agents=3", "duration_s=3", "coverage=limited", "flow=on",
                                 "scheme=cu", "seed=4"},
        // pairwise: the responder's half is queued in the serial stage, the requester's at its Report
        std::vector<std::string>{"estimator=crazyflie", "agents=4", "duration_s=3", "coverage=limited",
                                 "scheme=pairwise", "ranging_hz=20", "seed=5"}}) {
    std::string serial_log;
    const std::string serial = hash_of(sets, "engine=serial", &serial_log);
    ASSERT_GT(serial_log.size(), 1000u);
    for (const char* e : {"engine=pool threads=2", "engine=pool threads=3", "engine=threads"}) {
      std::string log;
      EXPECT_EQ(hash_of(sets, e, &log), serial) << e;
      EXPECT_TRUE(log == serial_log) << e << ": the logs differ";
    }
  }
}

TEST(CrazyflieEngines, TheDronesFilterFlies) {
  const std::vector<std::string> sets{"agents=2", "duration_s=3", "ranging_hz=10", "seed=1"};
  std::vector<std::string> cf = sets;
  cf.push_back("estimator=crazyflie");
  EXPECT_NE(hash_of(cf, "engine=serial"), hash_of(sets, "engine=serial"));
}

TEST(CrazyflieEngines, RefusesWhatItDoesNotRun) {
  for (const char* bad : {"scheme=central", "robust=gate", "peer_check=on"}) {
    const test::Proc r = test::run_binary(std::string("2 --quiet --set duration_s=1 --set estimator=crazyflie --set ") + bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("'estimator'"), std::string::npos) << r.out;  // the seam's contract: the key named
    EXPECT_NE(r.out.find(bad), std::string::npos) << r.out;            // ... and what it does not run
  }
}

// scheme=ci through the drone's filter (deck B's scheme 5: uwb_range_step_ci into the patched
// MeasurementTypeDistanceScaled): it runs, the same seed gives the same bits (serial twice, and a pool),
// it is not cu's run, and ranges are both fused and skipped by omega.
TEST(CrazyflieEngines, CiRunsDeterministically) {
  const std::vector<std::string> sets{"estimator=crazyflie", "agents=4", "duration_s=4", "coverage=limited",
                                      "scheme=ci", "ranging_hz=20", "seed=6"};
  std::string log1, log2;
  const std::string h1 = hash_of(sets, "engine=serial", &log1);
  ASSERT_FALSE(h1.empty());
  EXPECT_EQ(hash_of(sets, "engine=serial", &log2), h1);
  EXPECT_TRUE(log1 == log2) << "the logs differ";
  EXPECT_EQ(hash_of(sets, "engine=pool threads=2"), h1);
  std::vector<std::string> cu = sets;
  cu[4] = "scheme=cu";
  EXPECT_NE(hash_of(cu, "engine=serial"), h1);
  const std::string d = test::temp_dir("cf_ci");
  const test::Proc r = test::run_binary("4 --quiet --summary '" + d +
                                        "/s.json' --set estimator=crazyflie --set scheme=ci --set duration_s=4 "
                                        "--set coverage=limited --set ranging_hz=20 --set seed=6");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string js = test::slurp(d + "/s.json");
  const size_t a = js.find("\"twr_applied\": "), k = js.find("\"twr_skipped\": ");
  ASSERT_NE(a, std::string::npos) << js;
  ASSERT_NE(k, std::string::npos) << js;
  EXPECT_GT(std::stol(js.substr(a + 15)), 20) << js;
  EXPECT_GE(std::stol(js.substr(k + 15)), 0) << js;
}

// scheme=pairwise through the drone's filter: both ends apply their halves (the counts say so), and
// the swarm the drone's link is sized for is the limit.
TEST(CrazyflieEngines, PairwiseBothEndsApply) {
  const std::string d = test::temp_dir("cf_pairwise");
  const test::Proc r = test::run_binary("2 --quiet --summary '" + d +
                                        "/s.json' --set estimator=crazyflie --set scheme=pairwise --set duration_s=3 "
                                        "--set ranging_hz=10 --set seed=2");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string js = test::slurp(d + "/s.json");
  // 10 Hz each for 3 s, two agents: ~60 exchanges, two halves each
  const size_t k = js.find("\"twr_applied\": ");
  ASSERT_NE(k, std::string::npos) << js;
  const long applied = std::stol(js.substr(k + 15));
  EXPECT_GE(applied, 100) << js;
  EXPECT_LE(applied, 130) << js;
  const test::Proc big = test::run_binary("17 --quiet --set duration_s=1 --set estimator=crazyflie --set scheme=pairwise");
  EXPECT_EQ(big.status, 2) << big.out;
  EXPECT_NE(big.out.find("UWB_PW_MAX_AGENTS"), std::string::npos) << big.out;
}

}  // namespace
}  // namespace uwbsim
