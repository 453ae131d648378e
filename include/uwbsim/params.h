// Params: every preference of conf/parameters.xml, validated once and then
// never mutated (the MuJoCo "model"). Runs read it through const references.
#pragma once
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace uwbsim {

struct Point2 {
  double x_m = 0.0;
  double y_m = 0.0;
};

/// A radio's 3-D position (the channel's link test, SPEC 3.6/3.7): real anchors stand at their own heights.
struct Point3 {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
};

/// An obstacle of the UWB channel (SPEC 3.6): a closed polygon (its last vertex repeats
/// the first), metres, with a material of the channel file, standing as a vertical prism from
/// z_bottom_m to z_top_m (issue 19; unbounded by default: a wall of infinite height, the 2-D test).
/// `where` is its file:line.
struct Obstacle {
  std::vector<Point2> ring;
  std::string material;
  std::string where;
  double z_bottom_m = -std::numeric_limits<double>::infinity();
  double z_top_m = std::numeric_limits<double>::infinity();
  /// True when a height range was given (both ends finite, z_top_m > z_bottom_m).
  bool bounded() const { return z_bottom_m > -std::numeric_limits<double>::infinity() || z_top_m < std::numeric_limits<double>::infinity(); }
};

struct Params {
  // --- scenario --------------------------------------------------------------
  int agents = 4;
  double duration_s = 65.0;
  uint64_t seed = 1;
  std::string estimator = "uwbsim";   // an estimator implementation (src/estimators/<name>/)
  std::string scheme = "default";      // a scheme plug-in (src/beacons/) or default (= the BEACON build flag)
  std::string coverage = "limited";    // full|limited
  double ranging_hz = 10.0;            // 0 turns inter-agent ranging off
  std::string engine = "pool";         // pool|threads|serial
  int threads = 0;                     // pool workers; 0 = the machine's cores
  double real_time_factor = 0.0;       // 0 = as fast as possible
  std::string agent = "default";       // vehicle plug-in (default = AGENT build flag)
  std::string controller = "default";  // controller plug-in (default = CONTROLLER build flag)
  std::string trajectory_file = "trajectories/xytrajectory.txt";
  bool stagger_agents = true;          // agent k starts k*T/n into a closed loop
  std::string groups;                  // "name:id,id; name:id": summary rows per group of agents
  // --- rates -----------------------------------------------------------------
  int sim_hz = 1000;
  int control_hz = 100;
  int ekf_hz = 250;
  int tdoa_update_hz = 50;
  int log_hz = 50;
  // --- static anchors and coverage -------------------------------------------
  std::vector<Point2> anchors;
  int anchor_rate_hz = 50;
  double anchor_range_m = 0.0;  // 0 = no range limit
  double zone_center_x_m = 0.0;
  double zone_center_y_m = 0.0;
  double zone_size_x_m = 13.0;
  double zone_size_y_m = 6.5;
  std::string disabled_anchors;  // comma-separated anchor indices that never transmit
  // --- sensors ---------------------------------------------------------------
  double sigma_tdoa_m = 0.22;
  double sigma_twr_m = 0.16;
  double accel_noise_sigma_mps2 = 0.01;
  double accel_bias_sigma_mps2 = 0.01;
  double accel_bias_walk_mps2_sqrt_s = 0.0;
  // --- Flowdeck v2: optical flow + ToF height (issue 15, docs/flown_tests.md) --
  std::string flow = "off";         // off|on
  double flow_height_m = 1.0;       // the held flight height the PMW3901 and the VL53L1x see
  int flow_hz = 100;                // PMW3901 frames per second; divides sim_hz
  int tof_hz = 10;                  // VL53L1x readings per second; divides sim_hz
  double flow_sigma_counts = 2.0;   // white noise on each axis' counts per frame (generator)
  double ekf_flow_sigma_counts = 2.0;  // the same noise as the EKF assumes
  // --- inter-agent ranging ---------------------------------------------------
  double twr_latency_ms = 10.0;
  double twr_range_m = 0.0;  // 0 = no range limit
  double radio_budget_pps = 400.0;
  // --- broadcast swarm ranging and the air-time radio (issue 23, docs/ranging.md) --
  std::string ranging_protocol = "tdma";  // tdma|broadcast
  int bcast_period_ms = 0;                // broadcast: one frame per agent per period; 0: uwb_sr_period_ms of the swarm
  std::string bcast_backoff = "adaptive"; // broadcast: random (period + U[0, bcast_jitter_ms)) | adaptive (uwb_sr_next_tx)
  double bcast_jitter_ms = 5.0;           // broadcast: random back-off added to every period, uniform [0, this)
  double bcast_fuse_hz = 10.0;            // broadcast: ranges each filter fuses per second at most (0: every range)
  std::string bcast_align = "on";         // broadcast: a range against the estimates of its own instant (uwb_sr_anchor_now)
  int airtime_preamble_symbols = 128;     // DW1000 preamble length (64|128|256|512|1024|1536|2048|4096)
  int airtime_data_kbps = 6800;           // DW1000 data rate (110|850|6800)
  // --- vehicle ---------------------------------------------------------------
  double mass_kg = 0.022;
  double arm_length_m = 0.042;
  double inertia_xx_kgm2 = 9.1914e-6;
  double inertia_yy_kgm2 = 9.1914e-6;
  double inertia_zz_kgm2 = 2.28e-5;
  double gravity_mps2 = 9.81;
  double torque_noise_sigma = 0.005;
  // --- controller ------------------------------------------------------------
  double pos_kp = 2.0;
  double pos_kd = 2.5;
  double pos_ki = 0.0;
  double max_tilt_deg = 20.0;
  double att_kp = 400.0;
  double att_kd = 40.0;
  double att_ki = 0.0;
  // --- estimator -------------------------------------------------------------
  double ekf_sigma_tdoa_m = 0.22;
  double ekf_sigma_twr_m = 0.16;
  double ekf_accel_noise_sigma_mps2 = 0.01;
  double ekf_accel_bias_sigma_mps2 = 0.01;
  double ekf_bias_walk_mps2_sqrt_s = 0.0001;
  double ekf_accel_model_mps2 = 0.005;
  double ekf_init_sigma_pos_m = 0.1;
  double ekf_init_sigma_vel_mps = 0.05;
  double gate_sigma = 0.0;  // 0 = no gating
  int ekf_tdoa_iterations = 1;  // 1 = the plain EKF update; more = iterated (Gauss-Newton) TDOA update
  // TDOA errors that persist, told as consider states (issue 20; 0 = none, the filter as before)
  double ekf_link_bias_sigma_m = 0.0;
  double ekf_link_bias_corr_m = 1.0;
  double ekf_anchor_offset_sigma_m = 0.0;
  double ekf_tdoa_recover_sigma = 0.0;  // a run of TDOAs beyond this many sigmas of S: P_pos widens to it; 0 = never
  int ekf_tdoa_recover_after = 5;       // TDOAs beyond it rejected in a row before the widening
  std::string oracle = "off";  // on: the centralised EKF and the PCRB beside the run (SPEC 5.1)
  int joint_iterations = 1;       // linearisations per TDOA/TWR update of the joint filter (central, oracle); 1 = EKF
  std::string joint_second_order = "off";  // on: Gaussian second-order TDOA/TWR updates in the joint filter
  std::string reference = "off";  // smoother: the batch MAP smoother beside the run (SPEC 5.3)
  int smoother_nees_hz = 10;      // rate of the smoother's NEES samples; divides ekf_hz
  int smoother_iterations = 50;   // most Gauss-Newton passes of the smoother
  // --- UWB channel (SPEC 3.6, docs/channel.md) -------------------------------
  std::string channel = "off";  // off|fitted
  std::string channel_file = "conf/channel/util.xml";
  std::vector<Obstacle> obstacles;
  double channel_loss_los = 0.0;
  double channel_loss_nlos = 0.0;
  double channel_loss_per_m = 0.0;
  double clock_drift_ppm = 0.0;
  // --- robust updates (src/estimator/robust.h) --------------------------------
  std::string robust = "off";  // off|gate|huber|cauchy|nlos_map|nlos
  double robust_gate_sigma = 5.0;
  double robust_k = 0.0;  // 0 = the mode's default
  int robust_recovery_after = 25;
  std::string robust_nlos_material = "metal";  // robust=nlos: the fitted law the map-free cover assumes on every link
  double robust_nlos_updates = 10.0;           // robust=nlos: consecutive updates sharing one NLOS bias draw
  // --- errors that persist (issue 20, SPEC 3.7, docs/errors.md); all 0 = off ---------
  std::string errors = "off";                 // off|measured: the preset conf/errors/<name>.xml, applied when set
  double err_anchor_survey_sigma_m = 0;       // each anchor's survey error per axis, once per run
  double err_tdoa_anchor_offset_sigma_m = 0;  // each anchor's TDOA clock/sync offset (metres), once per run
  std::string err_tdoa_calibration_file;      // a constellation's measured offsets (and pair constants) instead; "" = drawn
  double err_link_bias_sigma_m = 0;           // per agent-anchor link: a smooth bias field of the tag position
  double err_link_bias_corr_m = 0.5;          // its correlation length
  double err_tdoa_sep_bias_m = 0;             // geometry: the pair's LOS TDOA bias c0 + c1 sep (sep = |a_i - a_j|,
  double err_tdoa_sep_bias_per_m = 0;         // clamped to the fitted range), + for i < j, - for i > j
  double err_tdoa_sep_min_m = 0;
  double err_tdoa_sep_max_m = 1e6;
  double err_twr_delay_mean_m = 0;            // each radio's antenna-delay range bias (mean; uncalibrated)
  double err_twr_delay_sigma_m = 0;           // its spread between radios
  bool err_twr_calibrated = false;            // calibration removes the delay, leaving err_twr_delay_residual_m
  double err_twr_delay_residual_m = 0;
  double err_twr_core_mean_m = 0;             // LOS TWR error: the core's mean (src/radio/twr_noise.h)
  double err_twr_tail_fraction = 0;           // share of ranges with a late first path (0: the Gaussian)
  double err_twr_tail_mean_m = 0;             // the mean of that late path's excess (exponential)
  double err_attitude_sigma_deg = 0;          // attitude error (per axis, Gauss-Markov) leaking g into the acceleration
  double err_attitude_tau_s = 1;
  double err_flow_scale_sigma = 0;            // each flow deck's scale error (fraction), once per run
  double err_flow_scale_mean = 0;
  double err_flow_gyro_bias_radps = 0;        // gyro bias left in the flow's rotation compensation, per agent
  double err_flow_gyro_scale = 0;             // compensation factor error (fraction of the body rate)
  double err_tof_bias_m = 0;                  // the VL53L1x reads this much above the truth
  // --- real flights (--real-flight, --twin; issue 19, docs/real_flights.md) ---
  double real_height_m = 0.0;    // 0: the tag height from the flight's ToF; > 0: its commanded height
  double real_takeoff_m = 0.2;   // the filter starts when the height source first exceeds this
  double real_rest_s = 1.0;      // the drone rests this long at the log's start (gyro bias, gravity)
  double real_flow_counts_per_rad = 488.3;  // flow counts per radian of the real PMW3901 (C N / theta by default)
  std::string real_cf_build = "quadrotor";  // estimator=crazyflie on --real-flight: quadrotor|general_purpose
  // --- adversary and peer defences (issue 24, src/adversary/, docs/security.md) --
  std::string adversary = "off";      // off|liar|replay|forge|range_offset|jam
  std::string adversary_agents;       // comma-separated agent ids (the liars, or the impersonated)
  double adversary_offset_m = 5.0;    // liar/forge: false position offset; range_offset: range change
  double adversary_var_m2 = 0.0;      // liar/forge: claimed variance per axis; 0 = the true covariance
  double adversary_angle_deg = 0.0;   // direction of the false offset
  double adversary_drift_mps = 0.0;   // liar: the offset grows by this per second after the start
  double adversary_start_s = 0.0;     // the attack starts at this simulated time
  double adversary_jam_loss = 0.5;    // jam: loss probability of an exposed exchange
  double adversary_rate_hz = 10.0;    // replay/forge: injected frames per second per victim
  double adversary_delay_s = 2.0;     // replay: age of the resent frames
  std::string peer_auth = "on";       // on|off: MAC (SipHash-2-4) and counter on every v1 peer frame, as on the drone
  std::string peer_check = "off";     // off|on: the per-peer windowed NIS test (src/adversary/peer_check.h)
  int peer_check_window = 5;          // ranges per peer in the window
  std::string peer_check_rule = "fixed";  // fixed|chi2: the bound a window is tested against (src/adversary/peer_check.h)
  double peer_check_false_per_h = 1e-3;  // chi2: false exclusions allowed per agent and hour; the bound is derived from it
  double peer_check_nis = 20.0;       // fixed: block when the window's NIS sum exceeds window * this (docs/security.md)
  int peer_check_probe = 4;           // an excluded peer gets every this-th of its ranging turns
  std::string channel_placement_file;         // channel=fitted: placement laws (a bias per link and obstacle); "" = off

  double dt_s() const { return 1.0 / sim_hz; }

  // Where each preference got its value ("file:line", or the command line), for the messages of
  // errors found when the preferences are compiled (uwbsim/scenario.h). Not a preference.
  std::map<std::string, std::string> origin;
  /// `origin` of `key`, or `fallback` when it kept its default.
  const std::string& where_of(const std::string& key, const std::string& fallback) const {
    auto it = origin.find(key);
    return it == origin.end() ? fallback : it->second;
  }
};

/// Build-time plug-in choices (CONTROLLER=, AGENT=, BEACON= make flags).
struct BuildDefaults {
  std::string agent, controller, scheme;
};
BuildDefaults build_defaults();

/// Description of one preference, for XML/--set parsing, docs and the saved copy.
struct ParamInfo {
  std::string key;
  std::string type;      // int|uint|real|bool|choice|text|points
  std::string unit;
  std::string help;
  std::string choices;   // for choice: "a|b|c"
  double min = 0, max = 0;
  bool has_range = false;
};
const std::vector<ParamInfo>& param_table();
/// The description of one preference; nullptr when `key` is not one.
const ParamInfo* param_info(const std::string& key);
/// The defaults a preferences file is read over (today's built-in anchors).
Params default_params();
/// Sets one preference from its text (as written in the XML or after --set key=) and remembers
/// `where` for later messages. Throws InputError naming `where` and `key`.
void set_param(Params& p, const std::string& key, const std::string& value, const std::string& where);
/// errors=<name>: every preference of conf/errors/<name>.xml (the data root's) applied in file order,
/// so later settings override it. Defined in src/io/params_file.cpp (it reads a file).
void apply_errors_preset(Params& p, const std::string& name, const std::string& where);

/// Loads an XML preferences file over the defaults. Throws InputError. (src/io/params_file.cpp)
Params load_params_file(const std::string& path);
/// Applies "key=value" from the command line. Throws InputError.
void apply_override(Params& p, const std::string& assignment, const std::string& where);
/// Checks the cross-field rules (ranges are checked when a value is set). Throws InputError.
/// compile_scenario (uwbsim/scenario.h) calls it: a run never sees unchecked preferences.
void validate_params(const Params& p, const std::string& where);
/// The parsed `disabled_anchors`: enabled flag per anchor. Throws InputError.
std::vector<bool> parse_disabled_anchors(const Params& p, const std::string& where);
/// The parsed `groups`: (name, ids). Throws InputError.
std::vector<std::pair<std::string, std::vector<int>>> parse_groups(const Params& p, const std::string& where);
/// Text value of a preference as it would be written in the XML.
std::string param_value_text(const Params& p, const std::string& key);
/// The fully resolved preferences as a loadable XML file's text (path preferences made absolute).
std::string resolved_params_xml(const Params& p);
/// Writes resolved_params_xml(p) to `path` (a temporary, checked, renamed).
void write_resolved_params(const Params& p, const std::string& path);

}  // namespace uwbsim
