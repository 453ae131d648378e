// The command line (SPEC 8): options, outputs and every bad-input case (exit 2).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <vector>
#include <algorithm>
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include "test_util.h"

namespace uwbsim {
namespace {

using test::exists;

// True if folder d holds a file named `name` followed by '.' and more: a temporary of that output.
bool temporary_of(const std::string& d, const std::string& name) {
  bool found = false;
  if (DIR* dir = ::opendir(d.c_str())) {
    while (const dirent* e = ::readdir(dir)) found = found || std::string(e->d_name).rfind(name + ".", 0) == 0;
    ::closedir(dir);
  }
  return found;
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
  EXPECT_FALSE(temporary_of(d, "run.csv"));
  EXPECT_FALSE(temporary_of(d, "s.json"));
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
      {"--engine warp", "'engine': 'warp' is not allowed (expected one of pool|threads|serial)"},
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
    EXPECT_FALSE(temporary_of(d, "l.csv")) << args;
  }
}

// Runs the binary from the repository root with a shell prefix (ulimit, trap) before it.
test::Proc run_with(const std::string& prefix, const std::string& args) {
  const std::string cmd = std::string("cd '") + test::source_dir() + "' && " + prefix + " '" + test::binary() +
                            "' --no-window --quiet " + args + " 2>&1";
  return test::run_shell(cmd);
}

void expect_nothing_in(const std::string& d, const std::vector<std::string>& names) {
  for (const std::string& n : names) {
    EXPECT_FALSE(exists(d + "/" + n)) << n;
    EXPECT_FALSE(temporary_of(d, n)) << n << ": a temporary left";
  }
}

TEST(Cli, WriteErrorExitsWithStatus3AndLeavesNothing) {
  // A real failing stream, always available: a file-size limit makes write() fail (EFBIG) as a
  // full disk does (ENOSPC); SIGXFSZ ignored so the process sees the error instead of dying.
  const std::string d = test::temp_dir("cli_fsize");
  test::Proc r = run_with("trap '' XFSZ; ulimit -f 40;", "--set duration_s=20 --log " + d + "/l.csv --summary " + d + "/s.json");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("l.csv: cannot write"), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;  // one line
  expect_nothing_in(d, {"l.csv", "l.params.xml", "s.json"});
}

TEST(Cli, DiskFullOnASmallFileSystem) {
  // The reproducer of issue 14 item 1 on a real 200 KB tmpfs (needs root to mount).
  const std::string d = test::temp_dir("cli_tmpfs");
  if (::geteuid() != 0 || std::system(("mount -t tmpfs -o size=200k tmpfs '" + d + "' 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "cannot mount a tmpfs (not root)";
  test::Proc r = test::run_binary("--quiet --set duration_s=20 --log " + d + "/l.csv");
  EXPECT_EQ(r.status, 3) << r.out;
  expect_nothing_in(d, {"l.csv", "l.params.xml"});
  // A small log fits; then a full disk fails the summary, which takes the log back (all or nothing).
  test::Proc ok = test::run_binary("--quiet --set duration_s=1 --summary " + d + "/s.json");
  EXPECT_EQ(ok.status, 0) << ok.out;
  EXPECT_EQ(std::system(("dd if=/dev/zero of='" + d + "/fill' bs=1k count=400 2>/dev/null; true").c_str()), 0);
  test::Proc full = test::run_binary("--quiet --set duration_s=1 --summary " + d + "/s2.json --log " + d + "/l2.csv");
  EXPECT_EQ(full.status, 3) << full.out;
  expect_nothing_in(d, {"s2.json", "l2.csv", "l2.params.xml"});
  EXPECT_EQ(std::system(("umount '" + d + "'").c_str()), 0);
}

TEST(Cli, BadOutputPathsAreFoundBeforeTheRun) {
  const std::string d = test::temp_dir("cli_outpaths");
  std::ofstream(d + "/traj.txt") << "0 0 0\n5 1 1\n";
  const std::string traj = " --set trajectory_file=" + d + "/traj.txt";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--summary /nonexistent/s.json --log " + d + "/l.csv", "'--summary': '/nonexistent/s.json': folder '/nonexistent' does not exist"},
      {"--summary " + d + " --log " + d + "/l.csv", "is a directory"},
      {"--log " + d, "is a directory"},
      {"--log " + d + "/l.csv --summary " + d + "/l.params.xml", "is also the --log preferences copy output"},
      // item 5: outputs overwriting inputs or each other
      {"--log conf/parameters.xml", "is the --conf input"},
      {"--summary " + d + "/traj.txt --log " + d + "/l.csv" + traj, "is the trajectory_file input"},
      {"--summary " + d + "/x --log " + d + "/x", "is also the --log output"},
      {"--summary " + d + "/x --log " + d + "/../" + d.substr(5) + "/x", "is also the --log output"},
  };
  for (const auto& [args, message] : cases) {
    test::Proc r = test::run_binary("--quiet --set duration_s=1 " + args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << "\n" << r.out;
    expect_nothing_in(d, {"l.csv", "l.params.xml", "s.json", "x"});
    EXPECT_FALSE(exists(d + ".tmp")) << args;
  }
  EXPECT_EQ(test::slurp(d + "/traj.txt"), "0 0 0\n5 1 1\n");
}

TEST(Cli, ConfDirectoryIsBadInput) {
  test::Proc r = test::run_binary("--conf conf");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("conf: is a directory, not a preferences file"), std::string::npos) << r.out;
}

TEST(Cli, GroupNamesAreEscapedInTheSummary) {
  const std::string d = test::temp_dir("cli_groups");
  test::Proc r = test::run_binary("--quiet --set duration_s=1 --set 'groups=a\"b:0' --summary " + d + "/s.json");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string js = test::slurp(d + "/s.json");
  EXPECT_NE(js.find("\"name\": \"a\\\"b\""), std::string::npos) << js;
  EXPECT_EQ(std::system(("python3 -c 'import json,sys; json.load(open(sys.argv[1]))' " + d + "/s.json").c_str()), 0);
}

TEST(Cli, UnstableGainsExitWithStatus4AndNoSummary) {
  const std::string d = test::temp_dir("cli_diverge");
  for (const char* gain : {"att_kd=5000", "att_kp=1e6"}) {
    test::Proc r = test::run_binary(std::string("--quiet --set duration_s=5 --set ") + gain + " --summary " + d + "/s.json --log " + d + "/l.csv");
    EXPECT_EQ(r.status, 4) << gain << "\n" << r.out;
    EXPECT_NE(r.out.find("diverged"), std::string::npos) << r.out;
    expect_nothing_in(d, {"s.json", "l.csv", "l.params.xml"});
  }
}

TEST(Cli, XmlThatWasAcceptedButWrongIsRefused) {
  // Issue 14 item 7: each of these ran before, with a value other than the one written.
  const std::string d = test::temp_dir("cli_xml");
  auto conf = [&](const std::string& name, const std::string& body) {
    std::ofstream(d + "/" + name) << body;
    return " --conf " + d + "/" + name;
  };
  const std::string ok = "<parameters>\n  <agents>2</agents>\n  <duration_s>1</duration_s>\n</parameters>\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {conf("hex.xml", "<parameters>\n  <duration_s>0x1p3</duration_s>\n</parameters>\n"), "hex.xml:2: 'duration_s': '0x1p3' is not a number"},
      {conf("inf.xml", "<parameters>\n  <sigma_twr_m>inf</sigma_twr_m>\n</parameters>\n"), "inf.xml:2: 'sigma_twr_m': 'inf' is not a number"},
      {" --set duration_s=0x1p3", "'duration_s': '0x1p3' is not a number"},
      {" --set ranging_hz=1000", "'ranging_hz': value 1000 is out of range (expected a value in [0, 100])"},  // not [0, 1e+02]
      {" --set duration_s=0.001 --set sim_hz=400 --set ekf_hz=200", "'duration_s': shorter than one tick at sim_hz=400"},
      {conf("two.xml", ok + "<parameters>\n  <agents>3</agents>\n</parameters>\n"), "two.xml:5: 'parameters': a second root element"},
      {conf("trail.xml", ok + "agents=3\n"), "trail.xml:4: text after the root element"},
      {conf("nest.xml", "<parameters>\n  <agents><n>2</n></agents>\n</parameters>\n"), "nest.xml:2: 'agents': nested elements"},
      {conf("nest2.xml", "<parameters>\n  <agents>2<n/></agents>\n</parameters>\n"), "nest2.xml:2: 'agents': nested elements"},
      {conf("cdata.xml", "<parameters>\n  <agents><![CDATA[2]]></agents>\n</parameters>\n"), "cdata.xml:2: 'agents': CDATA in a value"},
      {conf("split.xml", "<parameters>\n  <agents>2<!-- x -->3</agents>\n</parameters>\n"), "split.xml:2: 'agents': the value is split"},
  };
  for (const auto& [args, message] : cases) {
    test::Proc r = test::run_binary("--quiet" + args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << "\n" << r.out;
  }
  // A comment beside the root and a comment between preferences stay fine.
  EXPECT_EQ(test::run_binary("--quiet" + conf("fine.xml", "<!-- c -->\n" + ok + "<!-- end -->\n")).status, 0);
  // A carriage return in a text preference survives the saved copy (&#13;), and that copy loads back the same.
  const std::string cr = conf("cr.xml", "<parameters>\n  <agents>2</agents>\n  <duration_s>1</duration_s>\n"
                                        "  <groups>a&#13;b:0</groups>\n</parameters>\n");
  test::Proc r = test::run_binary("--quiet" + cr + " --log " + d + "/l.csv");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string saved = test::slurp(d + "/l.params.xml");
  EXPECT_NE(saved.find("<groups>a&#13;b:0</groups>"), std::string::npos) << saved;
  r = test::run_binary("--quiet --conf " + d + "/l.params.xml --log " + d + "/l2.csv");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(test::slurp(d + "/l2.params.xml"), saved);
}

TEST(Cli, TwrExchangesTheBudgetRefusesAreCountedAndReported) {
  // Issue 14 item 6: 8 agents at 100 Hz asked for 8,000 exchanges and about half were silently dropped.
  const std::string d = test::temp_dir("cli_budget");
  test::Proc r = test::run_binary("8 --set ranging_hz=100 --set duration_s=2 --summary " + d + "/s.json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("TWR exchanges not answered: "), std::string::npos) << r.out;
  const std::string js = test::slurp(d + "/s.json");
  const size_t k = js.find("\"twr_no_reply_budget\": ");
  ASSERT_NE(k, std::string::npos) << js;
  const long budget = std::stol(js.substr(k + 23));
  const size_t a = js.find("\"twr_applied\": ");
  const long applied = std::stol(js.substr(a + 15));
  EXPECT_GT(budget, 400) << js;  // about half of the 1,600 asked for (SPEC 3.5 budget)
  EXPECT_GT(applied, 400) << js;
  EXPECT_LE(applied + budget, 8 * 100 * 2) << js;  // every exchange asked for is applied, refused or counted
}

TEST(Cli, HelpHintAndGroupSizesReadAsEnglish) {
  // Issue 14 item 17: "(expected see --help)" and "(group of 1 agents)".
  test::Proc r = test::run_binary("--bogus");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("'--bogus': unknown option or extra argument (expected an option listed by --help)"), std::string::npos)
      << r.out;
  r = test::run_binary("--set duration_s=1 --set 'groups=a:0; b:1,2'");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("(group of 1 agent)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(group of 2 agents)\n"), std::string::npos) << r.out;
}

TEST(Cli, ListParamsPrintsTheReference) {
  test::Proc r = test::run_binary("--list-params");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("| `ranging_hz` | real | Hz |"), std::string::npos);
}

}  // namespace
}  // namespace uwbsim
