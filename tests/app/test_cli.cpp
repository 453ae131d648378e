// The command line (SPEC 8): options, outputs and every bad-input case (exit 2).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <vector>
#include <algorithm>
#include <sys/stat.h>

#include "test_util.h"

namespace uwbsim {
namespace {

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

TEST(Cli, RunWritesSummaryLogAndResolvedPreferences) {
  const std::string d = test::temp_dir("cli_ok");
  test::Proc r = test::run_binary("3 --seed 4 --engine serial --set duration_s=2 --summary " + d + "/s.json --log " + d + "/run.csv");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("swarm"), std::string::npos);  // the table
  const std::string js = test::slurp(d + "/s.json");
  for (const char* k : {"\"agents\": 3", "\"scheme\"", "\"coverage\"", "\"ranging_hz\"", "\"seed\": 4", "\"sim_time_s\": 2",
                        "\"rmse_m\"", "\"nees\"", "\"rejected_updates\"", "\"per_agent\"", "\"id\": 2", "\"trace_hash\"",
                        "\"wall_s\""})
    EXPECT_NE(js.find(k), std::string::npos) << k;
  const std::string csv = test::slurp(d + "/run.csv");
  EXPECT_NE(csv.find("t_s,id,true_x_m,true_y_m,est_x_m,est_y_m,sp_x_m,sp_y_m,pxx_m2,pxy_m2,pyy_m2"), std::string::npos);
  // 2 s at log_hz = 50: 100 samples x 3 agents, plus a comment line and the header.
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 302);
  const std::string prefs = test::slurp(d + "/run.params.xml");
  EXPECT_NE(prefs.find("<seed>4</seed>"), std::string::npos);
  EXPECT_NE(prefs.find("<agents>3</agents>"), std::string::npos);
  EXPECT_FALSE(exists(d + "/run.csv.tmp"));
}

TEST(Cli, BadInputExitsWithStatus2AndWritesNothing) {
  const std::string d = test::temp_dir("cli_bad");
  std::ofstream(d + "/bad.xml") << "<parameters>\n  <agents>2</agents>\n  <duration_s>1</duration_s\n</parameters>\n";
  std::ofstream(d + "/badtraj.txt") << "0 0 0\n1 1\n";
  const std::string out = " --summary " + d + "/s.json --log " + d + "/l.csv";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--bogus", "'--bogus': unknown option"},
      {"2 3", "'3': unknown option or extra argument"},
      {"--set agents", "'--set': 'agents' is not an assignment (expected key=value)"},
      {"--set warp=9", "'warp': unknown preference"},
      {"--set ranging_hz=-1", "'ranging_hz': value -1 is out of range"},
      {"--set agents=two", "'agents': 'two' is not an integer"},
      {"0", "'agents': value 0 is out of range"},
      {"--seed -1", "'seed': '-1' is not a seed"},
      {"--engine warp", "'engine': 'warp' is not allowed (expected one of threads|serial)"},
      {"--conf", "'--conf': missing value"},
      {"--conf /nonexistent.xml", "/nonexistent.xml: cannot open the preferences file"},
      {"--conf " + d + "/bad.xml", "bad.xml:4: malformed XML"},
      {"--set trajectory_file=/nonexistent_traj.txt", "/nonexistent_traj.txt: 'trajectory_file': cannot open"},
      {"--set trajectory_file=" + d + "/badtraj.txt", "badtraj.txt:2: 'trajectory_file': 2 values on the line"},
      {"--screenshot /nonexistent_dir/x.png --at 1", "'--screenshot'"},  // no animation, or an unwritable path
      {"--at soon", "'--at': 'soon' is not a non-negative number"},
  };
  for (const auto& [args, message] : cases) {
    test::Proc r = test::run_binary(args + out);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << "\n" << r.out;
    EXPECT_FALSE(exists(d + "/s.json")) << args;
    EXPECT_FALSE(exists(d + "/l.csv")) << args;
    EXPECT_FALSE(exists(d + "/l.csv.tmp")) << args;
  }
}

TEST(Cli, ListParamsPrintsTheReference) {
  test::Proc r = test::run_binary("--list-params");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("| `ranging_hz` | real | Hz |"), std::string::npos);
}

}  // namespace
}  // namespace uwbsim
