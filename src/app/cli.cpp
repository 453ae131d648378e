#include "cli.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <exception>
#include <string>
#include <vector>

#include <unistd.h>

#include "../io/log_csv.h"
#include "../io/outputs.h"
#include "../io/paths.h"
#include "../io/summary.h"
#include "../replay/replay.h"
#include "uwbsim/error.h"
#include "log_observers.h"
#include "observers.h"
#include "real_flight_cli.h"
#include "uwbsim/params.h"
#include "uwbsim/plugins.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"
#include "uwbsim/trajectory.h"

namespace uwbsim {
namespace {

const char* kUsage =
    "usage: swarmulator [N] [options]\n"
    "  N                     number of agents (sets the preference 'agents')\n"
    "  --conf FILE           preferences file (default: conf/parameters.xml of the source tree the binary\n"
    "                        was built in; relative names inside a file are relative to its folder)\n"
    "  --set KEY=VALUE       override any preference (repeatable; see --list-params)\n"
    "  --seed S              run seed (same as --set seed=S)\n"
    "  --engine pool|threads|serial  (default pool; all give the same bits)\n"
    "  --threads K           workers of the pool engine (same as --set threads=K; 0 = cores)\n"
    "  --summary FILE        write the run summary as JSON\n"
    "  --log FILE            write the CSV log (and FILE's .params.xml beside it)\n"
    "  --flight-log FILE     write the flight-log CSV (ground-tool format + replay inputs, every EKF step)\n"
    "  --replay FILE         replay a flight-log CSV through the estimator and scheme of the preferences\n"
    "                        (no simulation; --log gets the replayed estimates, --summary the comparison)\n"
    "  --real-flight DIR     replay a recorded flight (shared/data/util-flights layout) through the agent's EKF,\n"
    "                        or with --set estimator=crazyflie the drone's own filter (no simulation;\n"
    "                        --summary gets rmse_m, nees, ..., --log the estimate per step)\n"
    "  --twin DIR            simulate that flight's digital twin (its truth path, anchors, obstacles, sensor\n"
    "                        schedule) with the preferences' errors; same summary keys (docs/real_flights.md)\n"
    "  --quiet               do not print the table\n"
    "  --no-window           ANIMATION=ON builds: run without opening the window\n"
    "  --exit-at-end         ANIMATION=ON builds: close the window when the run ends (default: wait for q;\n"
    "                        for xvfb-run or a display nobody watches; no effect without a window)\n"
    "  --screenshot FILE.png write a picture of the scene at sim time --at T (headless)\n"
    "  --at T                sim time of the screenshot in seconds\n"
    "  --lcm URL             publish telemetry on LCM (e.g. udpm://239.255.76.67:7667?ttl=0)\n"
    "  --lcm-hz HZ           agent-state rate; divides log_hz (default: every --log row)\n"
    "  --list-params         print every preference with its type, unit and meaning\n"
    "  --list-plugins        print the compiled-in agents, controllers, beacons and estimators\n"
    "  --help                this text\n";

void list_params(std::FILE* out) {
  std::fprintf(out, "| key | type | unit | range / choices | meaning |\n|---|---|---|---|---|\n");
  for (const ParamInfo& i : param_table()) {
    std::string range = i.choices;
    for (size_t pos = 0; (pos = range.find('|', pos)) != std::string::npos; pos += 2) range.replace(pos, 1, "\\|");
    if (i.has_range) {
      char b[96];
      std::snprintf(b, sizeof b, "%g .. %g", i.min, i.max);
      range = b;
    }
    std::fprintf(out, "| `%s` | %s | %s | %s | %s |\n", i.key.c_str(), i.type.c_str(), i.unit.c_str(), range.c_str(),
                 i.help.c_str());
  }
}


// A result that is not a number must never be written as one (JSON has no NaN).
bool finite_result(const RunResult& r) {
  if (!std::isfinite(r.rmse_m) || !std::isfinite(r.nees)) return false;
  for (const AgentResult& a : r.per_agent)
    if (!std::isfinite(a.rmse_m) || !std::isfinite(a.nees)) return false;
  for (const GroupResult& g : r.groups)
    if (!std::isfinite(g.rmse_m) || !std::isfinite(g.nees)) return false;
  return true;
}

// The default preferences file: the source tree's (found from the binary, so ./swarmulator runs
// from any folder), else conf/parameters.xml under the working directory.
std::string default_conf() {
  const std::string root = data_root();
  return root.empty() ? std::string("conf/parameters.xml") : root + "/conf/parameters.xml";
}

// A path-valued preference left at its built-in default (relative to the source tree, like the
// shipped files) points into the data root; set in a file or with --set it is already resolved.
void resolve_default_paths(Params& p) {
  const std::string root = data_root();
  if (root.empty()) return;
  for (const ParamInfo& i : param_table()) {
    if (i.type != "path" || p.origin.count(i.key)) continue;
    const std::string v = param_value_text(p, i.key);
    if (!v.empty() && v[0] != '/') apply_override(p, i.key + "=" + resolve_against(v, root), "built-in default");
  }
}

std::string set_at(const std::string& where) { return where == "command line" ? "given with --set" : "set at " + where; }

// A file-valued preference that will be read must exist; the message names where it was set
// (file:line of the preferences file, or the command line), because the file itself has no line.
void check_readable(const Params& p, const std::string& key, const std::string& path, const std::string& what,
                    const std::string& fallback_where) {
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
    return;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return;  // the loader's own message says so
  throw InputError(path, key, "cannot open the " + what + " (" + key + " " + set_at(p.where_of(key, fallback_where)) + ")",
                   "a readable file; a relative name in a preferences file is relative to that file's folder, "
                   "on the command line to the working directory");
}

// Every file a run reads, named by the option or preference that gives it: no output may be one of
// them (a simulated run and a replay read the same: the scenario compiles the trajectories in both).
std::vector<NamedPath> run_inputs(const std::string& conf, const Params& p) {
  std::vector<NamedPath> in{{"--conf", conf}, {"trajectory_file", p.trajectory_file}};
  for (int k = 0; k < p.agents; ++k) {
    const std::string t = agent_trajectory_path(p.trajectory_file, k);
    if (t != p.trajectory_file) in.push_back({"trajectory_file (agent " + std::to_string(k) + ")", t});
  }
  if (p.channel == "fitted") in.push_back({"channel_file", p.channel_file});
  return in;
}

// The file an LCM URL writes (`file://PATH[?options]`, the lcm-logger format): an output like the
// others; "" for the network and memory providers.
std::string lcm_file_target(const std::string& url) {
  const std::string scheme = "file://";
  if (url.compare(0, scheme.size(), scheme) != 0) return "";
  return url.substr(scheme.size(), url.find('?') == std::string::npos ? std::string::npos : url.find('?') - scheme.size());
}

// Checks every output before anything runs: each can be created, none is an input or another output.
void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  for (const NamedPath& o : outputs)
    if (o.first != "--lcm") check_output_path(o.second, o.first);  // LCM opens its own file and says why it cannot
  check_outputs_distinct(outputs, inputs);
}

// What the command line asks for (the parse stage: options only, nothing read or written yet).
struct CliRequest {
  enum class Action { kRun, kHelp, kListParams, kListPlugins } action = Action::kRun;
  std::string conf, summary, log;
  std::string flight_log, replay;  // --flight-log, --replay (src/replay/)
  RealFlightOptions real;          // --real-flight, --twin (src/realflight/, real_flight_cli.cpp)
  std::vector<std::string> sets;   // applied in command-line order after the file
  bool quiet = false;
  ViewOptions view;
};

CliRequest parse_cli(int argc, char** argv, const std::string& where) {
  CliRequest q;
  auto value = [&](int& i, const char* opt) -> std::string {
    if (i + 1 >= argc || (argv[i + 1][0] == '-' && argv[i + 1][1] == '-'))
      throw InputError(where, opt, "missing value", std::string("a value after ") + opt);
    return argv[++i];
  };
  bool have_n = false;
  q.view.window = animation_available();  // Swarmulator habit: ANIMATION=ON builds open the window
  auto parse_nonnegative = [&](const std::string& text, const char* opt) {
    char* end = nullptr;
    double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !(v >= 0) || !std::isfinite(v))
      throw InputError(where, opt, "'" + text + "' is not a non-negative number", "a number >= 0");
    return v;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      q.action = CliRequest::Action::kHelp;
      return q;
    } else if (a == "--list-params") {
      q.action = CliRequest::Action::kListParams;
      return q;
    } else if (a == "--list-plugins") {
      q.action = CliRequest::Action::kListPlugins;
      return q;
    } else if (a == "--conf") {
      q.conf = value(i, "--conf");
    } else if (a == "--set") {
      q.sets.push_back(value(i, "--set"));
    } else if (a == "--seed") {
      q.sets.push_back("seed=" + value(i, "--seed"));
    } else if (a == "--engine") {
      q.sets.push_back("engine=" + value(i, "--engine"));
    } else if (a == "--threads") {
      q.sets.push_back("threads=" + value(i, "--threads"));
    } else if (a == "--summary") {
      q.summary = value(i, "--summary");
    } else if (a == "--log") {
      q.log = value(i, "--log");
    } else if (a == "--flight-log") {
      q.flight_log = value(i, "--flight-log");
    } else if (a == "--replay") {
      q.replay = value(i, "--replay");
    } else if (a == "--real-flight" || a == "--twin") {
      if (!q.real.dir.empty()) throw InputError(where, a, "a second flight", "one of --real-flight DIR or --twin DIR");
      q.real.twin = a == "--twin";
      q.real.dir = value(i, a.c_str());
    } else if (a == "--quiet") {
      q.quiet = true;
    } else if (a == "--no-window") {
      q.view.window = false;
    } else if (a == "--exit-at-end") {
      q.view.exit_at_end = true;
    } else if (a == "--screenshot") {
      q.view.screenshot_path = value(i, "--screenshot");
    } else if (a == "--at") {
      q.view.screenshot_at_s = parse_nonnegative(value(i, "--at"), "--at");
    } else if (a == "--lcm") {
      q.view.lcm_url = value(i, "--lcm");
    } else if (a == "--lcm-hz") {
      q.view.lcm_hz = parse_nonnegative(value(i, "--lcm-hz"), "--lcm-hz");
    } else if (!a.empty() && a[0] != '-' && !have_n) {
      have_n = true;
      q.sets.push_back("agents=" + a);
    } else {
      throw InputError(where, a, "unknown option or extra argument", "an option listed by --help");
    }
  }
#ifdef UWBSIM_LOG_ON
  // LOG=ON builds log every run (Swarmulator habit) under a name no other run has.
  if (q.log.empty()) q.log = unique_log_name("logs", std::time(nullptr), static_cast<long>(::getpid()));
#endif
  if (q.conf.empty()) q.conf = default_conf();
  return q;
}

// The preferences: the file, the built-in defaults' paths, the command line's overrides; the files they name exist.
Params load_preferences(const CliRequest& q, const std::string& where) {
  Params prefs = load_params_file(q.conf);
  resolve_default_paths(prefs);
  for (const std::string& s : q.sets) apply_override(prefs, s, where);
  for (int k = 0; k < prefs.agents; ++k)  // the shared file is read when some agent has no file of its own
    if (agent_trajectory_path(prefs.trajectory_file, k) == prefs.trajectory_file) {
      check_readable(prefs, "trajectory_file", prefs.trajectory_file, "trajectory file", q.conf);
      break;
    }
  if (prefs.channel == "fitted") check_readable(prefs, "channel_file", prefs.channel_file, "channel file", q.conf);
  return prefs;
}

// --replay: the logged inputs read back through the estimator, no simulation. Its outputs go through
// one transaction: all or nothing, older files untouched on failure.
int run_replay(const CliRequest& q, const Scenario& s, const std::string& where) {
  if (!q.flight_log.empty()) throw InputError(where, "--flight-log", "given with --replay", "--flight-log for a simulated run only");
  check_replayable(s, where);
  std::vector<NamedPath> outs, ins = run_inputs(q.conf, s.prefs);
  ins.push_back({"--replay", q.replay});
  if (!q.summary.empty()) outs.push_back({"--summary", q.summary});
  if (!q.log.empty()) outs.push_back({"--log", q.log});
  check_outputs(outs, ins);
  const ReplayResult rr = replay_flight_log(s, q.replay);
  OutputTransaction files;
  if (!q.log.empty()) files.text(q.log, replay_csv(rr));
  if (!q.summary.empty()) files.text(q.summary, replay_summary_json(rr));
  files.commit();
  if (!q.quiet) std::fputs(replay_table(rr).c_str(), stdout);
  return 0;
}

// A simulated run: every output checked first, the observers (window, LCM, the logs) built, the run,
// then the summary and the logs committed together (one transaction).
int run_simulation(CliRequest q, const Scenario& s, const std::string& where) {
  if (!q.flight_log.empty()) check_replayable(s, where);
  if (!q.view.screenshot_path.empty()) q.view.window = false;  // a screenshot run is headless
  if (!q.view.screenshot_path.empty() && q.view.screenshot_at_s < 0)
    throw InputError(where, "--screenshot", "no time given", "--at T with --screenshot");
  // Every output is checked before the run (folder exists and is writable, not a directory,
  // not an input, not another output), so a run is never lost to a path found bad at its end.
  std::vector<NamedPath> outputs;
  if (!q.summary.empty()) outputs.push_back({"--summary", q.summary});
  if (!q.log.empty()) {
    outputs.push_back({"--log", q.log});
    outputs.push_back({"--log preferences copy", CsvLog::params_path(q.log)});
  }
  if (!q.flight_log.empty()) outputs.push_back({"--flight-log", q.flight_log});
  if (const std::string lcm = lcm_file_target(q.view.lcm_url); !lcm.empty()) outputs.push_back({"--lcm", lcm});
  check_outputs(outputs, run_inputs(q.conf, s.prefs));
  std::vector<std::unique_ptr<Observer>> observers = make_observers(q.view, s);
  // All or nothing: the log, its preferences, the flight log and the summary are written under
  // temporary names and committed together at the end; on any failure older files stay as they were.
  OutputTransaction files;
  RunOptions opt;
  for (auto& o : observers) opt.observers.push_back(o.get());
  const RunResult r = run_with_files(s, {q.log, q.flight_log}, files, opt);
  if (!finite_result(r))
    throw RunDiverged("the run diverged: a result is not a finite number (check the gains, e.g. att_kp, att_kd, pos_kp, pos_kd)");
  if (!q.summary.empty()) files.text(q.summary, summary_json(r));
  files.commit();
  if (!q.quiet) print_table(r, stdout);
  return 0;
}

void list_plugins() {
  const PluginRegistry& r = plugins();
  for (const auto& [k, v] : r.vehicles) std::printf("agent       %s\n", k.c_str());
  for (const auto& [k, v] : r.controllers) std::printf("controller  %s\n", k.c_str());
  for (const auto& [k, v] : r.schemes) std::printf("beacon      %s: %s\n", k.c_str(), v.what.c_str());
  for (const auto& [k, v] : r.estimators) std::printf("estimator   %s: %s\n", k.c_str(), v.what.c_str());
}

}  // namespace

int cli_main(int argc, char** argv) {
  const std::string where = "command line";
  try {
    const CliRequest q = parse_cli(argc, argv, where);
    switch (q.action) {
      case CliRequest::Action::kHelp: std::fputs(kUsage, stdout); return 0;
      case CliRequest::Action::kListParams: list_params(stdout); return 0;
      case CliRequest::Action::kListPlugins: list_plugins(); return 0;
      case CliRequest::Action::kRun: break;
    }
    const Params prefs = load_preferences(q, where);
    if (!q.real.dir.empty()) {  // a recorded flight or its twin: no simulation of the preferences' scenario
      if (!q.replay.empty() || !q.flight_log.empty())
        throw InputError(where, q.replay.empty() ? "--flight-log" : "--replay", "given with --real-flight/--twin", "one mode per run");
      RealFlightOptions real = q.real;
      real.conf = q.conf;
      real.summary = q.summary;
      real.log = q.log;
      real.quiet = q.quiet;
      return real_flight_main(prefs, real);
    }
    const std::shared_ptr<const Scenario> scenario =
        // A key set in the file or with --set is named by its own origin (file:line, command line); this
        // fallback only names the keys that kept their built-in default.
        compile_scenario(prefs, q.conf + " (the built-in default: not set in this file or with --set)");
    return q.replay.empty() ? run_simulation(q, *scenario, where) : run_replay(q, *scenario, where);
  } catch (const InputError& e) {
    std::fprintf(stderr, "swarmulator: %s\n", e.what());
    return kExitBadInput;
  } catch (const OutputError& e) {
    std::fprintf(stderr, "swarmulator: %s (nothing was written)\n", e.what());
    return kExitWriteError;
  } catch (const RunDiverged& e) {
    std::fprintf(stderr, "swarmulator: %s; no summary or log was written\n", e.what());
    return kExitDiverged;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swarmulator: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace uwbsim
