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

#include "../io/summary.h"
#include "uwbsim/error.h"
#include "uwbsim/observers.h"
#include "uwbsim/params.h"
#include "uwbsim/plugins.h"
#include "uwbsim/sim.h"

namespace uwbsim {
namespace {

const char* kUsage =
    "usage: swarmulator [N] [options]\n"
    "  N                     number of agents (sets the preference 'agents')\n"
    "  --conf FILE           preferences file (default conf/parameters.xml)\n"
    "  --set KEY=VALUE       override any preference (repeatable; see --list-params)\n"
    "  --seed S              run seed (same as --set seed=S)\n"
    "  --engine threads|serial\n"
    "  --summary FILE        write the run summary as JSON\n"
    "  --log FILE            write the CSV log (and FILE's .params.xml beside it)\n"
    "  --quiet               do not print the table\n"
    "  --no-window           ANIMATION=ON builds: run without opening the window\n"
    "  --screenshot FILE.png write a picture of the scene at sim time --at T (headless)\n"
    "  --at T                sim time of the screenshot in seconds\n"
    "  --lcm URL             publish telemetry on LCM (e.g. udpm://239.255.76.67:7667?ttl=0)\n"
    "  --lcm-hz HZ           agent-state rate; divides log_hz (default: every --log row)\n"
    "  --list-params         print every preference with its type, unit and meaning\n"
    "  --list-plugins        print the compiled-in agents, controllers and beacons\n"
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

}  // namespace

int cli_main(int argc, char** argv) {
  const std::string where = "command line";
  try {
    std::string conf = "conf/parameters.xml", summary, log;
    std::vector<std::string> sets;  // applied in command-line order after the file
    bool quiet = false;
    auto value = [&](int& i, const char* opt) -> std::string {
      if (i + 1 >= argc || (argv[i + 1][0] == '-' && argv[i + 1][1] == '-'))
        throw InputError(where, opt, "missing value", std::string("a value after ") + opt);
      return argv[++i];
    };
    bool have_n = false;
    ViewOptions view;
    view.window = animation_available();  // Swarmulator habit: ANIMATION=ON builds open the window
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
        std::fputs(kUsage, stdout);
        return 0;
      } else if (a == "--list-params") {
        list_params(stdout);
        return 0;
      } else if (a == "--list-plugins") {
        const PluginRegistry& r = plugins();
        for (const auto& [k, v] : r.vehicles) std::printf("agent       %s\n", k.c_str());
        for (const auto& [k, v] : r.controllers) std::printf("controller  %s\n", k.c_str());
        for (const auto& [k, v] : r.beacons) std::printf("beacon      %s: %s\n", k.c_str(), v.c_str());
        return 0;
      } else if (a == "--conf") {
        conf = value(i, "--conf");
      } else if (a == "--set") {
        sets.push_back(value(i, "--set"));
      } else if (a == "--seed") {
        sets.push_back("seed=" + value(i, "--seed"));
      } else if (a == "--engine") {
        sets.push_back("engine=" + value(i, "--engine"));
      } else if (a == "--summary") {
        summary = value(i, "--summary");
      } else if (a == "--log") {
        log = value(i, "--log");
      } else if (a == "--quiet") {
        quiet = true;
      } else if (a == "--no-window") {
        view.window = false;
      } else if (a == "--screenshot") {
        view.screenshot_path = value(i, "--screenshot");
      } else if (a == "--at") {
        view.screenshot_at_s = parse_nonnegative(value(i, "--at"), "--at");
      } else if (a == "--lcm") {
        view.lcm_url = value(i, "--lcm");
      } else if (a == "--lcm-hz") {
        view.lcm_hz = parse_nonnegative(value(i, "--lcm-hz"), "--lcm-hz");
      } else if (!a.empty() && a[0] != '-' && !have_n) {
        have_n = true;
        sets.push_back("agents=" + a);
      } else {
        throw InputError(where, a, "unknown option or extra argument", "see --help");
      }
    }
#ifdef UWBSIM_LOG_ON
    // LOG=ON builds log every run (Swarmulator habit); the name only needs to be new.
    if (log.empty()) {
      std::filesystem::create_directories("logs");
      const std::time_t now = std::time(nullptr);
      char stamp[32];
      std::strftime(stamp, sizeof stamp, "%Y%m%d_%H%M%S", std::localtime(&now));
      log = std::string("logs/log_") + stamp + ".csv";
    }
#endif
    Params p = load_params_file(conf);
    for (const std::string& s : sets) apply_override(p, s, where);
    finalize(p, conf + " (after command-line overrides)");
    if (!view.screenshot_path.empty()) view.window = false;  // a screenshot run is headless
    if (!view.screenshot_path.empty() && view.screenshot_at_s < 0)
      throw InputError(where, "--screenshot", "no time given", "--at T with --screenshot");
    std::vector<std::unique_ptr<Observer>> observers = make_observers(view, p);
    RunOptions opt;
    opt.log_path = log;
    for (auto& o : observers) opt.observers.push_back(o.get());
    RunResult r = run_scenario(p, opt);
    if (!summary.empty()) write_summary(r, summary);
    if (!quiet) print_table(r, stdout);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "swarmulator: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swarmulator: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace uwbsim
