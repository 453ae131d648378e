// The host-built upstream filter (src/estimators/crazyflie/) equals a standalone run of the same C
// (tests/estimators/crazyflie/standalone_run.c: upstream's sources compiled on their own at -O0,
// a C loop written from estimator_kalman.c) on the same inputs, bit for bit, also with several
// filters interleaved across threads (upstream's static scratch buffers are shared).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <thread>

#include "cf_tape.h"

namespace {

using namespace cftest;

std::string standalone(const Flight& f, const std::string& name) {
  const std::string in = ::testing::TempDir() + name + ".tape", out = in + ".out";
  std::ofstream(in) << tape(f);
  const std::string cmd = std::string(CF_STANDALONE_RUN) + " < " + in + " > " + out;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream is(out);
  std::string line;
  std::getline(is, line);
  std::remove(in.c_str());
  std::remove(out.c_str());
  return line;
}

std::string run(const Flight& f) {
  CfFilter cf;
  std::lock_guard<std::mutex> lock(upstream_lock());
  init(cf, f);
  for (const Cmd& c : f.cmds) apply(cf, c);
  return state_hex(cf);
}

TEST(CfFilter, EqualsStandaloneRunOfTheSameC) {
  const Flight f = circle(1, 1.5, 0.8, 3000);
  const std::string ours = run(f);
  EXPECT_EQ(ours, standalone(f, "cf_one"));
  // It flew: the estimate follows the circle (TDoA, flow, ToF and distances all reached the filter).
  CfFilter cf;
  init(cf, f);
  for (const Cmd& c : f.cmds) apply(cf, c);
  const double a = 0.3 + 0.8 / 1.5 * 3.0;
  const CfState st = cf.state();
  EXPECT_NEAR(st.S[0], 1.5 * std::cos(a), 0.1);
  EXPECT_NEAR(st.S[1], 1.5 * std::sin(a), 0.1);
  EXPECT_NEAR(st.S[2], 1.0, 0.02);
  EXPECT_EQ(cf.resets(), 0);
}

TEST(CfFilter, InterleavedFiltersOnThreadsEqualEachAlone) {
  const Flight fa = circle(2, 1.0, 0.5, 1500), fb = circle(3, 2.0, 1.0, 1500), fc = circle(4, 0.7, 0.3, 1500);
  const Flight* fl[3] = {&fa, &fb, &fc};
  CfFilter cf[3];
  for (int k = 0; k < 3; ++k) init(cf[k], *fl[k]);
  // Two threads step the three filters one command at a time, in an order that depends on the
  // scheduler; each step holds the upstream lock.
  std::vector<std::thread> th;
  for (int w = 0; w < 2; ++w)
    th.emplace_back([&, w] {
      for (size_t i = 0; i < fa.cmds.size(); ++i)
        for (int k = w; k < 3; k += 2) {
          if (i >= fl[k]->cmds.size()) continue;
          std::lock_guard<std::mutex> lock(upstream_lock());
          apply(cf[k], fl[k]->cmds[i]);
        }
    });
  for (auto& t : th) t.join();
  for (int k = 0; k < 3; ++k) EXPECT_EQ(state_hex(cf[k]), standalone(*fl[k], "cf_" + std::to_string(k))) << k;
}

}  // namespace
