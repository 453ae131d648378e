// Preference registry: one table drives XML parsing, --set, validation, the
// saved copy beside each log and `--list-params` (the README reference). Reading and writing
// preferences files is io's (src/io/params_file.cpp): nothing here touches a file.
#include "uwbsim/params.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>

#include "obstacles_text.h"
#include "text.h"
#include "uwbsim/error.h"
#include "uwbsim/plugins.h"

#ifndef UWBSIM_DEFAULT_AGENT
#define UWBSIM_DEFAULT_AGENT "quadrotor"
#endif
#ifndef UWBSIM_DEFAULT_CONTROLLER
#define UWBSIM_DEFAULT_CONTROLLER "UWBSIM_controller"
#endif
#ifndef UWBSIM_DEFAULT_SCHEME
#define UWBSIM_DEFAULT_SCHEME "cicu"
#endif

namespace uwbsim {

BuildDefaults build_defaults() { return {UWBSIM_DEFAULT_AGENT, UWBSIM_DEFAULT_CONTROLLER, UWBSIM_DEFAULT_SCHEME}; }


namespace {

struct Entry {
  ParamInfo info;
  std::function<void(Params&, const std::string&, const std::string&)> set;  // (params, text, where)
  std::function<std::string(const Params&)> get;
};

std::string fmt_real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // Whole numbers as integers ("100", not "1e+02"); otherwise the shortest text that reads back the same.
  if (std::fabs(v) < 1e15 && v == std::floor(v)) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    char b2[64];
    std::snprintf(b2, sizeof b2, "%.*g", prec, v);
    if (std::strtod(b2, nullptr) == v) return b2;
  }
  return buf;
}

double parse_real(const std::string& key, const std::string& text, const std::string& where) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(s, &end);
  while (end && *end == ' ') ++end;
  // Decimal only: strtod also reads hex floats (0x1p3), "inf" and "nan", which no preferences file means.
  const bool decimal = text.find_first_not_of("0123456789+-.eE ") == std::string::npos;
  if (text.empty() || end == s || *end != '\0' || errno == ERANGE || !std::isfinite(v) || !decimal)
    throw InputError(where, key, "'" + text + "' is not a number", "a finite decimal number such as 8 or 1.5e-3");
  return v;
}

long long parse_int(const std::string& key, const std::string& text, const std::string& where) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  long long v = std::strtoll(s, &end, 10);
  while (end && *end == ' ') ++end;
  if (text.empty() || end == s || *end != '\0' || errno == ERANGE)
    throw InputError(where, key, "'" + text + "' is not an integer", "a whole number");
  return v;
}

void check_range(const ParamInfo& info, double v, const std::string& text, const std::string& where) {
  if (info.has_range && (v < info.min || v > info.max)) {
    throw InputError(where, info.key, "value " + text + " is out of range",
                     "a value in [" + fmt_real(info.min) + ", " + fmt_real(info.max) + "]");
  }
}

void set_value(Params& p, const std::string& key, const std::string& value, const std::string& where);
const Entry* find(const std::string& key);

std::vector<Entry> make_table() {
  std::vector<Entry> t;
  auto real = [&t](const char* key, double Params::*m, const char* unit, double lo, double hi, const char* help) {
    Entry e;
    e.info = {key, "real", unit, help, "", lo, hi, true};
    ParamInfo info = e.info;
    e.set = [m, info](Params& p, const std::string& s, const std::string& w) {
      double v = parse_real(info.key, s, w);
      check_range(info, v, s, w);
      p.*m = v;
    };
    e.get = [m](const Params& p) { return fmt_real(p.*m); };
    t.push_back(std::move(e));
  };
  auto integer = [&t](const char* key, int Params::*m, const char* unit, double lo, double hi, const char* help) {
    Entry e;
    e.info = {key, "int", unit, help, "", lo, hi, true};
    ParamInfo info = e.info;
    e.set = [m, info](Params& p, const std::string& s, const std::string& w) {
      long long v = parse_int(info.key, s, w);
      check_range(info, static_cast<double>(v), s, w);
      p.*m = static_cast<int>(v);
    };
    e.get = [m](const Params& p) { return std::to_string(p.*m); };
    t.push_back(std::move(e));
  };
  auto boolean = [&t](const char* key, bool Params::*m, const char* help) {
    Entry e;
    e.info = {key, "bool", "", help, "true|false", 0, 0, false};
    ParamInfo info = e.info;
    e.set = [m, info](Params& p, const std::string& s, const std::string& w) {
      if (s == "true" || s == "1" || s == "on") p.*m = true;
      else if (s == "false" || s == "0" || s == "off") p.*m = false;
      else throw InputError(w, info.key, "'" + s + "' is not a boolean", "true or false");
    };
    e.get = [m](const Params& p) { return std::string(p.*m ? "true" : "false"); };
    t.push_back(std::move(e));
  };
  // `refusal` says why a value outside `choices` is wrong ("not allowed", or "not compiled in" for plug-ins).
  auto choice = [&t](const char* key, std::string Params::*m, const std::string& choices, const char* help,
                     const char* refusal = "is not allowed") {
    Entry e;
    e.info = {key, "choice", "", help, choices, 0, 0, false};
    ParamInfo info = e.info;
    const std::string why = refusal;
    e.set = [m, info, why](Params& p, const std::string& s, const std::string& w) {
      std::stringstream ss(info.choices);
      std::string c;
      while (std::getline(ss, c, '|'))
        if (c == s) { p.*m = s; return; }
      throw InputError(w, info.key, "'" + s + "' " + why, "one of " + info.choices);
    };
    e.get = [m](const Params& p) { return p.*m; };
    t.push_back(std::move(e));
  };
  // A plug-in choice: the names come from the registry (what is compiled in), never from this file.
  auto plugin = [&choice](const char* key, std::string Params::*m, const char* kind, const char* help) {
    choice(key, m, "default|" + plugin_names(kind), help, "is not compiled in");
  };
  auto text = [&t](const char* key, std::string Params::*m, const char* help) {
    Entry e;
    e.info = {key, "text", "", help, "", 0, 0, false};
    e.set = [m](Params& p, const std::string& s, const std::string&) { p.*m = s; };
    e.get = [m](const Params& p) { return p.*m; };
    t.push_back(std::move(e));
  };
  // A file name. Relative: to the preferences file's folder when set in one (load_params_file),
  // to the working directory when set with --set (README "Paths").
  auto path = [&t](const char* key, std::string Params::*m, const char* help) {
    Entry e;
    e.info = {key, "path", "", help, "", 0, 0, false};
    e.set = [m](Params& p, const std::string& s, const std::string&) { p.*m = s; };
    e.get = [m](const Params& p) { return p.*m; };
    t.push_back(std::move(e));
  };

  // Preset first (issue 20): a file that sets it has its own later values win, and the saved copy reloads the same.
  {
    Entry e;
    e.info = {"errors", "choice", "",
              "errors that persist (docs/errors.md): measured applies the preset conf/errors/measured.xml (fitted values, "
              "and what the filter is told) at this point, its TDOA terms from the TDoA3 flight; measured_tdoa2 the same "
              "with the TDOA terms of the TDoA2 flight (conf/errors/measured_tdoa2.xml); off, the default, is the thesis's "
              "Gaussian world",
              "off|measured|measured_tdoa2", 0, 0, false};
    e.set = [](Params& p, const std::string& s, const std::string& w) {
      if (s != "off" && s != "measured" && s != "measured_tdoa2")
        throw InputError(w, "errors", "'" + s + "' is not allowed", "one of off|measured|measured_tdoa2");
      if (s != "off") apply_errors_preset(p, s, w);
      p.errors = s;
    };
    e.get = [](const Params& p) { return p.errors; };
    t.push_back(std::move(e));
  }
  // Scenario
  integer("agents", &Params::agents, "", 1, 100000, "number of agents n (the positional N of ./swarmulator N sets it)");
  real("duration_s", &Params::duration_s, "s", 0.001, 1e6, "simulated time of one run");
  {
    Entry e;
    e.info = {"seed", "uint", "", "run seed; every random stream is seeded from (seed, entity, purpose)", "", 0, 0, false};
    e.set = [](Params& p, const std::string& s, const std::string& w) {
      if (s.empty() || s[0] == '-') throw InputError(w, "seed", "'" + s + "' is not a seed", "a non-negative integer");
      char* end = nullptr;
      errno = 0;
      unsigned long long v = std::strtoull(s.c_str(), &end, 10);
      if (*end != '\0' || errno == ERANGE) throw InputError(w, "seed", "'" + s + "' is not a seed", "a non-negative integer");
      p.seed = v;
    };
    e.get = [](const Params& p) { return std::to_string(p.seed); };
    t.push_back(std::move(e));
  }
  plugin("scheme", &Params::scheme, "beacons",
         "inter-agent ranging scheme (SPEC 5), a folder under src/beacons/; default = the BEACON build flag");
  choice("estimator", &Params::estimator, plugin_names("estimators"),
         "the agents' estimator, a folder under src/estimators/ (uwbsim: the project's EKF, SPEC 4)", "is not compiled in");
  choice("coverage", &Params::coverage, "full|limited", "full: anchors heard everywhere; limited: the no-coverage zone is active");
  real("ranging_hz", &Params::ranging_hz, "Hz", 0, 100, "inter-agent TWR rate f per agent, round-robin over peers; 0 = off");
  choice("engine", &Params::engine, "pool|threads|serial",
         "pool: K workers share each epoch (K = threads); threads: one thread per agent; serial: one thread; same bits");
  integer("threads", &Params::threads, "", 0, 4096, "workers of the pool engine (--threads K); 0 = the machine's cores");
  real("real_time_factor", &Params::real_time_factor, "", 0, 1000, "sim seconds per wall second to pace at; 0 = as fast as possible");
  plugin("agent", &Params::agent, "agents", "vehicle plug-in, a folder under src/agents/; default = the AGENT build flag");
  plugin("controller", &Params::controller, "controllers",
         "controller plug-in, a folder under src/controllers/; default = the CONTROLLER build flag");
  path("trajectory_file", &Params::trajectory_file,
       "shared default trajectory (t x y per line); agent k uses <stem><k><ext> beside it when that file exists; "
       "relative: to the preferences file's folder (--set: to the working directory)");
  boolean("stagger_agents", &Params::stagger_agents, "agent k starts k*T/n into a closed trajectory of period T");
  text("groups", &Params::groups,
       "named groups of agents reported apart in the summary, e.g. 'relays:0,1,2; worker:3' (empty = none)");
  // Rates
  integer("sim_hz", &Params::sim_hz, "Hz", 100, 100000, "simulation tick rate (dynamics and attitude loop)");
  integer("control_hz", &Params::control_hz, "Hz", 1, 100000, "position loop and trajectory sampling rate; divides sim_hz");
  integer("ekf_hz", &Params::ekf_hz, "Hz", 1, 100000, "EKF prediction rate and metric sampling rate; divides sim_hz");
  integer("tdoa_update_hz", &Params::tdoa_update_hz, "Hz", 1, 100000, "maximum rate of TDOA updates in the EKF; divides sim_hz");
  integer("log_hz", &Params::log_hz, "Hz", 1, 100000, "rate of rows in the CSV log; divides ekf_hz");
  // Anchors
  {
    Entry e;
    e.info = {"anchors", "points", "m", "static anchor positions 'x,y; x,y; ...'", "", 0, 0, false};
    e.set = [](Params& p, const std::string& s, const std::string& w) {
      std::vector<Point2> pts;
      std::stringstream ss(s);
      std::string item;
      while (std::getline(ss, item, ';')) {
        item = trim(item);
        if (item.empty()) continue;
        size_t c = item.find(',');
        if (c == std::string::npos)
          throw InputError(w, "anchors", "'" + item + "' is not a point", "'x,y' pairs separated by ';'");
        Point2 pt;
        pt.x_m = parse_real("anchors", trim(item.substr(0, c)), w);
        pt.y_m = parse_real("anchors", trim(item.substr(c + 1)), w);
        pts.push_back(pt);
      }
      if (pts.size() < 2 || pts.size() > 100000)
        throw InputError(w, "anchors", std::to_string(pts.size()) + " anchors given", "between 2 and 100000 anchors");
      p.anchors = pts;
    };
    e.get = [](const Params& p) {
      std::string s;
      for (size_t i = 0; i < p.anchors.size(); ++i) {
        if (i) s += "; ";
        s += fmt_real(p.anchors[i].x_m) + "," + fmt_real(p.anchors[i].y_m);
      }
      return s;
    };
    t.push_back(std::move(e));
  }
  integer("anchor_rate_hz", &Params::anchor_rate_hz, "Hz", 1, 1000, "packets per second of each static anchor (TDMA, randomised slot order per frame)");
  real("anchor_range_m", &Params::anchor_range_m, "m", 0, 1e6, "static anchor range limit; 0 = unlimited");
  real("zone_center_x_m", &Params::zone_center_x_m, "m", -1e6, 1e6, "centre x of the no-coverage zone");
  real("zone_center_y_m", &Params::zone_center_y_m, "m", -1e6, 1e6, "centre y of the no-coverage zone");
  real("zone_size_x_m", &Params::zone_size_x_m, "m", 0, 1e6, "extent along x of the no-coverage zone");
  real("zone_size_y_m", &Params::zone_size_y_m, "m", 0, 1e6, "extent along y of the no-coverage zone");
  text("disabled_anchors", &Params::disabled_anchors, "comma-separated indices of static anchors that never transmit (empty = none)");
  // Sensors
  real("sigma_tdoa_m", &Params::sigma_tdoa_m, "m", 0, 100, "TDOA range-difference noise of the generator");
  real("sigma_twr_m", &Params::sigma_twr_m, "m", 0, 100, "TWR range noise of the generator");
  real("accel_noise_sigma_mps2", &Params::accel_noise_sigma_mps2, "m/s^2", 0, 100, "accelerometer white noise per axis per sample");
  real("accel_bias_sigma_mps2", &Params::accel_bias_sigma_mps2, "m/s^2", 0, 100, "per-agent constant bias per axis drawn from N(0, s^2)");
  real("accel_bias_walk_mps2_sqrt_s", &Params::accel_bias_walk_mps2_sqrt_s, "m/s^2/sqrt(s)", 0, 100, "bias random-walk density; 0 = constant bias");
  // Flowdeck v2 (issue 15, docs/flown_tests.md)
  choice("flow", &Params::flow, "off|on", "Flowdeck v2 on every agent: PMW3901 optical flow and VL53L1x height into the EKF");
  real("flow_height_m", &Params::flow_height_m, "m", 0.01, 10,
       "held flight height seen by the flow and ToF sensors (flow needs >= 0.08, ToF <= 4; frames beyond are dropped and counted)");
  integer("flow_hz", &Params::flow_hz, "Hz", 1, 1000, "PMW3901 frame rate (upstream: 100); divides sim_hz");
  integer("tof_hz", &Params::tof_hz, "Hz", 1, 1000, "VL53L1x reading rate (upstream: 10); divides sim_hz");
  real("flow_sigma_counts", &Params::flow_sigma_counts, "counts", 0, 100,
       "white noise on each axis' motion counts per frame, before rounding (upstream's default: 2)");
  real("ekf_flow_sigma_counts", &Params::ekf_flow_sigma_counts, "counts", 1e-3, 100,
       "flow count noise the EKF assumes (rounding's 1/12 count^2 is added)");
  // Inter-agent ranging
  real("twr_latency_ms", &Params::twr_latency_ms, "ms", 1, 1000,
       "delay from a TWR exchange to its EKF update; a whole number of ticks (also the engines' epoch)");
  real("twr_range_m", &Params::twr_range_m, "m", 0, 1e6, "inter-agent ranging range limit; 0 = unlimited");
  real("radio_budget_pps", &Params::radio_budget_pps, "packets/s", 1, 1e6, "shared UWB packet budget; each dynamic anchor sends at most budget/(agents that hear it) replies per second");
  choice("ranging_protocol", &Params::ranging_protocol, "tdma|broadcast",
         "tdma: request/reply exchanges at ranging_hz (radio_budget_pps); broadcast: swarm ranging, one frame per agent per "
         "bcast_period_ms on the air-time radio, ranges from consecutive frames (firmware/src/ranging/, docs/ranging.md)");
  integer("bcast_period_ms", &Params::bcast_period_ms, "ms", 0, 1000,
          "broadcast: period of each agent's frame; 0 = the channel-load rule of the swarm size (uwb_sr_period_ms: "
          "N x max(6 air times, the drone's guard), docs/ranging.md); else 5 .. 1000");
  choice("bcast_backoff", &Params::bcast_backoff, "adaptive|random",
         "broadcast: adaptive: strictly periodic, a frame moves into the largest free gap when a neighbour's predicted frame "
         "would overlap it or its frames go unquoted (uwb_sr_next_tx); random: every period plus a uniform back-off in "
         "[0, bcast_jitter_ms)");
  real("bcast_jitter_ms", &Params::bcast_jitter_ms, "ms", 0, 1000,
       "broadcast: random back-off, uniform in [0, this), added to every period (0: strictly periodic); below bcast_period_ms");
  real("bcast_fuse_hz", &Params::bcast_fuse_hz, "Hz", 0, 10000,
       "broadcast: at most this many ranges per second into each agent's filter (a token bucket, round the neighbours: "
       "uwb_sr_fuse; the others are counted in ranges_unfused); 0 = every range, the setting for scheme ci (docs/ranging.md)");
  choice("bcast_align", &Params::bcast_align, "on|off",
         "broadcast: on: each range is fused against the estimates of its own instant (the receiver's frame's TX: the "
         "sender's interpolated between its two frames, the receiver's own then, uwb_sr_anchor_now); off: against the "
         "latest frame's estimate and the filter's state now, half a period and more later (docs/ranging.md, "
         "\"The range's instant\")");
  integer("airtime_preamble_symbols", &Params::airtime_preamble_symbols, "symbols", 64, 4096,
          "air-time radio: DW1000 preamble length (64, 128, 256, 512, 1024, 1536, 2048 or 4096)");
  integer("airtime_data_kbps", &Params::airtime_data_kbps, "kbps", 110, 6800, "air-time radio: DW1000 data rate (110, 850 or 6800)");
  // Vehicle
  real("mass_kg", &Params::mass_kg, "kg", 1e-4, 100, "vehicle mass (Crazyflie 2.1 bare: 0.027)");
  real("arm_length_m", &Params::arm_length_m, "m", 1e-4, 10, "arm length l");
  real("inertia_xx_kgm2", &Params::inertia_xx_kgm2, "kg m^2", 1e-9, 10, "moment of inertia Ix");
  real("inertia_yy_kgm2", &Params::inertia_yy_kgm2, "kg m^2", 1e-9, 10, "moment of inertia Iy");
  real("inertia_zz_kgm2", &Params::inertia_zz_kgm2, "kg m^2", 1e-9, 10, "moment of inertia Iz");
  real("gravity_mps2", &Params::gravity_mps2, "m/s^2", 0.1, 100, "gravitational acceleration g");
  real("torque_noise_sigma", &Params::torque_noise_sigma, "N", 0, 10, "zero-mean Gaussian noise on each torque input U2, U3 (roll, pitch) per tick; yaw is held");
  // Controller
  real("pos_kp", &Params::pos_kp, "1/s^2", 0, 1e4, "position loop proportional gain");
  real("pos_kd", &Params::pos_kd, "1/s", 0, 1e4, "position loop derivative (velocity) gain");
  real("pos_ki", &Params::pos_ki, "1/s^3", 0, 1e4, "position loop integral gain");
  real("max_tilt_deg", &Params::max_tilt_deg, "deg", 1, 60, "tilt limit of the desired roll and pitch");
  real("att_kp", &Params::att_kp, "1/s^2", 0, 1e7, "attitude loop proportional gain (angular acceleration per rad); "
       "never stable at or above 2*att_kd*sim_hz (80000 as shipped; README \"Gain limits\")");
  real("att_kd", &Params::att_kd, "1/s", 0, 1e5,
       "attitude loop derivative gain; never stable at or above 2*sim_hz (2000 as shipped; README \"Gain limits\")");
  real("att_ki", &Params::att_ki, "1/s^3", 0, 1e7,
       "attitude loop integral gain; with the shipped att_kp, att_kd unstable above about 1.2e4 (README \"Gain limits\")");
  // Estimator
  real("ekf_sigma_tdoa_m", &Params::ekf_sigma_tdoa_m, "m", 1e-6, 100, "TDOA noise the EKF assumes");
  real("ekf_sigma_twr_m", &Params::ekf_sigma_twr_m, "m", 1e-6, 100, "TWR noise the EKF and the schemes assume");
  real("ekf_accel_noise_sigma_mps2", &Params::ekf_accel_noise_sigma_mps2, "m/s^2", 0, 100, "accelerometer white noise the EKF assumes (per 1/sim_hz sample)");
  real("ekf_accel_bias_sigma_mps2", &Params::ekf_accel_bias_sigma_mps2, "m/s^2", 0, 100, "initial standard deviation of the bias states");
  real("ekf_bias_walk_mps2_sqrt_s", &Params::ekf_bias_walk_mps2_sqrt_s, "m/s^2/sqrt(s)", 0, 100, "bias random-walk density the EKF assumes");
  real("ekf_accel_model_mps2", &Params::ekf_accel_model_mps2, "m/s^2", 0, 100, "extra white acceleration noise for model errors (sampling of a moving vehicle)");
  real("ekf_init_sigma_pos_m", &Params::ekf_init_sigma_pos_m, "m", 1e-6, 100, "initial position error: drawn from and assumed as N(0, s^2)");
  real("ekf_init_sigma_vel_mps", &Params::ekf_init_sigma_vel_mps, "m/s", 1e-6, 100, "initial velocity error: drawn from and assumed as N(0, s^2)");
  integer("ekf_tdoa_iterations", &Params::ekf_tdoa_iterations, "", 1, 50, "TDOA update relinearised this many times about the updated estimate (iterated EKF, Bell & Cathey 1993); 1 = the plain EKF");
  real("ekf_link_bias_sigma_m", &Params::ekf_link_bias_sigma_m, "m", 0, 100,
       "the agent's EKF is told each agent-anchor link carries a persistent TDOA bias of this spread (a consider state per anchor, docs/errors.md); 0 = not told");
  real("ekf_link_bias_corr_m", &Params::ekf_link_bias_corr_m, "m", 1e-3, 1e3,
       "the told link bias decorrelates exponentially over this distance travelled (the estimated speed)");
  real("ekf_anchor_offset_sigma_m", &Params::ekf_anchor_offset_sigma_m, "m", 0, 100,
       "the agent's EKF is told each anchor carries a constant TDOA offset of this spread (a consider state per anchor); 0 = not told");
  real("ekf_tdoa_recover_sigma", &Params::ekf_tdoa_recover_sigma, "sigma", 0, 1e3,
       "a TDOA innovation beyond this many sigmas of its predicted S is rejected, and after ekf_tdoa_recover_after such in a row the agent's EKF is taken to be lost: its position covariance widens until the innovation sits there, then the update is made (docs/errors.md); robust=off only; 0 = never");
  integer("ekf_tdoa_recover_after", &Params::ekf_tdoa_recover_after, "", 0, 1000000,
          "TDOAs beyond ekf_tdoa_recover_sigma rejected in a row before the widening (an accepted TDOA shortens the run by one); 0 = widen at once");
  real("gate_sigma", &Params::gate_sigma, "sigma", 0, 1e3, "reject an update whose innovation exceeds this many sigmas; 0 = no gating");
  choice("oracle", &Params::oracle, "off|on",
         "on: the centralised EKF (oracle) and the PCRB run beside the scheme on the same measurements, never steering");
  integer("joint_iterations", &Params::joint_iterations, "", 1, 100,
          "linearisations per TDOA/TWR update of the joint filter (scheme=central and the oracle): 1 = the EKF, more = the iterated EKF");
  choice("joint_second_order", &Params::joint_second_order, "off|on",
         "on: the joint filter's TDOA/TWR updates carry the models' curvature (Gaussian second-order filter); needs joint_iterations=1");
  choice("reference", &Params::reference, "off|smoother",
         "smoother: the batch MAP estimate of every trajectory from all the run's measurements beside the scheme (docs/results.md)");
  integer("smoother_nees_hz", &Params::smoother_nees_hz, "Hz", 1, 100000,
          "rate of the smoother's NEES samples (its RMSE uses every EKF tick); divides ekf_hz");
  integer("smoother_iterations", &Params::smoother_iterations, "", 1, 1000, "most Gauss-Newton passes of the smoother");
  // UWB channel (SPEC 3.6, docs/channel.md)
  choice("channel", &Params::channel, "off|fitted",
         "off: the Gaussian noise of sigma_tdoa_m/sigma_twr_m; fitted: the UWB channel of channel_file (obstacles, NLOS, loss, drift)");
  path("channel_file", &Params::channel_file, "error laws fitted by scripts/channel/fit_channel.py; read when channel=fitted; "
       "relative: to the preferences file's folder (--set: to the working directory)");
  {
    Entry e;
    e.info = {"obstacles", "polygons", "m",
              "closed polygons with a material of channel_file: <obstacle material=\"m\">x,y; ...</obstacle> children, "
              "or the text form of docs/channel.md; optional z_bottom=\"m\" z_top=\"m\" (text: '... @ z_bottom,z_top') "
              "make one a vertical prism that blocks a link only at those heights (default unbounded: the 2-D test)",
              "", 0, 0, false};
    e.set = [](Params& p, const std::string& s, const std::string& w) { p.obstacles = channel::parse_obstacles_text(s, w); };
    e.get = [](const Params& p) { return channel::obstacles_text(p.obstacles); };
    t.push_back(std::move(e));
  }
  real("channel_loss_los", &Params::channel_loss_los, "", 0, 1, "packet loss probability of a LOS link (channel=fitted)");
  real("channel_loss_nlos", &Params::channel_loss_nlos, "", 0, 1, "packet loss probability of a NLOS link (channel=fitted)");
  real("channel_loss_per_m", &Params::channel_loss_per_m, "1/m", 0, 1, "loss probability added per metre of link length (channel=fitted)");
  real("clock_drift_ppm", &Params::clock_drift_ppm, "ppm", 0, 1000,
       "standard deviation of each agent's radio clock drift, drawn once per agent (channel=fitted)");
  choice("robust", &Params::robust, "off|gate|huber|cauchy|nlos_map|nlos",
         "robust TDOA/TWR updates (docs/channel.md): gate rejects beyond robust_gate_sigma, huber/cauchy also down-weight; replaces gate_sigma; "
         "nlos_map (knows the obstacles) and nlos (map-free) add the fitted NLOS excess to the Cauchy update, need channel=fitted");
  real("robust_gate_sigma", &Params::robust_gate_sigma, "sigma", 1, 1e3, "robust updates reject an innovation beyond this many sigma of S");
  real("robust_k", &Params::robust_k, "sigma", 0, 100, "Huber k or Cauchy c; 0 = 1.345 (huber) or 2.3849 (cauchy)");
  integer("robust_recovery_after", &Params::robust_recovery_after, "", 0, 1000000,
          "after this many consecutive rejections of an agent's TDOA (or TWR) the next one is applied at the gate; 0 = never");
  text("robust_nlos_material", &Params::robust_nlos_material,
       "robust=nlos: the material of channel_file whose fitted NLOS law (anchor-tag) the filter assumes any link may carry");
  real("robust_nlos_updates", &Params::robust_nlos_updates, "", 0, 1e4,
       "robust=nlos: consecutive updates that share one NLOS bias; R grows by this many times the law's E[x^2]");
  // Errors that persist (issue 20, docs/errors.md): each off at 0; errors=measured sets the fitted values
  real("err_anchor_survey_sigma_m", &Params::err_anchor_survey_sigma_m, "m", 0, 100,
       "each anchor's survey error per axis, drawn once per run: the radios are there, the filter knows the preferences' position");
  real("err_tdoa_anchor_offset_sigma_m", &Params::err_tdoa_anchor_offset_sigma_m, "m", 0, 100,
       "each anchor's TDOA clock/synchronisation offset, drawn once per run: d_ij carries o_j - o_i");
  path("err_tdoa_calibration_file", &Params::err_tdoa_calibration_file,
       "a constellation's TDOA calibration (kind,a,b,offset_m rows written by scripts/channel/fit_persistent.py): each anchor's offset as measured instead of drawn from err_tdoa_anchor_offset_sigma_m, and optional per ordered pair constants added to d_ab; a, b index the anchors preference (a flight: anchors.csv's rows); empty = off; relative: to the preferences file's folder (--set: to the working directory)");
  real("err_link_bias_sigma_m", &Params::err_link_bias_sigma_m, "m", 0, 100,
       "per agent-anchor link a bias field of the tag position (stationary, drawn once per run) with this spread");
  real("err_link_bias_corr_m", &Params::err_link_bias_corr_m, "m", 0.001, 1e6,
       "correlation length L of the link bias field: correlation exp(-(h/L)^2) at distance h");
  real("err_tdoa_sep_bias_m", &Params::err_tdoa_sep_bias_m, "m", -10, 10,
       "LOS geometry: a TDOA pair's bias is c0 + c1 sep (this is c0), sep = the two anchors' distance clamped to [err_tdoa_sep_min_m, "
       "err_tdoa_sep_max_m]; added to d_ij for i < j, subtracted for i > j (the dataset's tdoa21 = -tdoa12)");
  real("err_tdoa_sep_bias_per_m", &Params::err_tdoa_sep_bias_per_m, "", -1, 1, "c1 of the LOS TDOA pair bias c0 + c1 sep");
  real("err_tdoa_sep_min_m", &Params::err_tdoa_sep_min_m, "m", 0, 1e6, "anchor separations below this use its bias (no extrapolation)");
  real("err_tdoa_sep_max_m", &Params::err_tdoa_sep_max_m, "m", 0, 1e6, "anchor separations above this use its bias (no extrapolation)");
  real("err_twr_delay_mean_m", &Params::err_twr_delay_mean_m, "m", -100, 100,
       "uncalibrated antenna delays: mean bias of a TWR range (negative = short), half from each radio");
  real("err_twr_delay_sigma_m", &Params::err_twr_delay_sigma_m, "m", 0, 100,
       "uncalibrated antenna delays: spread of each radio's share between radios");
  boolean("err_twr_calibrated", &Params::err_twr_calibrated,
          "the antenna delays are calibrated: each radio keeps only err_twr_delay_residual_m of its delay");
  real("err_twr_delay_residual_m", &Params::err_twr_delay_residual_m, "m", 0, 100,
       "calibrated antenna delays: spread of each radio's residual range bias");
  real("err_twr_core_mean_m", &Params::err_twr_core_mean_m, "m", -10, 10,
       "LOS TWR error law: mean of its Gaussian core (sd sigma_twr_m)");
  real("err_twr_tail_fraction", &Params::err_twr_tail_fraction, "", 0, 1,
       "LOS TWR error law: share of ranges with a late first path, whose excess is exponential (0 = the Gaussian of sigma_twr_m)");
  real("err_twr_tail_mean_m", &Params::err_twr_tail_mean_m, "m", 0, 100, "LOS TWR error law: mean excess of a late first path");
  real("err_attitude_sigma_deg", &Params::err_attitude_sigma_deg, "deg", 0, 45,
       "attitude estimate error per axis (stationary Gauss-Markov): g tan(e) joins the horizontal acceleration");
  real("err_attitude_tau_s", &Params::err_attitude_tau_s, "s", 0.001, 1e6, "correlation time of the attitude error");
  real("err_flow_scale_sigma", &Params::err_flow_scale_sigma, "", 0, 1, "spread of each flow deck's scale error (fraction), once per run");
  real("err_flow_scale_mean", &Params::err_flow_scale_mean, "", -0.9, 1, "mean scale error of the flow decks (fraction)");
  real("err_flow_gyro_bias_radps", &Params::err_flow_gyro_bias_radps, "rad/s", 0, 10,
       "gyro bias left in the flow's rotation compensation, per agent and axis N(0, s^2)");
  real("err_flow_gyro_scale", &Params::err_flow_gyro_scale, "", -10, 10,
       "error of the flow's rotation compensation factor (fraction of the body rotation left in the counts)");
  real("err_tof_bias_m", &Params::err_tof_bias_m, "m", -10, 10, "the VL53L1x reads this much above the true height");
  // Real flights (issue 19, docs/real_flights.md)
  real("real_height_m", &Params::real_height_m, "m", 0, 10,
       "--real-flight/--twin: the tag height the 2.5-D TDOA model assumes; 0 = from the flight's ToF, > 0 = the "
       "flight's commanded height (reached on the climb by the IMU's vertical integration)");
  real("real_takeoff_m", &Params::real_takeoff_m, "m", 0.01, 5,
       "--real-flight/--twin: the filter starts when the height source first exceeds this (TDoA on the ground is garbage)");
  real("real_rest_s", &Params::real_rest_s, "s", 0.05, 60,
       "--real-flight/--twin: the drone rests this long at the log's start (gyro bias and gravity are taken there)");
  real("real_flow_counts_per_rad", &Params::real_flow_counts_per_rad, "counts/rad", 1, 10000,
       "--real-flight/--twin with flow=on: PMW3901 counts per radian of flow the real-flight flow model uses");
  choice("real_cf_build", &Params::real_cf_build, "quadrotor|general_purpose",
         "--real-flight with estimator=crazyflie: upstream's filter as built for a quadrotor (in the air quadIsFlying: "
         "thrust along body z only) or with CONFIG_ESTIMATOR_KALMAN_GENERAL_PURPOSE (a tracker: the whole "
         "accelerometer, attitude reversion, procNoiseAcc_z 0.5)");
  // Adversary and peer defences (issue 24, src/adversary/, docs/security.md)
  choice("adversary", &Params::adversary, "off|liar|replay|forge|range_offset|jam",
         "attack on the inter-agent exchange (docs/security.md): liar: false position/covariance; replay: old frames resent; "
         "forge: frames without the key; range_offset: ranges lengthened/shortened; jam: exchanges dropped");
  text("adversary_agents", &Params::adversary_agents,
       "comma-separated agent ids: the liars (liar), the agents whose links are attacked (range_offset, jam), or whose frames are "
       "replayed/forged (replay, forge); at least one, not all");
  real("adversary_offset_m", &Params::adversary_offset_m, "m", -1e4, 1e4,
       "liar/forge: false position offset along adversary_angle_deg; range_offset: added to every attacked range");
  real("adversary_var_m2", &Params::adversary_var_m2, "m^2", 0, 1e4,
       "liar/forge: claimed position variance per axis (no correlation); 0 = the liar's true covariance (forge: 1e-4)");
  real("adversary_angle_deg", &Params::adversary_angle_deg, "deg", -360, 360, "direction of the false position offset (0 = +x)");
  real("adversary_drift_mps", &Params::adversary_drift_mps, "m/s", -100, 100,
       "liar: the false offset grows by this per second after adversary_start_s (a drifting liar)");
  real("adversary_start_s", &Params::adversary_start_s, "s", 0, 1e6, "simulated time the attack starts; before the end of the run");
  real("adversary_jam_loss", &Params::adversary_jam_loss, "", 0, 1, "jam: probability that an exchange with an attacked agent is lost");
  real("adversary_rate_hz", &Params::adversary_rate_hz, "Hz", 0, 1000, "replay/forge: injected frames per second per victim");
  real("adversary_delay_s", &Params::adversary_delay_s, "s", 0, 1e4, "replay: age of the frames resent");
  choice("peer_auth", &Params::peer_auth, "on|off",
         "on: every v1 peer frame carries a frame counter and a SipHash-2-4 tag under the swarm key (firmware/include/uwb_auth.h); "
         "forged and replayed frames are dropped and counted; off: the CRC only (the drone before issue 24)");
  choice("peer_check", &Params::peer_check, "off|on",
         "on: per-peer windowed innovation test; a peer whose ranges fail is excluded (not fused, still tested) and readmitted when they pass");
  integer("peer_check_window", &Params::peer_check_window, "", 1, 1000, "peer_check: ranges of one peer in the test window");
  choice("peer_check_rule", &Params::peer_check_rule, "fixed|chi2",
         "peer_check: fixed excludes a peer when its window's NIS sum exceeds peer_check_window times peer_check_nis; chi2 tests "
         "a window of k ranges against the chi-square(k) quantile of the false-alarm probability peer_check_false_per_h allows, "
         "on NIS divided by the agent's over-confidence (the mean NIS in its other peers' windows, at least 1): derived, but it "
         "excludes honest peers here (docs/security.md)");
  real("peer_check_false_per_h", &Params::peer_check_false_per_h, "1/h", 1e-9, 1e3,
       "peer_check_rule=chi2: expected false exclusions per agent and hour of flight; the false-alarm probability per test is "
       "this / (3600 s/h x 2 x ranging_hz), the tests an agent makes as requester and responder");
  real("peer_check_nis", &Params::peer_check_nis, "", 0.1, 1e6,
       "peer_check_rule=fixed: exclude a peer when the NIS sum of its window exceeds peer_check_window times this");
  integer("peer_check_probe", &Params::peer_check_probe, "", 1, 1000000,
          "peer_check: an excluded peer keeps every this-th of its ranging turns (probes that can readmit it); the others go to the next peer");
  path("channel_placement_file", &Params::channel_placement_file,
       "channel=fitted: the placement laws of scripts/channel/fit_persistent.py; a blocked link's error is then a bias per "
       "(link, obstacle), smooth in the tag's position (err_link_bias_corr_m), plus noise and the clustered gross errors; "
       "empty = the pooled laws of channel_file");
  return t;
}

const std::vector<Entry>& table() {
  static const std::vector<Entry> t = make_table();
  return t;
}

const Entry* find(const std::string& key) {
  for (const Entry& e : table())
    if (e.info.key == key) return &e;
  return nullptr;
}

std::string known_keys_hint(const std::string& key) {
  // Suggest a key that shares a prefix, to catch typos.
  std::string best;
  size_t best_len = 0;
  for (const Entry& e : table()) {
    size_t n = 0;
    while (n < key.size() && n < e.info.key.size() && key[n] == e.info.key[n]) ++n;
    if (n > best_len) { best_len = n; best = e.info.key; }
  }
  if (best_len >= 3) return "a known preference such as '" + best + "' (see --list-params)";
  return "a known preference (see --list-params)";
}

void set_value(Params& p, const std::string& key, const std::string& value, const std::string& where) {
  const Entry* e = find(key);
  if (!e) throw InputError(where, key, "unknown preference", known_keys_hint(key));
  e->set(p, value, where);
  p.origin[key] = where;
}

}  // namespace

void set_param(Params& p, const std::string& key, const std::string& value, const std::string& where) {
  set_value(p, key, value, where);
}

const ParamInfo* param_info(const std::string& key) {
  const Entry* e = find(key);
  return e ? &e->info : nullptr;
}

Params default_params() {
  Params p;
  p.anchors = {{-12, -1.5}, {12, -1.5}, {-12, -3}, {12, -3}, {-12, 1.5}, {12, 1.5}, {-12, 3}, {12, 3}};
  return p;
}

const std::vector<ParamInfo>& param_table() {
  static const std::vector<ParamInfo> infos = [] {
    std::vector<ParamInfo> v;
    for (const Entry& e : table()) v.push_back(e.info);
    return v;
  }();
  return infos;
}

void apply_override(Params& p, const std::string& assignment, const std::string& where) {
  size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(where, "--set", "'" + assignment + "' is not an assignment", "key=value");
  set_value(p, trim(assignment.substr(0, eq)), trim(assignment.substr(eq + 1)), where);
}

void validate_params(const Params& p, const std::string& where) {
  auto divides = [&](const char* key, int rate, int base, const char* base_key) {
    if (base % rate != 0)
      throw InputError(p.where_of(key, where), key, std::to_string(rate) + " does not divide " + base_key + "=" + std::to_string(base),
                       std::string("a divisor of ") + base_key);
  };
  divides("control_hz", p.control_hz, p.sim_hz, "sim_hz");
  divides("ekf_hz", p.ekf_hz, p.sim_hz, "sim_hz");
  divides("tdoa_update_hz", p.tdoa_update_hz, p.sim_hz, "sim_hz");
  divides("log_hz", p.log_hz, p.ekf_hz, "ekf_hz");
  // The consider states enter the plain TDOA update only (mm_tdoa_update); a robust mode's update would
  // run without them and the told biases would be silently unused.
  if ((p.ekf_link_bias_sigma_m > 0 || p.ekf_anchor_offset_sigma_m > 0) && p.robust != "off") {
    const char* key = p.ekf_link_bias_sigma_m > 0 ? "ekf_link_bias_sigma_m" : "ekf_anchor_offset_sigma_m";
    throw InputError(p.where_of(key, where), key,
                     "told TDOA biases (consider states) with robust=" + p.robust + ": the robust updates do not use them",
                     "robust=off with the consider states, or 0 here");
  }
  // The recovery rule widens the plain TDOA update's P (mm_tdoa_update); the robust modes have their own
  // gate and recovery (robust_gate_sigma, robust_recovery_after), and a gate inside it would reject first.
  if (p.ekf_tdoa_recover_sigma > 0 && p.robust != "off")
    throw InputError(p.where_of("ekf_tdoa_recover_sigma", where), "ekf_tdoa_recover_sigma",
                     "set with robust=" + p.robust + ": the robust updates have their own recovery (robust_recovery_after)",
                     "robust=off with it, or 0 here");
  if (p.ekf_tdoa_recover_sigma > 0 && p.gate_sigma > 0 && p.gate_sigma <= p.ekf_tdoa_recover_sigma)
    throw InputError(p.where_of("ekf_tdoa_recover_sigma", where), "ekf_tdoa_recover_sigma",
                     fmt_real(p.ekf_tdoa_recover_sigma) + " with gate_sigma=" + fmt_real(p.gate_sigma) +
                         ": the gate would reject every TDOA the rule is for",
                     "less than gate_sigma, or gate_sigma=0");
  divides("smoother_nees_hz", p.smoother_nees_hz, p.ekf_hz, "ekf_hz");
  if (p.joint_second_order == "on" && p.joint_iterations > 1)
    throw InputError(p.where_of("joint_second_order", where), "joint_second_order",
                     "on with joint_iterations=" + std::to_string(p.joint_iterations) + ": the two remedies are not combined",
                     "joint_second_order=off, or joint_iterations=1");
  if (p.reference == "smoother") {  // the smoother reads the oracle's records: TDOA pairs and TWR ranges
    if (p.flow == "on")
      throw InputError(p.where_of("reference", where), "reference",
                       "smoother with flow=on: the smoother fuses TDOA and TWR only, so it would not see the flow frames "
                       "the agents fused", "reference=off, or flow=off");
    // It keeps one gain (6 n doubles) per measurement for the whole run: refuse what would not fit in memory.
    const double meas = p.duration_s * p.agents * (p.tdoa_update_hz + 2.0 * p.ranging_hz);
    const double gb = meas * 6.0 * p.agents * 8.0 / 1e9;
    if (gb > 4.0)
      throw InputError(p.where_of("reference", where), "reference",
                       "smoother on " + std::to_string(p.agents) + " agents for " + fmt_real(p.duration_s) +
                           " s would keep about " + fmt_real(std::round(gb)) + " GB of gains",
                       "fewer agents or a shorter run (at most about 4 GB)");
  }
  if (std::llround(p.duration_s * p.sim_hz) < 1)  // would run 0 ticks and report an RMSE of 0
    throw InputError(p.where_of("duration_s", where), "duration_s", "shorter than one tick at sim_hz=" + std::to_string(p.sim_hz),
                     "duration_s >= 1/sim_hz = " + fmt_real(1.0 / p.sim_hz) + " s");
  divides("flow_hz", p.flow_hz, p.sim_hz, "sim_hz");
  divides("tof_hz", p.tof_hz, p.sim_hz, "sim_hz");
  {  // the air-time radio's DW1000 modes (src/radio/airtime/airtime.h)
    const int ps = p.airtime_preamble_symbols, kb = p.airtime_data_kbps;
    if (ps != 64 && ps != 128 && ps != 256 && ps != 512 && ps != 1024 && ps != 1536 && ps != 2048 && ps != 4096)
      throw InputError(p.where_of("airtime_preamble_symbols", where), "airtime_preamble_symbols",
                       std::to_string(ps) + " is not a DW1000 preamble length", "64, 128, 256, 512, 1024, 1536, 2048 or 4096");
    if (kb != 110 && kb != 850 && kb != 6800)
      throw InputError(p.where_of("airtime_data_kbps", where), "airtime_data_kbps",
                       std::to_string(kb) + " is not a DW1000 data rate", "110, 850 or 6800");
    if (p.bcast_period_ms != 0 && p.bcast_period_ms < 5)  // the protocol's UWB_SR_MIN_PERIOD_MS
      throw InputError(p.where_of("bcast_period_ms", where), "bcast_period_ms", std::to_string(p.bcast_period_ms) + " ms",
                       "0 (the channel-load rule) or 5 .. 1000");
    if (p.bcast_period_ms != 0 && p.bcast_jitter_ms >= p.bcast_period_ms)  // with 0: checked on the derived period
      throw InputError(p.where_of("bcast_jitter_ms", where), "bcast_jitter_ms", "not below bcast_period_ms",
                       "0 <= bcast_jitter_ms < bcast_period_ms = " + std::to_string(p.bcast_period_ms));
  }
  const int n_anchor = static_cast<int>(p.anchors.size());
  if (static_cast<int64_t>(p.anchor_rate_hz) * n_anchor > p.sim_hz)
    throw InputError(p.where_of("anchor_rate_hz", where), "anchor_rate_hz", "anchors would send more than one packet per tick",
                     "anchor_rate_hz * number of anchors <= sim_hz");
  const double lat_ticks = p.twr_latency_ms * 1e-3 * p.sim_hz;
  if (std::fabs(lat_ticks - std::round(lat_ticks)) > 1e-9 || lat_ticks < 1)
    throw InputError(p.where_of("twr_latency_ms", where), "twr_latency_ms", "must be a whole number (>= 1) of simulation ticks",
                     "a multiple of 1/sim_hz seconds");
  if (p.ranging_hz * 1.0 > p.sim_hz) throw InputError(p.where_of("ranging_hz", where), "ranging_hz", "faster than the tick rate", "<= sim_hz");
}

std::vector<bool> parse_disabled_anchors(const Params& p, const std::string& where) {
  const int n_anchor = static_cast<int>(p.anchors.size());
  std::vector<bool> enabled(static_cast<size_t>(n_anchor), true);
  std::stringstream ss(p.disabled_anchors);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item = trim(item);
    if (item.empty()) continue;
    long long idx = parse_int("disabled_anchors", item, p.where_of("disabled_anchors", where));
    if (idx < 0 || idx >= n_anchor)
      throw InputError(p.where_of("disabled_anchors", where), "disabled_anchors", "anchor index " + item + " does not exist",
                       "indices 0.." + std::to_string(n_anchor - 1));
    enabled[static_cast<size_t>(idx)] = false;
  }
  return enabled;
}

std::vector<std::pair<std::string, std::vector<int>>> parse_groups(const Params& p, const std::string& where) {
  std::vector<std::pair<std::string, std::vector<int>>> out;
  std::stringstream ss(p.groups);
  std::string item;
  while (std::getline(ss, item, ';')) {
    item = trim(item);
    if (item.empty()) continue;
    const size_t colon = item.find(':');
    if (colon == std::string::npos || trim(item.substr(0, colon)).empty())
      throw InputError(p.where_of("groups", where), "groups", "'" + item + "' is not a group", "'name:id,id' items separated by ';'");
    std::pair<std::string, std::vector<int>> g{trim(item.substr(0, colon)), {}};
    std::stringstream ids(item.substr(colon + 1));
    std::string id;
    while (std::getline(ids, id, ',')) {
      id = trim(id);
      if (id.empty()) continue;
      long long v = parse_int("groups", id, p.where_of("groups", where));
      if (v < 0 || v >= p.agents)
        throw InputError(p.where_of("groups", where), "groups", "agent " + id + " does not exist", "ids 0.." + std::to_string(p.agents - 1));
      g.second.push_back(static_cast<int>(v));
    }
    if (g.second.empty()) throw InputError(p.where_of("groups", where), "groups", "group '" + g.first + "' has no agents", "at least one id");
    out.push_back(g);
  }
  return out;
}

std::string param_value_text(const Params& p, const std::string& key) {
  const Entry* e = find(key);
  return e ? e->get(p) : std::string();
}



}  // namespace uwbsim
