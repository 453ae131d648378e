// The engines (SPEC 7): serial, pool and one-thread-per-agent give the same bits — the same
// trace_hash and byte-identical logs — whatever the number of workers; an observer's exception
// ends the run the same way in every engine; no cap on agents or anchors.
#include <gtest/gtest.h>

#include <stdexcept>

#include "app/log_observers.h"
#include "test_util.h"

namespace uwbsim {
namespace {

struct Run {
  uint64_t hash;
  std::string log;
};

// Every run logs to the same path (the header names it), one after the other.
Run run_with(const std::vector<std::string>& sets, const std::string& engine, const std::string& tag) {
  Params p = test::params();
  for (const std::string& s : sets) apply_override(p, s, "test");
  apply_override(p, engine, "test");
  (void)tag;
  const std::string d = test::temp_dir("engines");
  const RunResult r = run_with_files(*compile_scenario(p, "test"), {d + "/run.csv", ""});
  return {r.trace_hash, test::slurp(d + "/run.csv")};
}

void expect_engines_agree(const std::vector<std::string>& sets) {
  const Run serial = run_with(sets, "engine=serial", "s");
  ASSERT_GT(serial.log.size(), 1000u);
  for (const char* e : {"engine=pool threads=2", "engine=pool threads=3", "engine=threads"}) {
    std::vector<std::string> v = sets;
    const std::string spec = e;
    const size_t sp = spec.find(' ');
    if (sp != std::string::npos) v.push_back(spec.substr(sp + 1));
    const Run other = run_with(v, spec.substr(0, sp), "o");
    EXPECT_EQ(other.hash, serial.hash) << e;
    EXPECT_TRUE(other.log == serial.log) << e << ": the logs differ";
  }
}

TEST(Engines, SameBitsForOneAgent) {
  for (int seed : {1, 2}) expect_engines_agree({"agents=1", "duration_s=5", "seed=" + std::to_string(seed)});
}

TEST(Engines, SameBitsForFourAgentsWithRanging) {
  for (int seed : {1, 2, 3})
    expect_engines_agree({"agents=4", "duration_s=8", "ranging_hz=20", "seed=" + std::to_string(seed)});
}

TEST(Engines, SameBitsForTheCovarianceIntersectionOnBroadcast) {
  expect_engines_agree({"agents=6", "duration_s=6", "scheme=ci", "ranging_protocol=broadcast", "coverage=limited", "seed=4"});
}

TEST(Engines, SameBitsForSixtyFourRangeLimitedAgents) {
  expect_engines_agree({"agents=64", "duration_s=2", "ranging_hz=10", "twr_range_m=8", "seed=5"});
}

struct Throws final : Observer {
  int64_t at;
  explicit Throws(int64_t t) : at(t) {}
  bool on_epoch(int64_t tick, const std::vector<AgentView>&, const std::vector<MeasurementEvent>&) override {
    if (tick >= at) throw std::runtime_error("observer failed at tick " + std::to_string(tick));
    return true;
  }
};

TEST(Engines, AnObserverExceptionEndsTheRunWithThatErrorInEveryEngine) {
  for (const char* e : {"engine=serial", "engine=pool", "engine=threads"}) {
    Throws t(500);
    RunOptions o;
    o.observers = {&t};
    try {
      test::run(test::params({"agents=4", "duration_s=3", e}), o);
      ADD_FAILURE() << e << ": no exception";
    } catch (const std::runtime_error& ex) {
      EXPECT_EQ(std::string(ex.what()), "observer failed at tick 500") << e;
    }
  }
}

TEST(Engines, NoCapOnAgentsOrAnchors) {
  std::string anchors;
  for (int k = 0; k < 64; ++k) {
    if (k) anchors += "; ";
    anchors += std::to_string(-40 + 80 * (k % 16) / 15.0) + "," + std::to_string(k < 32 ? (k < 16 ? -10 : -5) : (k < 48 ? 5 : 10));
  }
  const RunResult r = test::run(test::params({"agents=1024", "duration_s=0.2", "ranging_hz=10", "twr_range_m=5",
                                              "anchor_rate_hz=10", "anchors=" + anchors, "coverage=full"}));
  EXPECT_EQ(r.per_agent.size(), 1024u);
  int64_t tdoa = 0;
  for (const AgentResult& a : r.per_agent) tdoa += a.tdoa_applied;
  EXPECT_GT(tdoa, 0);
}

}  // namespace
}  // namespace uwbsim
