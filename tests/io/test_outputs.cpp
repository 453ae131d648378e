// Output files (src/io/outputs.cpp): every write checked, temporary names, nothing left
// behind on failure. The failing stream is a real one: a file-size limit (RLIMIT_FSIZE)
// makes write() fail with EFBIG exactly as a full disk fails with ENOSPC.
#include <gtest/gtest.h>

#include <csignal>
#include <set>
#include <dirent.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "io/log_csv.h"
#include "io/outputs.h"
#include "io/summary.h"
#include "test_util.h"
#include "uwbsim/error.h"

namespace uwbsim {
namespace {

using test::exists;
using test::files_in;


// The row type CsvLog::write takes (whatever the engine names it).
template <class T> struct RowsOf;
template <class C, class A, class B> struct RowsOf<void (C::*)(A, B)> { using type = std::remove_cvref_t<A>; };
using Rows = RowsOf<decltype(&CsvLog::write)>::type;

// Limits the size of any file this process writes to `bytes` while alive.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    std::signal(SIGXFSZ, SIG_IGN);  // the write then fails with EFBIG instead of killing us
    ::getrlimit(RLIMIT_FSIZE, &old_);
    rlimit l = old_;
    l.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &l);
  }
  ~FileSizeLimit() { ::setrlimit(RLIMIT_FSIZE, &old_); }

 private:
  rlimit old_{};
};

TEST(Outputs, AWriteThatFailsThrowsAndLeavesNothing) {
  const std::string d = test::temp_dir("outputs_fail");
  const std::string path = d + "/big.txt";
  {
    FileSizeLimit limit(4096);
    CheckedFile f(path);
    for (int i = 0; i < 1000; ++i) f.printf("%04d 0123456789012345678901234567890123456789\n", i);
    EXPECT_THROW(f.finish(), OutputError);
  }
  EXPECT_FALSE(exists(path));
  EXPECT_EQ(files_in(d), std::set<std::string>{});
}

TEST(Outputs, AFailureSeenOnlyAtTheFlushIsCaught) {
  // One write smaller than stdio's buffer: it only reaches the file (and fails) at the flush.
  const std::string d = test::temp_dir("outputs_flush");
  const std::string path = d + "/s.json";
  {
    FileSizeLimit limit(10);
    EXPECT_THROW(write_file_atomically(path, std::string(1000, 'x')), OutputError);
  }
  EXPECT_FALSE(exists(path));
  EXPECT_EQ(files_in(d), std::set<std::string>{});
}

TEST(Outputs, SuccessRenamesIntoPlace) {
  const std::string d = test::temp_dir("outputs_ok");
  write_file_atomically(d + "/a.txt", "hello\n");
  EXPECT_EQ(test::slurp(d + "/a.txt"), "hello\n");
  EXPECT_EQ(files_in(d), std::set<std::string>{"a.txt"});
}

TEST(Outputs, LogAndResolvedPreferencesReportAFullDevice) {
  const std::string d = test::temp_dir("outputs_log");
  const Params p = test::params({"agents=1"});
  {
    FileSizeLimit limit(2000);
    CsvLog log(d + "/l.csv", p);
    Rows rows(200);
    log.write(rows, p.sim_hz);  // never throws
    EXPECT_THROW(log.close(), OutputError);
    EXPECT_THROW(write_resolved_params(p, d + "/l.params.xml"), OutputError);
  }
  EXPECT_FALSE(exists(d + "/l.csv"));
  EXPECT_FALSE(exists(d + "/l.params.xml"));
  EXPECT_EQ(files_in(d), std::set<std::string>{});
}

// Issue 24 item 4: one transaction for a run's outputs, older files untouched unless all succeed.
TEST(OutputTransaction, CommitsEveryOutputOrNoneAndKeepsOlderFiles) {
  const std::string d = test::temp_dir("outputs_tx");
  std::ofstream(d + "/a.txt") << "old a\n";
  {
    OutputTransaction tx;
    tx.text(d + "/a.txt", "new a\n");
    tx.text(d + "/b.txt", "new b\n");
    EXPECT_EQ(test::slurp(d + "/a.txt"), "old a\n");  // nothing visible before the commit
    tx.commit();
  }
  EXPECT_EQ(test::slurp(d + "/a.txt"), "new a\n");
  EXPECT_EQ(test::slurp(d + "/b.txt"), "new b\n");
  EXPECT_EQ(files_in(d), (std::set<std::string>{"a.txt", "b.txt"}));
  {  // not committed (an exception on the way): temporaries gone, older files as they were
    OutputTransaction tx;
    tx.text(d + "/a.txt", "newer a\n");
    tx.file(d + "/c.txt").write("c\n");
  }
  EXPECT_EQ(test::slurp(d + "/a.txt"), "new a\n");
  EXPECT_EQ(files_in(d), (std::set<std::string>{"a.txt", "b.txt"}));
  // The third output's destination became a folder after the checks: the commit fails there, and
  // the two outputs already in place are taken back (a.txt's older file restored, new.txt removed).
  ASSERT_EQ(::mkdir((d + "/z").c_str(), 0755), 0);
  std::ofstream(d + "/z/inside") << "x";
  {
    OutputTransaction tx;
    tx.text(d + "/a.txt", "newest a\n");
    tx.text(d + "/new.txt", "new\n");
    tx.text(d + "/z", "cannot replace a folder\n");
    EXPECT_THROW(tx.commit(), OutputError);
  }
  EXPECT_EQ(test::slurp(d + "/a.txt"), "new a\n");
  EXPECT_EQ(files_in(d), (std::set<std::string>{"a.txt", "b.txt", "z"}));
  // A write that fails (file-size limit): nothing renamed at all.
  {
    FileSizeLimit limit(100);
    OutputTransaction tx;
    tx.text(d + "/a.txt", "short\n");
    tx.text(d + "/b.txt", std::string(5000, 'x'));
    EXPECT_THROW(tx.commit(), OutputError);
  }
  EXPECT_EQ(test::slurp(d + "/a.txt"), "new a\n");
  EXPECT_EQ(test::slurp(d + "/b.txt"), "new b\n");
  EXPECT_EQ(files_in(d), (std::set<std::string>{"a.txt", "b.txt", "z"}));
}

TEST(OutputTransaction, TemporariesAreUniqueAndOnlyDeadProcessesOnesAreRemoved) {
  const std::string d = test::temp_dir("outputs_stale");
  const std::string prefix = temp_prefix(d + "/o.csv");
  EXPECT_EQ(prefix.rfind(d + "/o.csv.tmp.", 0), 0u) << prefix;  // <path>.tmp.<host>.
  EXPECT_EQ(prefix.back(), '.');
  EXPECT_GT(prefix.size(), d.size() + 12);
  // A process that is gone (a child that exited) and one that lives (this one's parent).
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  int st = 0;
  ::waitpid(child, &st, 0);
  const std::string dead = prefix + std::to_string(child) + ".AbC123";
  const std::string alive = prefix + std::to_string(::getppid()) + ".XyZ789";
  const std::string other_host = d + "/o.csv.tmp.elsewhere." + std::to_string(child) + ".QwE456";
  for (const std::string& f : {dead, alive, other_host, d + "/o.csv.tmp"}) std::ofstream(f) << "x";
  EXPECT_EQ(remove_stale_temporaries(d + "/o.csv"), 1);
  EXPECT_FALSE(exists(dead));
  EXPECT_TRUE(exists(alive));
  EXPECT_TRUE(exists(other_host));
  EXPECT_TRUE(exists(d + "/o.csv.tmp"));  // not a temporary of ours: someone's file
  CheckedFile a(d + "/o.csv"), b(d + "/o.csv");
  EXPECT_NE(a.temp(), b.temp());
  EXPECT_EQ(a.temp().rfind(prefix + std::to_string(::getpid()) + ".", 0), 0u) << a.temp();
}

TEST(Outputs, OutputPathsAreCheckedBeforeTheRun) {
  const std::string d = test::temp_dir("outputs_paths");
  EXPECT_THROW(check_output_path(d, "--summary"), InputError);                // a directory
  EXPECT_THROW(check_output_path("/nonexistent/x.json", "--summary"), InputError);  // no folder
  EXPECT_NO_THROW(check_output_path(d + "/x.json", "--summary"));
  EXPECT_THROW(check_outputs_distinct({{"--summary", d + "/x"}, {"--log", d + "/./x"}}, {}), InputError);
  EXPECT_THROW(check_outputs_distinct({{"--log", "conf/parameters.xml"}}, {{"--conf", "./conf/../conf/parameters.xml"}}), InputError);
  EXPECT_NO_THROW(check_outputs_distinct({{"--summary", d + "/x"}, {"--log", d + "/y"}}, {{"--conf", "conf/parameters.xml"}}));
}

TEST(Outputs, LogOnNamesNeverRepeatWithinASecond) {
  // Issue 14 item 13: `./swarmulator --seed 1; ./swarmulator --seed 2` in one second kept one log.
  const std::string d = test::temp_dir("outputs_lognames") + "/logs";
  const std::time_t now = 1765756800;
  std::set<std::string> names;
  for (int run = 0; run < 5; ++run) {
    const std::string n = unique_log_name(d, now, 42);  // same second, same pid: the worst case
    EXPECT_TRUE(names.insert(n).second) << n;
    EXPECT_FALSE(exists(n));
    write_file_atomically(n, "run " + std::to_string(run) + "\n");
  }
  EXPECT_NE(unique_log_name(d, now, 43), unique_log_name(d, now + 1, 43));
  for (const std::string& n : names) EXPECT_EQ(n.rfind(d + "/log_", 0), 0u) << n;
}

TEST(Summary, GroupNamesAreEscapedAndNonFiniteResultsRefused) {
  RunResult r;
  r.scheme = "cicu";
  r.groups.push_back({"a\"b\\c\x01", {0}, 0.5, 1.0});
  const std::string js = summary_json(r);
  EXPECT_NE(js.find("\"name\": \"a\\\"b\\\\c\\u0001\""), std::string::npos) << js;
  r.rmse_m = std::nan("");
  EXPECT_ANY_THROW(summary_json(r));
}

}  // namespace
}  // namespace uwbsim
