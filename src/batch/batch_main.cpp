// swarmulator-batch: the in-process runner behind scripts/sweep.sh (docs/sweeps.md).
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "batch.h"
#include "csv.h"
#include "../io/outputs.h"
#include "../io/paths.h"
#include "uwbsim/error.h"

namespace {

const char* kUsage =
    "usage: swarmulator-batch --jobs FILE|- [--out FILE.csv|-] [options]\n"
    "Runs every row of a job table (CSV: a header of preference keys, e.g.\n"
    "agents,ranging_hz,seed, then one run per line) with the serial engine on J\n"
    "worker threads, appending one results row per finished run (flushed):\n"
    "the job's columns, then rmse_m,nees,rejected_updates,wall_s,trace_hash,status,row_crc\n"
    "(status ok, or diverged: a run that stopped being finite, with no result values;\n"
    "row_crc: CRC-32 of the other fields joined by U+001F). When some run has oracle=on\n"
    "(SPEC 5.1), oracle_rmse_m,oracle_nees,oracle_rejected,bound_m,rmse_over_bound follow\n"
    "rejected_updates (empty for the runs with oracle=off). When some run has\n"
    "reference=smoother (SPEC 5.3), smoother_rmse_m,smoother_nees,smoother_iterations,\n"
    "smoother_converged follow (empty for the runs without it).\n"
    "Every row is validated before the first run; bad input exits with status 2\n"
    "and leaves the results table untouched; a table that cannot be written (disk\n"
    "full) exits with status 3 naming it and the reason. Rows appear in completion order.\n"
    "  --jobs FILE|-       the job table ('-' = standard input)\n"
    "  --out FILE|-        results table, appended to (default '-' = standard output);\n"
    "                      an existing table must have the same header\n"
    "  --conf FILE         preferences file (default: conf/parameters.xml of the source tree the\n"
    "                      binary was built in, else of the working directory)\n"
    "  --set KEY=VALUE     override a preference for every run (repeatable)\n"
    "  --threads J         worker threads (default: the number of cores)\n"
    "  --progress auto|on|off   progress bar with ETA on standard error (auto: when it is a terminal)\n"
    "  --done-before N     runs already done (resume), for the progress bar\n"
    "  --name TEXT         what to call the job table in messages\n"
    "  --check             validate the job table and exit (nothing is run or written)\n"
    "  --list-columns      with --check: then print the results table's header line\n"
    "  --list-inputs       with --check: then print every file the runs read (preferences,\n"
    "                      trajectories), one per line (after the header with --list-columns)\n"
    "  --list-keys         print every preference key, one per line\n"
    "  --lock-fd N --lock-file FILE   (scripts/sweep.sh) descriptor N holds the flock on FILE, the\n"
    "                      table's lock: FILE is removed when the runner ends, if it is still that file\n"
    "  --help              this text\n";

using uwbsim::InputError;

long parse_count(const std::string& v, const char* opt, long min) {
  char* end = nullptr;
  long x = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || x < min)
    throw InputError("command line", opt, "'" + v + "' is not an integer >= " + std::to_string(min), "an integer >= " + std::to_string(min));
  return x;
}

// The sweep's lock file (scripts/sweep/sweeplib.py TableLock), inherited locked across exec: removed
// when the runner ends, whatever the outcome, while the lock is still held and only if the path is still
// the locked file (a sweep that then opens the removed file sees that and locks the new one).
struct InheritedLock {
  long fd = -1;
  std::string path;
  ~InheritedLock() {
    if (fd < 0 || path.empty()) return;
    struct stat held, named;
    if (::fstat(static_cast<int>(fd), &held) == 0 && ::stat(path.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
        held.st_ino == named.st_ino)
      ::unlink(path.c_str());
  }
};

// What the command line asks for (parse), then the run (run_batch): the simulator's split (app/cli.h).
struct BatchRequest {
  uwbsim::batch::BaseConfig base;
  std::string jobs_path, out_path = "-", progress = "auto", name;
  long threads = static_cast<long>(std::thread::hardware_concurrency());
  long done_before = 0;
  bool check = false, list_inputs = false, list_columns = false;
  bool help = false, list_keys = false;
};

BatchRequest parse_batch_cli(int argc, char** argv, InheritedLock& lock) {
  BatchRequest q;
  bool conf_given = false;
  auto value = [&](int& i, const char* opt) -> std::string {
    if (i + 1 >= argc) throw InputError("command line", opt, "missing value", std::string("a value after ") + opt);
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      q.help = true;
      return q;
    } else if (a == "--list-keys") {
      q.list_keys = true;
      return q;
    } else if (a == "--jobs") {
      q.jobs_path = value(i, "--jobs");
    } else if (a == "--out") {
      q.out_path = value(i, "--out");
    } else if (a == "--conf") {
      q.base.conf = value(i, "--conf");
      conf_given = true;
    } else if (a == "--set") {
      q.base.sets.push_back(value(i, "--set"));
    } else if (a == "--threads") {
      q.threads = parse_count(value(i, "--threads"), "--threads", 1);
    } else if (a == "--progress") {
      q.progress = value(i, "--progress");
      if (q.progress != "auto" && q.progress != "on" && q.progress != "off")
        throw InputError("command line", "--progress", "'" + q.progress + "'", "auto, on or off");
    } else if (a == "--done-before") {
      q.done_before = parse_count(value(i, "--done-before"), "--done-before", 0);
    } else if (a == "--name") {
      q.name = value(i, "--name");
    } else if (a == "--lock-fd") {
      lock.fd = parse_count(value(i, "--lock-fd"), "--lock-fd", 0);
    } else if (a == "--lock-file") {
      lock.path = value(i, "--lock-file");
    } else if (a == "--check") {
      q.check = true;
    } else if (a == "--list-inputs") {
      q.list_inputs = true;
    } else if (a == "--list-columns") {
      q.list_columns = true;
    } else {
      throw InputError("command line", a, "unknown option or extra argument", "an option listed by --help");
    }
  }
  if (q.jobs_path.empty()) throw InputError("command line", "--jobs", "no job table given", "--jobs FILE or --jobs -");
  if (q.list_inputs && !q.check) throw InputError("command line", "--list-inputs", "given without --check", "--check --list-inputs");
  if (q.list_columns && !q.check) throw InputError("command line", "--list-columns", "given without --check", "--check --list-columns");
  // Like the simulator: without --conf, the source tree's preferences (found from the binary), so
  // swarmulator-batch runs from any folder; else conf/parameters.xml under the working directory.
  if (!conf_given) {
    const std::string root = uwbsim::data_root();
    if (!root.empty()) q.base.conf = root + "/conf/parameters.xml";
  }
  if (q.threads < 1) q.threads = 1;
  return q;
}

// The results table opened for appending, its header written when it is new. The table is not an
// output transaction (src/io/outputs.h): rows are flushed as runs finish so that an interrupted sweep
// keeps them and `sweep.sh --resume` carries on (docs/sweeps.md). What is checked first leaves an
// existing table untouched on a mismatch.
std::FILE* open_results_table(const std::string& out_path, const std::string& out_name, const std::string& header_line) {
  std::FILE* out = stdout;
  if (out_path != "-") {
    uwbsim::check_output_path(out_path, "--out");  // the simulator's check: a folder, no folder, not writable
    std::ifstream old(out_path, std::ios::binary);
    if (old) {
      std::string content((std::istreambuf_iterator<char>(old)), std::istreambuf_iterator<char>());
      if (!content.empty()) {
        const std::string first = content.substr(0, content.find('\n'));
        if (first != header_line && first != header_line + "\r")
          throw InputError(out_path, "", "the existing table has another header ('" + first + "')", "'" + header_line + "'");
        if (content.back() != '\n')
          throw InputError(out_path, "", "ends in a partial row", "a table of complete lines (scripts/sweep.sh --resume repairs it)");
      }
    }
    out = std::fopen(out_path.c_str(), "a");
    if (!out)
      throw InputError(out_path, "", std::string("cannot open the results table for appending: ") + std::strerror(errno),
                       "a writable path");
  }
  if (out == stdout || std::ftell(out) == 0) {
    errno = 0;
    if (std::fprintf(out, "%s\n", header_line.c_str()) < 0 || std::fflush(out) != 0)
      throw uwbsim::OutputError(out_name, std::string("cannot write the results table: ") + std::strerror(errno ? errno : EIO));
  }
  return out;
}

int run_batch(const BatchRequest& q) {
  const uwbsim::Params p = uwbsim::batch::load_base(q.base);
  uwbsim::batch::JobTable t;
  if (q.jobs_path == "-") {
    t = uwbsim::batch::read_jobs(std::cin, q.name.empty() ? "job table (standard input)" : q.name, p);
  } else {
    std::ifstream in(q.jobs_path);
    if (!in) throw InputError(q.jobs_path, "", "cannot open the job table", "a readable CSV file");
    t = uwbsim::batch::read_jobs(in, q.name.empty() ? q.jobs_path : q.name, p);
  }
  std::vector<std::string> header = t.columns;
  for (const std::string& c : uwbsim::batch::result_columns(t.oracle, t.smoother)) header.push_back(c);
  const std::string header_line = uwbsim::batch::csv_line(header);
  if (q.check) {
    std::printf("%zu jobs OK\n", t.rows.size());
    if (q.list_columns) std::printf("%s\n", header_line.c_str());
    if (q.list_inputs) {
      std::printf("%s\n", q.base.conf.c_str());
      for (const std::string& f : t.inputs) std::printf("%s\n", f.c_str());
    }
    return 0;
  }
  const std::string out_name = q.out_path == "-" ? "standard output" : q.out_path;
  std::FILE* out = open_results_table(q.out_path, out_name, header_line);
  uwbsim::batch::RunnerOptions opt;
  opt.threads = static_cast<int>(q.threads);
  opt.progress_tty = isatty(2) != 0;
  opt.progress = q.progress == "on" || (q.progress == "auto" && opt.progress_tty);
  opt.done_before = static_cast<size_t>(q.done_before);
  opt.out_name = out_name;
  uwbsim::batch::run_jobs(p, t, opt, out, stderr);
  errno = 0;
  if (out != stdout && std::fclose(out) != 0)
    throw uwbsim::OutputError(out_name, std::string("cannot close the results table: ") + std::strerror(errno ? errno : EIO));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  InheritedLock lock;
  try {
    const BatchRequest q = parse_batch_cli(argc, argv, lock);
    if (q.help) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (q.list_keys) {
      for (const uwbsim::ParamInfo& p : uwbsim::param_table()) std::printf("%s\n", p.key.c_str());
      return 0;
    }
    return run_batch(q);
  } catch (const InputError& e) {
    std::fprintf(stderr, "swarmulator-batch: %s\n", e.what());
    return uwbsim::kExitBadInput;
  } catch (const uwbsim::OutputError& e) {
    // The rows before the failure are complete lines; a torn last one is what sweep.sh --resume repairs.
    std::fprintf(stderr, "swarmulator-batch: %s\n", e.what());
    return uwbsim::kExitWriteError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swarmulator-batch: error: %s\n", e.what());
    return 1;
  }
}
