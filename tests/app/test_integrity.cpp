// Issue 24 item 4: the integrity defects the attack work found in the command line — older outputs
// deleted by a failed run, inputs overwritten with exit 0, a saved preferences file that does not
// read back, joint filters without a size limit, absurd finite inputs accepted, fixed temporary names.
// Each test runs the binary (SWARMULATOR_BIN: scripts/regressions_vs_old.sh runs them on an old build).
#include <gtest/gtest.h>

#include <dirent.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "test_util.h"

namespace uwbsim {
namespace {

using test::exists;
using test::files_in;


void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// A full file system for the outputs that must fail (needs root to mount; the tests skip otherwise).
class FullDisk {
 public:
  explicit FullDisk(const std::string& d) : d_(d) {
    ok_ = ::geteuid() == 0 && std::system(("mount -t tmpfs -o size=64k tmpfs '" + d + "' 2>/dev/null").c_str()) == 0;
    if (ok_) (void)std::system(("dd if=/dev/zero of='" + d + "/fill' bs=1k count=200 2>/dev/null; true").c_str());
  }
  ~FullDisk() {
    if (ok_) (void)std::system(("umount '" + d_ + "'").c_str());
  }
  bool ok() const { return ok_; }

 private:
  std::string d_;
  bool ok_ = false;
};

std::string trace_hash(const std::string& json) {
  std::smatch m;
  return std::regex_search(json, m, std::regex("\"trace_hash\": \"([0-9a-f]{16})\"")) ? m[1].str() : "";
}

// A short simulated flight's flight log (1 agent, 1 s): the input of the replay tests.
std::string flight_log(const std::string& d) {
  const std::string f = d + "/flight.csv";
  test::Proc r = test::run_binary("1 --quiet --set duration_s=1 --flight-log " + f);
  EXPECT_EQ(r.status, 0) << r.out;
  return f;
}

TEST(Integrity24, AFailedRunLeavesOlderOutputsAsTheyWere) {
  // The reproducer: echo OLD >o.csv; swarmulator --log o.csv --summary FULL/s.json -> exit 3 and o.csv was gone.
  const std::string d = test::temp_dir("integ_older");
  const std::string full = d + "/full";
  ASSERT_EQ(::mkdir(full.c_str(), 0755), 0);
  FullDisk disk(full);
  if (!disk.ok()) GTEST_SKIP() << "cannot mount a tmpfs (not root)";
  const std::string flight = flight_log(d);
  const std::string flight_text = test::slurp(flight);
  write(d + "/o.csv", "OLD log\n");
  write(d + "/o.params.xml", "OLD preferences\n");
  write(d + "/f.csv", "OLD flight log\n");
  const std::set<std::string> before = files_in(d);
  test::Proc r = test::run_binary("--quiet --set duration_s=1 --log " + d + "/o.csv --flight-log " + d + "/f.csv --summary " +
                                  full + "/s.json");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find(full + "/s.json"), std::string::npos) << r.out;
  EXPECT_EQ(test::slurp(d + "/o.csv"), "OLD log\n");
  EXPECT_EQ(test::slurp(d + "/o.params.xml"), "OLD preferences\n");
  EXPECT_EQ(test::slurp(d + "/f.csv"), "OLD flight log\n");
  EXPECT_EQ(files_in(d), before);  // no temporary left, nothing new
  EXPECT_EQ(files_in(full), std::set<std::string>{"fill"});
  // The replay's outputs: the same transaction.
  test::Proc rr = test::run_binary("1 --quiet --replay " + flight + " --log " + d + "/o.csv --summary " + full + "/s.json");
  EXPECT_EQ(rr.status, 3) << rr.out;
  EXPECT_EQ(test::slurp(d + "/o.csv"), "OLD log\n");
  EXPECT_EQ(test::slurp(flight), flight_text);
  EXPECT_EQ(files_in(d), before);
}

TEST(Integrity24, AnOutputIsNeverAnInputOrAnotherOutputsTemporary) {
  const std::string d = test::temp_dir("integ_inputs");
  const std::string chan_text = test::slurp(test::source_dir() + "/conf/channel/util.xml");
  write(d + "/chan.xml", chan_text);
  const std::string traj_text = "0 0 0\n10 1 1\n20 0 0\n";
  write(d + "/traj.txt", traj_text);
  const std::string conf_text = test::slurp(test::source_dir() + "/conf/parameters.xml");
  write(d + "/c.xml", conf_text);
  const std::string flight = flight_log(d);
  const std::string flight_text = test::slurp(flight);
  const std::string fitted = " --set channel=fitted --set channel_file=" + d + "/chan.xml";
  const std::string traj = " --set trajectory_file=" + d + "/traj.txt";
  const std::vector<std::pair<std::string, std::string>> refused = {
      {"--set duration_s=1" + fitted + " --summary " + d + "/chan.xml", "is the channel_file input"},
      {"--set duration_s=1" + traj + " --lcm file://" + d + "/traj.txt?mode=w", "is the trajectory_file input"},
      {"--set duration_s=1 --conf " + d + "/c.xml" + traj + " --lcm file://" + d + "/c.xml?mode=w", "is the --conf input"},
      {"1 --replay " + flight + traj + " --log " + d + "/traj.txt", "is the trajectory_file input"},
      {"1 --replay " + flight + fitted + " --summary " + d + "/chan.xml", "is the channel_file input"},
  };
  for (const auto& [args, message] : refused) {
    write(d + "/chan.xml", chan_text);  // each case on intact inputs (an old build overwrote them)
    write(d + "/traj.txt", traj_text);
    write(d + "/c.xml", conf_text);
    write(flight, flight_text);
    test::Proc r = test::run_binary("--quiet " + args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << "\n" << r.out;
    EXPECT_EQ(test::slurp(d + "/chan.xml"), chan_text) << args;
    EXPECT_EQ(test::slurp(d + "/traj.txt"), traj_text) << args;
    EXPECT_EQ(test::slurp(flight), flight_text) << args;
    EXPECT_EQ(test::slurp(d + "/c.xml"), conf_text) << args;
  }
  // A file named like another output's temporary (FILE.tmp) is a file like any other: kept, or
  // written as the output it is. (Before: the log went to s.json.tmp, then the summary's temporary
  // s.json.tmp overwrote it; a trajectory t.json.tmp was overwritten and renamed away by --summary t.json.)
  test::Proc r = test::run_binary("--quiet --set duration_s=1 --summary " + d + "/s.json --log " + d + "/s.json.tmp");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(test::slurp(d + "/s.json").find("\"trace_hash\""), std::string::npos);
  EXPECT_EQ(test::slurp(d + "/s.json.tmp").rfind("# uwbsim log", 0), 0u);
  write(d + "/t.json.tmp", traj_text);
  r = test::run_binary("--quiet --set duration_s=1 --set trajectory_file=" + d + "/t.json.tmp --summary " + d + "/t.json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(test::slurp(d + "/t.json.tmp"), traj_text);
  EXPECT_NE(test::slurp(d + "/t.json").find("\"trace_hash\""), std::string::npos);
}

TEST(Integrity24, SavedPreferencesReadBackWithAnyObstacleMaterial) {
  // A material with ':' (the text form's separator) and XML's special characters.
  const std::string d = test::temp_dir("integ_material");
  std::string chan = test::slurp(test::source_dir() + "/conf/channel/util.xml");
  for (const std::string g : {"anchor_tag/metal\"", "anchor_anchor/metal\""}) {
    const size_t at = chan.find(g);
    ASSERT_NE(at, std::string::npos) << g;
    chan.replace(at, g.size(), g.substr(0, g.size() - 1) + ":a&amp;b\"");
  }
  write(d + "/chan.xml", chan);
  write(d + "/conf.xml", "<parameters>\n  <agents>2</agents>\n  <duration_s>2</duration_s>\n  <channel>fitted</channel>\n"
                         "  <channel_file>chan.xml</channel_file>\n  <obstacles>\n"
                         "    <obstacle material=\"metal:a&amp;b\">-1,-1; 1,-1; 1,1; -1,1; -1,-1</obstacle>\n"
                         "  </obstacles>\n</parameters>\n");
  test::Proc r = test::run_binary("--quiet --conf " + d + "/conf.xml --log " + d + "/l.csv --summary " + d + "/s1.json");
  ASSERT_EQ(r.status, 0) << r.out;
  test::Proc again = test::run_binary("--quiet --conf " + d + "/l.params.xml --summary " + d + "/s2.json");
  ASSERT_EQ(again.status, 0) << again.out;
  EXPECT_EQ(trace_hash(test::slurp(d + "/s1.json")), trace_hash(test::slurp(d + "/s2.json")));
  EXPECT_NE(trace_hash(test::slurp(d + "/s1.json")), "");
}

// Runs the binary from the repository root with a shell prefix (ulimit) before it.
test::Proc run_with(const std::string& prefix, const std::string& args) {
  return test::run_shell(std::string("cd '") + test::source_dir() + "' && " + prefix + " '" + test::binary() +
                         "' --no-window --quiet " + args + " 2>&1");
}

// A 4 GB address-space limit: the sanitizers' shadow memory cannot be mapped under it, so their builds
// run without it (the refusal comes before any allocation, so the check is the same).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr const char* kAddressLimit = "";
#else
constexpr const char* kAddressLimit = "ulimit -v 4000000;";
#endif

TEST(Integrity24, JointFiltersRefuseWhatWillNotFit) {
  // Before: 4,096 agents with oracle=on ended in std::bad_alloc (exit 1); 257 with scheme=central ran
  // (O(n^3) per simulated second). A 4 GB address-space limit makes the old allocation fail fast.
  test::Proc r = run_with(kAddressLimit, "4096 --set oracle=on --set duration_s=0.01");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("at most 256 agents with scheme=central or oracle=on"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("MB"), std::string::npos) << r.out;  // says why
  r = run_with(kAddressLimit, "257 --set scheme=central --set duration_s=0.001");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("'agents': 257 agents with scheme=central"), std::string::npos) << r.out;
  r = run_with("", "256 --set scheme=central --set duration_s=0.001 --set ranging_hz=0");
  EXPECT_EQ(r.status, 0) << r.out;  // the limit itself runs
}

TEST(Integrity24, ReplayRefusesAbsurdFiniteInputs) {
  const std::string d = test::temp_dir("integ_replay");
  const std::string flight = flight_log(d);
  std::ifstream in(flight);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 10u);
  std::vector<std::string> header;
  {
    std::stringstream ss(lines[1]);
    for (std::string c; std::getline(ss, c, ',');) header.push_back(c);
  }
  auto column = [&](const std::string& name) {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << name;
    return size_t{0};
  };
  // Replaces one field of data line `k` (a 0-based index into lines) and writes the file.
  auto with = [&](size_t k, const std::string& col, const std::string& v) {
    std::vector<std::string> f;
    std::stringstream ss(lines[k]);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    while (f.size() < header.size()) f.push_back("");
    f[column(col)] = v;
    std::string row;
    for (size_t i = 0; i < f.size(); ++i) row += (i ? "," : "") + f[i];
    std::string out;
    for (size_t i = 0; i < lines.size(); ++i) out += (i == k ? row : lines[i]) + "\n";
    const std::string p = d + "/bad.csv";
    write(p, out);
    return p;
  };
  const struct {
    size_t line;
    const char* col;
    const char* value;
  } cases[] = {{5, "acc_x_mps2", "1e300"}, {2, "init_x_m", "1e300"}, {7, "pred_dt_s", "1e9"}, {2, "t_s", "-5"}};
  for (const auto& c : cases) {
    const std::string p = with(c.line, c.col, c.value);
    test::Proc r = test::run_binary("1 --quiet --replay " + p + " --summary " + d + "/s.json");
    EXPECT_EQ(r.status, 2) << c.col << "\n" << r.out;
    EXPECT_NE(r.out.find(p + ":" + std::to_string(c.line + 1) + ": '" + c.col + "'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("out of range"), std::string::npos) << r.out;
    EXPECT_FALSE(exists(d + "/s.json"));
  }
}

TEST(Integrity24, ChannelLawsAreBounded) {
  const std::string d = test::temp_dir("integ_law");
  std::string chan = test::slurp(test::source_dir() + "/conf/channel/util.xml");
  const std::string los = "<law group=\"los\"";
  const size_t at = chan.find(los);
  ASSERT_NE(at, std::string::npos);
  const size_t scale = chan.find("scale_m=\"", at);
  chan.replace(scale, chan.find('"', scale + 9) + 1 - scale, "scale_m=\"1e200\"");
  write(d + "/chan.xml", chan);
  const int line = static_cast<int>(std::count(chan.begin(), chan.begin() + static_cast<long>(at), '\n')) + 1;
  test::Proc r = test::run_binary("--quiet --set duration_s=2 --set channel=fitted --set channel_file=" + d +
                                  "/chan.xml --summary " + d + "/s.json");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find(d + "/chan.xml:" + std::to_string(line) + ": 'scale_m': '1e200' is out of range"), std::string::npos)
      << r.out;
  EXPECT_FALSE(exists(d + "/s.json"));
}

TEST(Integrity24, TemporariesAreUniqueAndStaleOnesCleaned) {
  const std::string d = test::temp_dir("integ_tmp");
  // A file that happens to be called like the old fixed temporary is nobody's temporary.
  write(d + "/l.csv.tmp", "someone's notes\n");
  test::Proc ok = test::run_binary("--quiet --set duration_s=1 --log " + d + "/l.csv");
  ASSERT_EQ(ok.status, 0) << ok.out;
  EXPECT_EQ(test::slurp(d + "/l.csv.tmp"), "someone's notes\n");
  EXPECT_EQ(files_in(d), (std::set<std::string>{"l.csv", "l.csv.tmp", "l.params.xml"}));
  // kill -9 in the middle of a run: its temporary stays (nothing can remove it) but is harmless and
  // the next run writing that output removes it (its process is gone).
  const std::string cmd = "cd '" + test::source_dir() + "' && exec '" + test::binary() +
                          "' --no-window --quiet --set duration_s=100000 --log " + d + "/k.csv >/dev/null 2>&1 & echo $!";
  test::Proc started = test::run_shell(cmd);
  const pid_t pid = static_cast<pid_t>(std::stol(started.out));
  auto temporaries = [&] {
    int n = 0;
    for (const std::string& f : files_in(d)) n += f.rfind("k.csv", 0) == 0 && f != "k.csv";
    return n;
  };
  for (int i = 0; i < 500 && temporaries() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  (void)test::run_shell("while kill -0 " + std::to_string(pid) + " 2>/dev/null; do sleep 0.01; done");
  EXPECT_GE(temporaries(), 1);
  EXPECT_FALSE(exists(d + "/k.csv.tmp"));  // never the fixed name
  test::Proc next = test::run_binary("--quiet --set duration_s=1 --log " + d + "/k.csv");
  ASSERT_EQ(next.status, 0) << next.out;
  EXPECT_EQ(files_in(d), (std::set<std::string>{"l.csv", "l.csv.tmp", "l.params.xml", "k.csv", "k.params.xml"}));
}

}  // namespace
}  // namespace uwbsim
