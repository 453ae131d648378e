// The replay path (issue 13 item 5): --flight-log records every agent's EKF inputs without changing a
// bit of the run, --replay of that file reproduces the simulator's own estimates bit for bit (every
// agent, every sample), a changed input shows, and bad files exit 2 naming file:line and the column.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "app/log_observers.h"
#include "core/text.h"
#include "io/flight_log.h"
#include "replay/replay.h"
#include "test_util.h"
#include "uwbsim/error.h"

namespace uwbsim {
namespace {

RunResult run_with_flight_log(const Scenario& s, const std::string& path) {
  return run_with_files(s, {"", path});
}

TEST(Replay, FlightLogOffOrOnChangesNoBitOfTheRun) {
  const auto s = test::scenario({"agents=4", "duration_s=20", "scheme=cicu"});
  const std::string d = test::temp_dir("replay_off");
  const RunResult off = run_scenario(*s);
  const RunResult on = run_with_flight_log(*s, d + "/f.csv");
  EXPECT_EQ(on.trace_hash, off.trace_hash);
  EXPECT_EQ(on.rmse_m, off.rmse_m);
  EXPECT_EQ(on.nees, off.nees);
  ASSERT_EQ(on.per_agent.size(), off.per_agent.size());
  for (size_t i = 0; i < on.per_agent.size(); ++i) {
    EXPECT_EQ(on.per_agent[i].tdoa_applied, off.per_agent[i].tdoa_applied);
    EXPECT_EQ(on.per_agent[i].twr_applied, off.per_agent[i].twr_applied);
  }
}

TEST(Replay, FlightLogBytesAreTheSameInEveryEngine) {
  const std::string d = test::temp_dir("replay_engines");
  std::string first;
  for (const char* e : {"engine=serial", "engine=pool", "engine=threads"}) {
    const auto s = test::scenario({"agents=4", "duration_s=5", "threads=3", e});
    run_with_flight_log(*s, d + "/f.csv");
    const std::string text = test::slurp(d + "/f.csv");
    ASSERT_FALSE(text.empty()) << e;
    if (first.empty()) first = text;
    EXPECT_EQ(text, first) << e;
  }
}

// The acceptance item: a replayed log of a simulated 4-agent ranging flight reproduces the simulator's
// own estimates, every agent, every sample; with robust updates too (their run-length state is replayed).
TEST(Replay, ReplayOfASimulatedFourAgentRangingFlightIsBitIdentical) {
  const std::string d = test::temp_dir("replay_identical");
  for (const char* scheme : {"scheme=cicu", "scheme=cu", "scheme=simple"}) {
    for (const char* robust : {"robust=off", "robust=huber"}) {
      const auto s = test::scenario({"agents=4", "duration_s=30", scheme, robust});
      ASSERT_TRUE(s->ranging);
      const RunResult run = run_with_flight_log(*s, d + "/f.csv");
      const ReplayResult r = replay_flight_log(*s, d + "/f.csv");
      const int64_t steps = s->total_ticks / s->ticks_per_ekf;  // EKF ticks 0, tpe, ... < total_ticks
      ASSERT_EQ(r.agents.size(), 4u) << scheme << " " << robust;
      EXPECT_EQ(static_cast<int64_t>(r.rows.size()), 4 * steps);
      for (const ReplayAgent& a : r.agents) {
        const AgentResult& sim = run.per_agent[static_cast<size_t>(a.id)];
        EXPECT_EQ(a.rows, steps);
        EXPECT_EQ(a.compared_rows, a.rows);
        EXPECT_EQ(a.identical_rows, a.rows) << scheme << " " << robust << " agent " << a.id;
        EXPECT_EQ(a.max_abs_diff_pos_m, 0.0);
        EXPECT_EQ(a.max_abs_diff_cov_m2, 0.0);
        // The same measurements reached the same decisions.
        EXPECT_EQ(a.tdoa_applied, sim.tdoa_applied);
        EXPECT_EQ(a.tdoa_rejected, sim.tdoa_rejected);
        EXPECT_EQ(a.twr_applied, sim.twr_applied) << scheme << " " << robust;
        EXPECT_EQ(a.twr_rejected, sim.twr_rejected);
        EXPECT_EQ(a.twr_skipped, sim.twr_skipped);
        EXPECT_GT(a.twr_applied, 0) << "a ranging flight";
        EXPECT_GT(a.tdoa_applied, 0);
      }
      for (const ReplayRow& x : r.rows) ASSERT_TRUE(x.identical) << "line " << x.line;
    }
  }
}

// Fields of one CSV line by column name (the flight log's own column list).
struct Csv {
  std::vector<std::string> lines;
  explicit Csv(const std::string& path) {
    std::ifstream f(path);
    for (std::string l; std::getline(f, l);) lines.push_back(l);
  }
  static size_t col(const std::string& name) {
    const auto& c = flight_log_columns();
    for (size_t i = 0; i < c.size(); ++i)
      if (c[i] == name) return i;
    ADD_FAILURE() << name;
    return 0;
  }
  std::string get(size_t line1, const std::string& name) const { return split_fields(lines[line1 - 1])[col(name)]; }
  void set(size_t line1, const std::string& name, const std::string& v) {
    auto f = split_fields(lines[line1 - 1]);
    f[col(name)] = v;
    std::string l;
    for (size_t i = 0; i < f.size(); ++i) l += (i ? "," : "") + f[i];
    lines[line1 - 1] = l;
  }
  void save(const std::string& path) const {
    std::ofstream f(path);
    for (const std::string& l : lines) f << l << "\n";
  }
  // The first data line (1-based) at or after `from` whose column `name` is not empty.
  size_t find(const std::string& name, size_t from = 3) const {
    for (size_t i = from; i <= lines.size(); ++i)
      if (!get(i, name).empty()) return i;
    ADD_FAILURE() << "no line with " << name;
    return from;
  }
};

TEST(Replay, AChangedInputShowsInTheComparison) {
  const std::string d = test::temp_dir("replay_changed");
  const auto s = test::scenario({"agents=4", "duration_s=10"});
  run_with_flight_log(*s, d + "/f.csv");
  Csv c(d + "/f.csv");
  const size_t l = c.find("twr");
  std::string twr = c.get(l, "twr");  // sender:range:...: lengthen the range by 10 cm
  const size_t a = twr.find(':'), b = twr.find(':', a + 1);
  twr = twr.substr(0, a + 1) + std::to_string(std::stod(twr.substr(a + 1, b - a - 1)) + 0.1) + twr.substr(b);
  c.set(l, "twr", twr);
  c.save(d + "/g.csv");
  const ReplayResult r = replay_flight_log(*s, d + "/g.csv");
  const int id = std::stoi(c.get(l, "id"));
  for (const ReplayAgent& x : r.agents) {
    if (x.id == id) {
      EXPECT_LT(x.identical_rows, x.rows);
      EXPECT_GT(x.max_abs_diff_pos_m, 0.0);
    } else {
      EXPECT_EQ(x.identical_rows, x.rows);  // the others' inputs are their own
    }
  }
}

// Each bad file: InputError naming file:line and the column.
TEST(Replay, BadFilesNameFileLineAndColumn) {
  const std::string d = test::temp_dir("replay_bad");
  const auto s = test::scenario({"agents=4", "duration_s=2"});
  run_with_flight_log(*s, d + "/f.csv");
  const Csv good(d + "/f.csv");
  ASSERT_GT(good.lines.size(), 20u);
  const size_t pred = good.find("pred_dt_s");
  struct Case {
    const char* what;
    std::function<void(Csv&)> edit;
    std::string line, key;
  };
  const size_t tl = good.find("tdoa_i"), wl = good.find("twr");
  const std::vector<Case> cases = {
      {"missing column", [](Csv& c) { c.lines[1].replace(c.lines[1].find("pred_dt_s"), 9, "pred_dt"); }, ":2", "'pred_dt_s'"},
      {"bad number", [&](Csv& c) { c.set(pred, "acc_x_mps2", "1.5x"); }, ":" + std::to_string(pred), "'acc_x_mps2'"},
      {"nan", [&](Csv& c) { c.set(pred, "acc_y_mps2", "nan"); }, ":" + std::to_string(pred), "'acc_y_mps2'"},
      {"unknown agent", [&](Csv& c) { c.set(pred, "id", "7"); }, ":" + std::to_string(pred), "'id'"},
      {"time backwards", [&](Csv& c) { c.set(pred + 4, "t_s", "0"); }, ":" + std::to_string(pred + 4), "'t_s'"},
      {"field count", [&](Csv& c) { c.lines[pred - 1] += ","; }, ":" + std::to_string(pred), "fields"},
      {"no initial state", [](Csv& c) { c.set(3, "init_x_m", ""); }, ":3", "'init_x_m'"},
      {"initial state later", [&](Csv& c) { c.set(pred, "init_x_m", "1"); }, ":" + std::to_string(pred), "'init_x_m'"},
      {"bad dt", [&](Csv& c) { c.set(pred, "pred_dt_s", "-0.004"); }, ":" + std::to_string(pred), "'pred_dt_s'"},
      {"half a tdoa pair", [&](Csv& c) { c.set(tl, "tdoa_j", ""); }, ":" + std::to_string(tl), "'tdoa_j'"},
      {"unknown anchor", [&](Csv& c) { c.set(tl, "tdoa_i", "99"); }, ":" + std::to_string(tl), "'tdoa_i'"},
      {"twr fields", [&](Csv& c) { c.set(wl, "twr", "1:2.0:3"); }, ":" + std::to_string(wl), "'twr'"},
      {"twr sender", [&](Csv& c) { c.set(wl, "twr", "9:2:0:0:0.1:0:0.1"); }, ":" + std::to_string(wl), "'twr'"},
  };
  for (const Case& k : cases) {
    Csv c = good;
    k.edit(c);
    c.save(d + "/bad.csv");
    try {
      replay_flight_log(*s, d + "/bad.csv");
      ADD_FAILURE() << k.what << ": accepted";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(d + "/bad.csv" + k.line), std::string::npos) << k.what << ": " << m;
      EXPECT_NE(m.find(k.key), std::string::npos) << k.what << ": " << m;
    }
  }
}

// The ground tool's own writer (scripts/crazyflie/log_flight.py write_csv, on rows a drone would send)
// makes a file with the simulator's column list that --replay reads: dead reckoning from the logged
// initial state, compared with the logged estimate.
TEST(Replay, AGroundToolLogHasTheSameColumnsAndReplays) {
  const std::string py = std::string(UWBSIM_SOURCE_DIR) + "/.venv-crazyflie/bin/python";
  if (std::ifstream(py).fail()) GTEST_SKIP() << "no ground-tool venv (make test's deps step makes it)";
  const std::string d = test::temp_dir("replay_ground");
  const std::string script = d + "/w.py";
  {
    std::ofstream f(script);
    f << "import sys\nsys.path.insert(0, '" << UWBSIM_SOURCE_DIR << "/scripts/crazyflie')\nimport log_flight\n"
      << "rows = []\nfor k in range(50):\n    for a in (0, 1):\n"
      << "        rows.append((a, 0.02 * k, {'stateEstimate.x': 1 + 0.01 * k, 'stateEstimate.y': -2.0,"
      << " 'stateEstimate.vx': 0.5, 'stateEstimate.vy': 0.0, 'kalman.varX': 0.01, 'kalman.varY': 0.01,"
      << " 'acc.x': 0.0, 'acc.y': 0.0}))\nlog_flight.write_csv(sys.argv[1], rows)\n";
  }
  ASSERT_EQ(std::system(("'" + py + "' '" + script + "' '" + d + "/drone.csv' >/dev/null 2>&1").c_str()), 0);
  const Csv c(d + "/drone.csv");
  ASSERT_GT(c.lines.size(), 2u);
  std::string header;
  for (const std::string& k : flight_log_columns()) header += (header.empty() ? "" : ",") + k;
  EXPECT_EQ(c.lines[1], header);
  const auto s = test::scenario({"agents=2"});
  const ReplayResult r = replay_flight_log(*s, d + "/drone.csv");
  ASSERT_EQ(r.agents.size(), 2u);
  for (const ReplayAgent& a : r.agents) {
    EXPECT_EQ(a.rows, 50);
    EXPECT_EQ(a.compared_rows, 50);
    EXPECT_EQ(a.predictions, 49);
    EXPECT_EQ(a.tdoa_applied + a.twr_applied, 0);
    EXPECT_NEAR(a.max_abs_diff_pos_m, 0.0, 1e-9);  // x = 1 + 0.5 t is what the filter predicts at 0 acc
    EXPECT_GT(a.max_abs_diff_cov_m2, 0.0);          // the drone's variances do not grow; the filter's do
  }
}

TEST(Replay, SchemesAndSensorsTheFormatCannotCarryAreRefused) {
  for (auto sets : {std::initializer_list<std::string>{"agents=4", "scheme=pairwise"},
                    std::initializer_list<std::string>{"agents=4", "scheme=central"},
                    std::initializer_list<std::string>{"agents=2", "flow=on"}}) {
    const auto s = test::scenario(sets);
    EXPECT_THROW(check_replayable(*s, "test"), InputError);
  }
}

TEST(Replay, CommandLine) {
  const std::string d = test::temp_dir("replay_cli");
  test::Proc p = test::run_binary("4 --set duration_s=5 --quiet --flight-log " + d + "/f.csv");
  ASSERT_EQ(p.status, 0) << p.out;
  p = test::run_binary("4 --set duration_s=5 --replay " + d + "/f.csv --log " + d + "/r.csv --summary " + d + "/r.json");
  ASSERT_EQ(p.status, 0) << p.out;
  EXPECT_NE(p.out.find("1250/1250"), std::string::npos) << p.out;  // 5 s at 250 Hz, every row identical
  const std::string js = test::slurp(d + "/r.json");
  EXPECT_NE(js.find("\"identical_rows\": 5000"), std::string::npos) << js;
  EXPECT_NE(js.find("\"max_abs_diff_pos_m\": 0,"), std::string::npos) << js;
  EXPECT_NE(test::slurp(d + "/r.csv").find("logged_est_x_m"), std::string::npos);
  // Bad input: exit 2, one message with file:line, nothing written.
  {
    Csv c(d + "/f.csv");
    c.set(7, "id", "12");
    c.save(d + "/bad.csv");
  }
  p = test::run_binary("4 --set duration_s=5 --replay " + d + "/bad.csv --log " + d + "/rb.csv");
  EXPECT_EQ(p.status, 2) << p.out;
  EXPECT_NE(p.out.find(d + "/bad.csv:7"), std::string::npos) << p.out;
  EXPECT_TRUE(test::slurp(d + "/rb.csv").empty());
  p = test::run_binary("4 --set duration_s=5 --set scheme=pairwise --flight-log " + d + "/p.csv");
  EXPECT_EQ(p.status, 2) << p.out;
  EXPECT_TRUE(test::slurp(d + "/p.csv").empty());
  p = test::run_binary("4 --replay " + d + "/missing.csv");
  EXPECT_EQ(p.status, 2) << p.out;
}

}  // namespace
}  // namespace uwbsim
