#include "batch.h"

#include "../io/outputs.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <exception>
#include <mutex>
#include <numeric>
#include <set>
#include <thread>
#include <utility>

#include "csv.h"
#include "uwbsim/error.h"
#include "uwbsim/plugins.h"
#include "uwbsim/trajectory.h"

namespace uwbsim::batch {
namespace {

std::string describe_row(const JobTable& t, size_t row) {
  std::string s = "(";
  for (size_t c = 0; c < t.columns.size(); ++c) s += (c ? " " : "") + t.columns[c] + "=" + t.rows[row][c];
  return s + ")";
}

// Run time grows with the number of agents (each adds a vehicle, a filter and a
// dynamic anchor) and with the simulated time (measured: n = 8 costs ~10x n = 1).
double run_cost(const Params& p) { return p.duration_s * (p.agents + 0.25); }

std::string clock_text(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
  return b;
}

}  // namespace

std::vector<std::string> result_columns(bool oracle, bool smoother) {
  static const std::vector<std::string> plain = {"rmse_m", "nees", "rejected_updates", "wall_s", "trace_hash", "status", "row_crc"};
  // SPEC 5.1 beside the run: the centralised EKF's RMSE, NEES and refused measurements, the PCRB, and rmse_m / bound_m.
  static const std::vector<std::string> with_oracle = {
      "rmse_m",  "nees",           "rejected_updates", "oracle_rmse_m", "oracle_nees", "oracle_rejected",
      "bound_m", "rmse_over_bound", "wall_s",          "trace_hash",    "status",      "row_crc"};
  std::vector<std::string> c = oracle ? with_oracle : plain;
  if (smoother)  // SPEC 5.3: the batch MAP smoother beside the run
    c.insert(c.end() - 4, {"smoother_rmse_m", "smoother_nees", "smoother_iterations", "smoother_converged"});
  return c;
}

Params load_base(const BaseConfig& base) {
  Params p = load_params_file(base.conf);
  for (const std::string& s : base.sets) apply_override(p, s, "command line (--set)");
  compile_scenario(p, base.sets.empty() ? base.conf : base.conf + " (after --set overrides)");  // the base alone must already be a valid scenario
  return p;
}

std::shared_ptr<const Scenario> job_scenario(const Params& base, const JobTable& t, size_t row, const std::string& name) {
  Params p = base;
  p.engine = "serial";  // one run per worker thread; results are engine-independent (SPEC 7)
  const std::string where = name + ", job " + std::to_string(row + 1) + " " + describe_row(t, row);
  for (size_t c = 0; c < t.columns.size(); ++c) apply_override(p, t.columns[c] + "=" + t.rows[row][c], where);
  return compile_scenario(p, where);
}

JobTable read_jobs(std::istream& in, const std::string& name, const Params& base) {
  JobTable t;
  std::set<std::string> known;
  for (const ParamInfo& i : param_table()) known.insert(i.key);
  std::string line;
  std::vector<std::string> fields;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::string where = name + ":" + std::to_string(lineno);
    if (!parse_csv_line(line, fields)) throw InputError(where, "", "malformed CSV record (unbalanced quotes)", "comma-separated fields, \"quoted\" where needed");
    if (t.columns.empty()) {
      std::set<std::string> seen;
      for (const std::string& k : fields) {
        if (!known.count(k)) throw InputError(where, k, "unknown preference in the job table header", "preference keys (see swarmulator --list-params)");
        if (!seen.insert(k).second) throw InputError(where, k, "column given twice", "each preference once");
      }
      t.columns = fields;
      continue;
    }
    if (fields.size() != t.columns.size())
      throw InputError(where, "", std::to_string(fields.size()) + " fields", std::to_string(t.columns.size()) + " fields as in the header");
    t.rows.push_back(fields);
  }
  if (t.columns.empty()) throw InputError(name, "", "empty job table", "a header line of preference keys, then one run per line");
  std::set<std::string> trajectories;
  std::set<std::pair<std::string, int>> probed;
  t.oracle = base.oracle == "on";
  t.smoother = base.reference == "smoother";
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const std::shared_ptr<const Scenario> sc = job_scenario(base, t, r, name);  // plug-ins, ranges, trajectories
    const Params& p = sc->prefs;
    t.cost.push_back(run_cost(p));
    t.oracle = t.oracle || p.oracle == "on";
    t.smoother = t.smoother || p.reference == "smoother";
    if (probed.insert({p.trajectory_file, p.agents}).second) {
      trajectories.insert(p.trajectory_file);
      for (int i = 0; i < p.agents; ++i)  // the numbered per-agent files that exist
        trajectories.insert(agent_trajectory_path(p.trajectory_file, i));
    }
  }
  for (const std::string& f : trajectories) load_waypoints(f);  // a bad file fails now, before any run
  t.inputs.assign(trajectories.begin(), trajectories.end());
  return t;
}

bool diverged(const RunResult& r) {
  if (!std::isfinite(r.rmse_m) || !std::isfinite(r.nees)) return true;
  for (const AgentResult& a : r.per_agent)
    if (!std::isfinite(a.rmse_m) || !std::isfinite(a.nees)) return true;
  if (r.oracle &&  // the reference beside the run is a result too: never a NaN in its columns
      (!std::isfinite(r.oracle_rmse_m) || !std::isfinite(r.oracle_nees) || !std::isfinite(r.bound_m) || !std::isfinite(r.rmse_over_bound)))
    return true;
  if (r.smoother && (!std::isfinite(r.smoother_rmse_m) || !std::isfinite(r.smoother_nees))) return true;
  return false;
}

std::string result_row(const std::vector<std::string>& values, const RunResult& r, bool oracle_columns,
                       bool smoother_columns) {
  std::vector<std::string> f = values;
  char b[64];
  // A diverged run is a row with status 'diverged' and no result values, never a NaN row.
  const bool bad = diverged(r);
  auto number = [&](double v, bool present) {
    std::snprintf(b, sizeof b, "%.10g", v);
    f.emplace_back(present ? b : "");
  };
  number(r.rmse_m, !bad);
  number(r.nees, !bad);
  f.push_back(bad ? "" : std::to_string(r.rejected_updates));
  if (oracle_columns) {  // a run with oracle=off in a table that has the columns leaves them empty
    const bool have = !bad && r.oracle;
    number(r.oracle_rmse_m, have);
    number(r.oracle_nees, have);
    f.push_back(have ? std::to_string(r.oracle_rejected) : "");
    number(r.bound_m, have);
    number(r.rmse_over_bound, have);
  }
  if (smoother_columns) {  // likewise empty for a run with reference=off
    const bool have = !bad && r.smoother;
    number(r.smoother_rmse_m, have);
    number(r.smoother_nees, have);
    f.push_back(have ? std::to_string(r.smoother_iterations) : "");
    f.push_back(have ? (r.smoother_converged ? "1" : "0") : "");
  }
  std::snprintf(b, sizeof b, "%.4f", r.wall_s);
  f.emplace_back(b);
  std::snprintf(b, sizeof b, "%016" PRIx64, r.trace_hash);
  f.emplace_back(b);
  f.emplace_back(bad ? "diverged" : "ok");
  f.push_back(row_crc(f));
  return csv_line(f);
}

size_t run_jobs(const Params& base, const JobTable& t, const RunnerOptions& opt, std::FILE* out, std::FILE* progress) {
  const size_t n = t.rows.size();
  // Heaviest first: the long runs do not end up alone at the tail (LPT scheduling).
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return t.cost[a] > t.cost[b]; });
  const double total_cost = std::accumulate(t.cost.begin(), t.cost.end(), 0.0);

  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mu;  // guards everything below
  size_t written = 0;
  double done_cost = 0;
  std::exception_ptr failure;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_draw = t0 - std::chrono::hours(1);
  const size_t grand_total = n + opt.done_before;

  auto draw = [&](bool final) {  // with mu held
    if (!opt.progress || !progress) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_draw).count();
    if (!final && since < (opt.progress_tty ? 0.2 : 10.0)) return;
    last_draw = now;
    const double el = std::chrono::duration<double>(now - t0).count();
    const double eta = done_cost > 0 ? el * (total_cost - done_cost) / done_cost : -1;
    const size_t shown = written + opt.done_before;
    const double frac = grand_total ? static_cast<double>(shown) / grand_total : 1.0;
    const int width = 30;
    std::string bar(static_cast<size_t>(frac * width + 1e-9), '#');
    bar.resize(width, '.');
    std::fprintf(progress, "%s[%s] %zu/%zu %5.1f%%  %.1f runs/s  elapsed %s  ETA %s%s", opt.progress_tty ? "\r" : "",
                 bar.c_str(), shown, grand_total, 100 * frac, el > 0 ? written / el : 0.0, clock_text(el).c_str(),
                 final ? "0:00" : clock_text(eta).c_str(), opt.progress_tty && !final ? "  " : "\n");
    std::fflush(progress);
  };

  auto worker = [&] {
    while (!stop.load()) {
      const size_t k = next.fetch_add(1);
      if (k >= n) return;
      const size_t row = order[k];
      try {
        const std::shared_ptr<const Scenario> sc = job_scenario(base, t, row, "job table");
        RunResult r;
        const auto w0 = std::chrono::steady_clock::now();
        try {
          r = run_scenario(*sc);
        } catch (const RunDiverged&) {  // stopped during the run: a 'diverged' row, the sweep goes on
          r.rmse_m = r.nees = std::nan("");
          r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        }
        const std::string line = result_row(t.rows[row], r, t.oracle, t.smoother) + "\n";
        std::lock_guard<std::mutex> lock(mu);
        errno = 0;
        if (std::fputs(line.c_str(), out) < 0 || std::fflush(out) != 0) {
          const int e = errno ? errno : EIO;
          throw OutputError(opt.out_name, std::string("cannot write the results table: ") + std::strerror(e));
        }
        ++written;
        done_cost += t.cost[row];
        draw(false);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!failure) failure = std::current_exception();
        stop.store(true);
        return;
      }
    }
  };
  const int nt = static_cast<int>(std::max<size_t>(1, std::min<size_t>(static_cast<size_t>(std::max(1, opt.threads)), n)));
  std::vector<std::thread> pool;
  for (int i = 0; i < nt; ++i) pool.emplace_back(worker);
  for (std::thread& th : pool) th.join();
  if (failure) {
    if (opt.progress && progress && opt.progress_tty) std::fputc('\n', progress);
    std::rethrow_exception(failure);
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    draw(true);
  }
  return written;
}

}  // namespace uwbsim::batch
