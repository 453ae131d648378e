<?xml version="1.0"?>
<!-- UWB Swarmulator preferences. Every key the simulator reads is here, with its unit,
     range and meaning; `./swarmulator --list-params` prints the same reference from the code.
     Override any key with `--set key=value`. A relative path in a preferences file
     (trajectory_file, channel_file) is relative to the folder of that file (here conf/),
     so a file loads the same from any working directory; a relative path given with
     --set is relative to the working directory. -->
<parameters>

  <!-- ===== Errors that persist: the preset (issue 20, docs/errors.md; first, so later values win) ===== -->
  <!-- errors that persist (docs/errors.md): measured applies the preset conf/errors/measured.xml (fitted values, and what the filter is told) at this point; off, the default, is the thesis's Gaussian world (off | measured) -->
  <errors>off</errors>

  <!-- ===== Scenario ===== -->
  <!-- number of agents n (the positional N of ./swarmulator N sets it) (1 .. 100000) -->
  <agents>4</agents>
  <!-- simulated time of one run [s] (0.001 .. 1e+06) -->
  <duration_s>65</duration_s>
  <!-- run seed; every random stream is seeded from (seed, entity, purpose) -->
  <seed>1</seed>
  <!-- inter-agent ranging scheme (SPEC 5), a folder under src/beacons/; default = the BEACON build flag
       (default or a compiled-in scheme: ./swarmulator --list-plugins) -->
  <scheme>default</scheme>
  <!-- the agents' estimator, a folder under src/estimators/ (uwbsim: the project's EKF, SPEC 4; the default)
       (a compiled-in estimator: ./swarmulator --list-plugins) -->
  <estimator>uwbsim</estimator>
  <!-- full: anchors heard everywhere; limited: the no-coverage zone is active (full | limited) -->
  <coverage>limited</coverage>
  <!-- inter-agent TWR rate f per agent, round-robin over peers; 0 = off [Hz] (0 .. 100) -->
  <ranging_hz>10</ranging_hz>
  <!-- pool: K workers share each epoch (K = threads); threads: one thread per agent; serial: one thread;
       same bits (pool | threads | serial) -->
  <engine>pool</engine>
  <!-- workers of the pool engine (--threads K); 0 = the machine's cores (0 .. 4096) -->
  <threads>0</threads>
  <!-- sim seconds per wall second to pace at; 0 = as fast as possible (0 .. 1000) -->
  <real_time_factor>0</real_time_factor>
  <!-- vehicle plug-in, a folder under src/agents/; default = the AGENT build flag (default | quadrotor | pointmass) -->
  <agent>default</agent>
  <!-- controller plug-in, a folder under src/controllers/; default = the CONTROLLER build flag (default | UWBSIM_controller) -->
  <controller>default</controller>
  <!-- shared default trajectory (t x y per line); agent k uses <stem><k><ext> beside it when that file exists; relative: to this file's folder -->
  <trajectory_file>../trajectories/xytrajectory.txt</trajectory_file>
  <!-- agent k starts k*T/n into a closed trajectory of period T (true | false) -->
  <stagger_agents>true</stagger_agents>
  <!-- named groups of agents reported apart in the summary, e.g. 'relays:0,1,2; worker:3' (empty = none) -->
  <groups></groups>

  <!-- ===== Rates (control_hz, ekf_hz, tdoa_update_hz divide sim_hz; log_hz divides ekf_hz) ===== -->
  <!-- simulation tick rate (dynamics and attitude loop) [Hz] (100 .. 100000) -->
  <sim_hz>1000</sim_hz>
  <!-- position loop and trajectory sampling rate; divides sim_hz [Hz] (1 .. 100000) -->
  <control_hz>100</control_hz>
  <!-- EKF prediction rate and metric sampling rate; divides sim_hz [Hz] (1 .. 100000) -->
  <ekf_hz>250</ekf_hz>
  <!-- maximum rate of TDOA updates in the EKF; divides sim_hz [Hz] (1 .. 100000) -->
  <tdoa_update_hz>50</tdoa_update_hz>
  <!-- rate of rows in the CSV log; divides ekf_hz [Hz] (1 .. 100000) -->
  <log_hz>50</log_hz>

  <!-- ===== Static anchors and coverage (SPEC 2, 3.5) ===== -->
  <!-- static anchor positions 'x,y; x,y; ...' [m] -->
  <anchors>-12,-1.5; 12,-1.5; -12,-3; 12,-3; -12,1.5; 12,1.5; -12,3; 12,3</anchors>
  <!-- packets per second of each static anchor (TDMA, randomised slot order per frame) [Hz] (1 .. 1000) -->
  <anchor_rate_hz>50</anchor_rate_hz>
  <!-- static anchor range limit; 0 = unlimited [m] (0 .. 1e+06) -->
  <anchor_range_m>0</anchor_range_m>
  <!-- centre x of the no-coverage zone [m] (-1e+06 .. 1e+06) -->
  <zone_center_x_m>0</zone_center_x_m>
  <!-- centre y of the no-coverage zone [m] (-1e+06 .. 1e+06) -->
  <zone_center_y_m>0</zone_center_y_m>
  <!-- extent along x of the no-coverage zone [m] (0 .. 1e+06) -->
  <zone_size_x_m>13</zone_size_x_m>
  <!-- extent along y of the no-coverage zone [m] (0 .. 1e+06) -->
  <zone_size_y_m>6.5</zone_size_y_m>
  <!-- comma-separated indices of static anchors that never transmit (empty = none) -->
  <disabled_anchors></disabled_anchors>

  <!-- ===== Sensors (SPEC 2, 3.4, 3.5) ===== -->
  <!-- TDOA range-difference noise of the generator [m] (0 .. 100) -->
  <sigma_tdoa_m>0.22</sigma_tdoa_m>
  <!-- TWR range noise of the generator [m] (0 .. 100) -->
  <sigma_twr_m>0.16</sigma_twr_m>
  <!-- accelerometer white noise per axis per sample [m/s^2] (0 .. 100) -->
  <accel_noise_sigma_mps2>0.01</accel_noise_sigma_mps2>
  <!-- per-agent constant bias per axis drawn from N(0, s^2) [m/s^2] (0 .. 100) -->
  <accel_bias_sigma_mps2>0.01</accel_bias_sigma_mps2>
  <!-- bias random-walk density; 0 = constant bias [m/s^2/sqrt(s)] (0 .. 100) -->
  <accel_bias_walk_mps2_sqrt_s>0</accel_bias_walk_mps2_sqrt_s>

  <!-- ===== Flowdeck v2: optical flow + ToF height (issue 15, docs/flown_tests.md) ===== -->
  <!-- Flowdeck v2 on every agent: PMW3901 optical flow and VL53L1x height into the EKF (off | on) -->
  <flow>off</flow>
  <!-- held flight height seen by the flow and ToF sensors (flow needs >= 0.08, ToF <= 4; frames beyond are dropped and counted) [m] (0.01 .. 10) -->
  <flow_height_m>1</flow_height_m>
  <!-- PMW3901 frame rate (upstream: 100); divides sim_hz [Hz] (1 .. 1000) -->
  <flow_hz>100</flow_hz>
  <!-- VL53L1x reading rate (upstream: 10); divides sim_hz [Hz] (1 .. 1000) -->
  <tof_hz>10</tof_hz>
  <!-- white noise on each axis' motion counts per frame, before rounding (upstream's default: 2) [counts] (0 .. 100) -->
  <flow_sigma_counts>2</flow_sigma_counts>
  <!-- flow count noise the EKF assumes (rounding's 1/12 count^2 is added) [counts] (0.001 .. 100) -->
  <ekf_flow_sigma_counts>2</ekf_flow_sigma_counts>

  <!-- ===== Inter-agent ranging (SPEC 3.5, 5) ===== -->
  <!-- delay from a TWR exchange to its EKF update; a whole number of ticks (also the engines' epoch) [ms] (1 .. 1000) -->
  <twr_latency_ms>10</twr_latency_ms>
  <!-- inter-agent ranging range limit; 0 = unlimited [m] (0 .. 1e+06) -->
  <twr_range_m>0</twr_range_m>
  <!-- shared UWB packet budget; each dynamic anchor sends at most budget/(agents that hear it) replies per second [packets/s] (1 .. 1e+06) -->
  <radio_budget_pps>400</radio_budget_pps>
  <!-- ===== Broadcast swarm ranging and the air-time radio (issue 23, docs/ranging.md) ===== -->
  <!-- tdma: request/reply exchanges at ranging_hz (radio_budget_pps); broadcast: swarm ranging, one frame per agent per bcast_period_ms on the air-time radio, ranges from consecutive frames (firmware/src/ranging/, docs/ranging.md) (tdma | broadcast) -->
  <ranging_protocol>tdma</ranging_protocol>
  <!-- broadcast: period of each agent's frame; 0 = the channel-load rule of the swarm size (uwb_sr_period_ms: N x max(6 air times, the drone's guard), docs/ranging.md); else 5 .. 1000 [ms] (0 .. 1000) -->
  <bcast_period_ms>0</bcast_period_ms>
  <!-- broadcast: adaptive: strictly periodic, a frame moves into the largest free gap when a neighbour's predicted frame would overlap it or its frames go unquoted (uwb_sr_next_tx); random: every period plus a uniform back-off in [0, bcast_jitter_ms) (adaptive | random) -->
  <bcast_backoff>adaptive</bcast_backoff>
  <!-- broadcast: random back-off, uniform in [0, this), added to every period (0: strictly periodic); below bcast_period_ms [ms] (0 .. 1000) -->
  <bcast_jitter_ms>5</bcast_jitter_ms>
  <!-- broadcast: at most this many ranges per second into each agent's filter (a token bucket, round the neighbours: uwb_sr_fuse; the others are counted in ranges_unfused); 0 = every range, the setting for scheme ci (docs/ranging.md) [Hz] (0 .. 10000) -->
  <bcast_fuse_hz>10</bcast_fuse_hz>
  <!-- broadcast: on: each range is fused against the estimates of its own instant (the receiver's frame's TX: the sender's interpolated between its two frames, the receiver's own then, uwb_sr_anchor_now); off: against the latest frame's estimate and the filter's state now, half a period and more later (docs/ranging.md, "The range's instant") (on | off) -->
  <bcast_align>on</bcast_align>
  <!-- air-time radio: DW1000 preamble length (64, 128, 256, 512, 1024, 1536, 2048 or 4096) [symbols] (64 .. 4096) -->
  <airtime_preamble_symbols>128</airtime_preamble_symbols>
  <!-- air-time radio: DW1000 data rate (110, 850 or 6800) [kbps] (110 .. 6800) -->
  <airtime_data_kbps>6800</airtime_data_kbps>

  <!-- ===== Vehicle: Crazyflie 2.x (SPEC 3.1) ===== -->
  <!-- vehicle mass (Crazyflie 2.1 bare: 0.027) [kg] (0.0001 .. 100) -->
  <mass_kg>0.022</mass_kg>
  <!-- arm length l [m] (0.0001 .. 10) -->
  <arm_length_m>0.042</arm_length_m>
  <!-- moment of inertia Ix [kg m^2] (1e-09 .. 10) -->
  <inertia_xx_kgm2>9.1914e-6</inertia_xx_kgm2>
  <!-- moment of inertia Iy [kg m^2] (1e-09 .. 10) -->
  <inertia_yy_kgm2>9.1914e-6</inertia_yy_kgm2>
  <!-- moment of inertia Iz [kg m^2] (1e-09 .. 10) -->
  <inertia_zz_kgm2>2.28e-5</inertia_zz_kgm2>
  <!-- gravitational acceleration g [m/s^2] (0.1 .. 100) -->
  <gravity_mps2>9.81</gravity_mps2>
  <!-- zero-mean Gaussian noise on each torque input U2, U3 (roll, pitch) per tick; yaw is held [N] (0 .. 10) -->
  <torque_noise_sigma>0.005</torque_noise_sigma>

  <!-- ===== Controller: cascaded PID (SPEC 3.2) ===== -->
  <!-- position loop proportional gain [1/s^2] (0 .. 10000) -->
  <pos_kp>2</pos_kp>
  <!-- position loop derivative (velocity) gain [1/s] (0 .. 10000) -->
  <pos_kd>2.5</pos_kd>
  <!-- position loop integral gain [1/s^3] (0 .. 10000) -->
  <pos_ki>0</pos_ki>
  <!-- tilt limit of the desired roll and pitch [deg] (1 .. 60) -->
  <max_tilt_deg>20</max_tilt_deg>
  <!-- attitude loop proportional gain (angular acceleration per rad); never stable at or above 2*att_kd*sim_hz (80000 as shipped; README "Gain limits") [1/s^2] (0 .. 1e+07) -->
  <att_kp>400</att_kp>
  <!-- attitude loop derivative gain; never stable at or above 2*sim_hz (2000 as shipped; README "Gain limits") [1/s] (0 .. 100000) -->
  <att_kd>40</att_kd>
  <!-- attitude loop integral gain; with the shipped att_kp, att_kd unstable above about 1.2e4 (README "Gain limits") [1/s^3] (0 .. 1e+07) -->
  <att_ki>0</att_ki>

  <!-- ===== Estimator: EKF (SPEC 4) ===== -->
  <!-- TDOA noise the EKF assumes [m] (1e-06 .. 100) -->
  <ekf_sigma_tdoa_m>0.22</ekf_sigma_tdoa_m>
  <!-- TWR noise the EKF and the schemes assume [m] (1e-06 .. 100) -->
  <ekf_sigma_twr_m>0.16</ekf_sigma_twr_m>
  <!-- accelerometer white noise the EKF assumes (per 1/sim_hz sample) [m/s^2] (0 .. 100) -->
  <ekf_accel_noise_sigma_mps2>0.01</ekf_accel_noise_sigma_mps2>
  <!-- initial standard deviation of the bias states [m/s^2] (0 .. 100) -->
  <ekf_accel_bias_sigma_mps2>0.01</ekf_accel_bias_sigma_mps2>
  <!-- bias random-walk density the EKF assumes [m/s^2/sqrt(s)] (0 .. 100) -->
  <ekf_bias_walk_mps2_sqrt_s>0.0001</ekf_bias_walk_mps2_sqrt_s>
  <!-- extra white acceleration noise for model errors (sampling of a moving vehicle) [m/s^2] (0 .. 100) -->
  <ekf_accel_model_mps2>0.005</ekf_accel_model_mps2>
  <!-- initial position error: drawn from and assumed as N(0, s^2) [m] (1e-06 .. 100) -->
  <ekf_init_sigma_pos_m>0.1</ekf_init_sigma_pos_m>
  <!-- initial velocity error: drawn from and assumed as N(0, s^2) [m/s] (1e-06 .. 100) -->
  <ekf_init_sigma_vel_mps>0.05</ekf_init_sigma_vel_mps>
  <!-- TDOA update relinearised this many times about the updated estimate (iterated EKF, Bell & Cathey 1993); 1 = the plain EKF (1 .. 50) -->
  <ekf_tdoa_iterations>1</ekf_tdoa_iterations>
  <!-- the agent's EKF is told each agent-anchor link carries a persistent TDOA bias of this spread (a consider state per anchor, docs/errors.md); 0 = not told [m] (0 .. 100) -->
  <ekf_link_bias_sigma_m>0</ekf_link_bias_sigma_m>
  <!-- the told link bias decorrelates exponentially over this distance travelled (the estimated speed) [m] (0.001 .. 1000) -->
  <ekf_link_bias_corr_m>1</ekf_link_bias_corr_m>
  <!-- the agent's EKF is told each anchor carries a constant TDOA offset of this spread (a consider state per anchor); 0 = not told [m] (0 .. 100) -->
  <ekf_anchor_offset_sigma_m>0</ekf_anchor_offset_sigma_m>
  <!-- a TDOA innovation beyond this many sigmas of its predicted S is rejected, and after ekf_tdoa_recover_after such in a row the agent's EKF is taken to be lost: its position covariance widens until the innovation sits there, then the update is made (docs/errors.md); robust=off only; 0 = never [sigma] (0 .. 1000) -->
  <ekf_tdoa_recover_sigma>0</ekf_tdoa_recover_sigma>
  <!-- TDOAs beyond ekf_tdoa_recover_sigma rejected in a row before the widening (an accepted TDOA shortens the run by one); 0 = widen at once (0 .. 1000000) -->
  <ekf_tdoa_recover_after>5</ekf_tdoa_recover_after>
  <!-- reject an update whose innovation exceeds this many sigmas; 0 = no gating [sigma] (0 .. 1000) -->
  <gate_sigma>0</gate_sigma>
  <!-- on: the centralised EKF (oracle) and the PCRB run beside the scheme on the same measurements, never steering (off | on) -->
  <oracle>off</oracle>
  <!-- linearisations per TDOA/TWR update of the joint filter (scheme=central and the oracle): 1 = the EKF, more = the iterated EKF (1 .. 100) -->
  <joint_iterations>1</joint_iterations>
  <!-- on: the joint filter's TDOA/TWR updates carry the models' curvature (Gaussian second-order filter); needs joint_iterations=1 (off | on) -->
  <joint_second_order>off</joint_second_order>
  <!-- smoother: the batch MAP estimate of every trajectory from all the run's measurements beside the scheme (docs/results.md) (off | smoother) -->
  <reference>off</reference>
  <!-- rate of the smoother's NEES samples (its RMSE uses every EKF tick); divides ekf_hz [Hz] (1 .. 100000) -->
  <smoother_nees_hz>10</smoother_nees_hz>
  <!-- most Gauss-Newton passes of the smoother (1 .. 1000) -->
  <smoother_iterations>50</smoother_iterations>

  <!-- ===== UWB channel (SPEC 3.6, docs/channel.md): off by default, and then nothing below but robust* is used ===== -->
  <!-- off: the Gaussian noise of sigma_tdoa_m/sigma_twr_m; fitted: the UWB channel of channel_file (obstacles, NLOS, loss, drift) (off | fitted) -->
  <channel>off</channel>
  <!-- error laws fitted by scripts/channel/fit_channel.py; read when channel=fitted; relative: to this file's folder -->
  <channel_file>channel/util.xml</channel_file>
  <!-- closed polygons with a material of channel_file [m], e.g.
       <obstacle material="wooden_shelf">-4.5,-2; -3.5,-2; -3.5,2; -4.5,2; -4.5,-2</obstacle>
       (or the text form 'material: x,y; ...; x,y | ...', as --set obstacles=... takes it); none here.
       z_bottom="0" z_top="1.1" (text: '... @ 0,1.1') makes an obstacle a vertical prism: a link is NLOS
       only where its 3-D segment passes inside the footprint at those heights (the 2-D simulator's radios
       are all at flow_height_m; the twin's at the tag's and the surveyed anchors' heights). Without them
       the obstacle is unbounded in height: the x-y segment's 2-D test. -->
  <obstacles></obstacles>
  <!-- packet loss probability of a LOS link (channel=fitted) (0 .. 1) -->
  <channel_loss_los>0</channel_loss_los>
  <!-- packet loss probability of a NLOS link (channel=fitted) (0 .. 1) -->
  <channel_loss_nlos>0</channel_loss_nlos>
  <!-- loss probability added per metre of link length (channel=fitted) [1/m] (0 .. 1) -->
  <channel_loss_per_m>0</channel_loss_per_m>
  <!-- standard deviation of each agent's radio clock drift, drawn once per agent (channel=fitted) [ppm] (0 .. 1000) -->
  <clock_drift_ppm>0</clock_drift_ppm>

  <!-- ===== Robust updates (src/estimator/robust.h, docs/channel.md) ===== -->
  <!-- robust TDOA/TWR updates (docs/channel.md): gate rejects beyond robust_gate_sigma, huber/cauchy also down-weight; replaces gate_sigma; nlos_map (knows the obstacles) and nlos (map-free) add the fitted NLOS excess to the Cauchy update, need channel=fitted (off | gate | huber | cauchy | nlos_map | nlos) -->
  <robust>off</robust>
  <!-- robust updates reject an innovation beyond this many sigma of S [sigma] (1 .. 1000) -->
  <robust_gate_sigma>5</robust_gate_sigma>
  <!-- Huber k or Cauchy c; 0 = 1.345 (huber) or 2.3849 (cauchy) [sigma] (0 .. 100) -->
  <robust_k>0</robust_k>
  <!-- after this many consecutive rejections of an agent's TDOA (or TWR) the next one is applied at the gate; 0 = never (0 .. 1000000) -->
  <robust_recovery_after>25</robust_recovery_after>
  <!-- robust=nlos: the material of channel_file whose fitted NLOS law (anchor-tag) the filter assumes any link may carry -->
  <robust_nlos_material>metal</robust_nlos_material>
  <!-- robust=nlos: consecutive updates that share one NLOS bias; R grows by this many times the law's E[x^2] (0 .. 10000) -->
  <robust_nlos_updates>10</robust_nlos_updates>

  <!-- ===== Errors that persist (issue 20, docs/errors.md); each off at 0, errors=measured sets the fitted values ===== -->
  <!-- each anchor's survey error per axis, drawn once per run: the radios are there, the filter knows the preferences' position [m] (0 .. 100) -->
  <err_anchor_survey_sigma_m>0</err_anchor_survey_sigma_m>
  <!-- each anchor's TDOA clock/synchronisation offset, drawn once per run: d_ij carries o_j - o_i [m] (0 .. 100) -->
  <err_tdoa_anchor_offset_sigma_m>0</err_tdoa_anchor_offset_sigma_m>
  <!-- a constellation's TDOA calibration (kind,a,b,offset_m rows written by scripts/channel/fit_persistent.py): each anchor's offset as measured instead of drawn from err_tdoa_anchor_offset_sigma_m, and optional per ordered pair constants added to d_ab; a, b index the anchors preference (a flight: anchors.csv's rows); empty = off; relative: to the preferences file's folder (--set: to the working directory) -->
  <err_tdoa_calibration_file></err_tdoa_calibration_file>
  <!-- per agent-anchor link a bias field of the tag position (stationary, drawn once per run) with this spread [m] (0 .. 100) -->
  <err_link_bias_sigma_m>0</err_link_bias_sigma_m>
  <!-- correlation length L of the link bias field: correlation exp(-(h/L)^2) at distance h [m] (0.001 .. 1e+06) -->
  <err_link_bias_corr_m>0.5</err_link_bias_corr_m>
  <!-- LOS geometry: a TDOA pair's bias is c0 + c1 sep (this is c0), sep = the two anchors' distance clamped to [err_tdoa_sep_min_m, err_tdoa_sep_max_m]; added to d_ij for i < j, subtracted for i > j (the dataset's tdoa21 = -tdoa12) [m] (-10 .. 10) -->
  <err_tdoa_sep_bias_m>0</err_tdoa_sep_bias_m>
  <!-- c1 of the LOS TDOA pair bias c0 + c1 sep (-1 .. 1) -->
  <err_tdoa_sep_bias_per_m>0</err_tdoa_sep_bias_per_m>
  <!-- anchor separations below this use its bias (no extrapolation) [m] (0 .. 1e+06) -->
  <err_tdoa_sep_min_m>0</err_tdoa_sep_min_m>
  <!-- anchor separations above this use its bias (no extrapolation) [m] (0 .. 1e+06) -->
  <err_tdoa_sep_max_m>1000000</err_tdoa_sep_max_m>
  <!-- uncalibrated antenna delays: mean bias of a TWR range (negative = short), half from each radio [m] (-100 .. 100) -->
  <err_twr_delay_mean_m>0</err_twr_delay_mean_m>
  <!-- uncalibrated antenna delays: spread of each radio's share between radios [m] (0 .. 100) -->
  <err_twr_delay_sigma_m>0</err_twr_delay_sigma_m>
  <!-- the antenna delays are calibrated: each radio keeps only err_twr_delay_residual_m of its delay (true | false) -->
  <err_twr_calibrated>false</err_twr_calibrated>
  <!-- calibrated antenna delays: spread of each radio's residual range bias [m] (0 .. 100) -->
  <err_twr_delay_residual_m>0</err_twr_delay_residual_m>
  <!-- LOS TWR error law: mean of its Gaussian core (sd sigma_twr_m) [m] (-10 .. 10) -->
  <err_twr_core_mean_m>0</err_twr_core_mean_m>
  <!-- LOS TWR error law: share of ranges with a late first path, whose excess is exponential (0 = the Gaussian of sigma_twr_m) (0 .. 1) -->
  <err_twr_tail_fraction>0</err_twr_tail_fraction>
  <!-- LOS TWR error law: mean excess of a late first path [m] (0 .. 100) -->
  <err_twr_tail_mean_m>0</err_twr_tail_mean_m>
  <!-- attitude estimate error per axis (stationary Gauss-Markov): g tan(e) joins the horizontal acceleration [deg] (0 .. 45) -->
  <err_attitude_sigma_deg>0</err_attitude_sigma_deg>
  <!-- correlation time of the attitude error [s] (0.001 .. 1e+06) -->
  <err_attitude_tau_s>1</err_attitude_tau_s>
  <!-- spread of each flow deck's scale error (fraction), once per run (0 .. 1) -->
  <err_flow_scale_sigma>0</err_flow_scale_sigma>
  <!-- mean scale error of the flow decks (fraction) (-0.9 .. 1) -->
  <err_flow_scale_mean>0</err_flow_scale_mean>
  <!-- gyro bias left in the flow's rotation compensation, per agent and axis N(0, s^2) [rad/s] (0 .. 10) -->
  <err_flow_gyro_bias_radps>0</err_flow_gyro_bias_radps>
  <!-- error of the flow's rotation compensation factor (fraction of the body rotation left in the counts) (-10 .. 10) -->
  <err_flow_gyro_scale>0</err_flow_gyro_scale>
  <!-- the VL53L1x reads this much above the true height [m] (-10 .. 10) -->
  <err_tof_bias_m>0</err_tof_bias_m>

  <!-- ===== Real flights: --real-flight DIR and --twin DIR (issue 19, docs/real_flights.md) ===== -->
  <!-- the tag height the 2.5-D TDOA model assumes; 0 = from the flight's ToF, > 0 = the flight's commanded height (reached on the climb by the IMU's vertical integration) [m] (0 .. 10) -->
  <real_height_m>0</real_height_m>
  <!-- the filter starts when the height source first exceeds this (TDoA on the ground is garbage) [m] (0.01 .. 5) -->
  <real_takeoff_m>0.2</real_takeoff_m>
  <!-- the drone rests this long at the log's start (gyro bias and gravity are taken there) [s] (0.05 .. 60) -->
  <real_rest_s>1</real_rest_s>
  <!-- flow=on: PMW3901 counts per radian of flow the real-flight flow model uses [counts/rad] (1 .. 10000) -->
  <real_flow_counts_per_rad>488.3</real_flow_counts_per_rad>
  <!-- estimator=crazyflie: upstream's filter as built for a quadrotor (in the air quadIsFlying: thrust along body z only) or with CONFIG_ESTIMATOR_KALMAN_GENERAL_PURPOSE (a tracker: the whole accelerometer, attitude reversion, procNoiseAcc_z 0.5) (quadrotor | general_purpose) -->
  <real_cf_build>quadrotor</real_cf_build>
  <!-- ===== Adversary and peer defences (issue 24, src/adversary/, docs/security.md): off by default ===== -->
  <!-- attack on the inter-agent exchange (docs/security.md): liar: false position/covariance; replay: old frames resent; forge: frames without the key; range_offset: ranges lengthened/shortened; jam: exchanges dropped (off | liar | replay | forge | range_offset | jam) -->
  <adversary>off</adversary>
  <!-- comma-separated agent ids: the liars (liar), the agents whose links are attacked (range_offset, jam), or whose frames are replayed/forged (replay, forge); at least one, not all; unused while adversary=off -->
  <adversary_agents></adversary_agents>
  <!-- liar/forge: false position offset along adversary_angle_deg; range_offset: added to every attacked range [m] (-10000 .. 10000) -->
  <adversary_offset_m>5</adversary_offset_m>
  <!-- liar/forge: claimed position variance per axis (no correlation); 0 = the liar's true covariance (forge: 1e-4) [m^2] (0 .. 10000) -->
  <adversary_var_m2>0</adversary_var_m2>
  <!-- direction of the false position offset (0 = +x) [deg] (-360 .. 360) -->
  <adversary_angle_deg>0</adversary_angle_deg>
  <!-- liar: the false offset grows by this per second after adversary_start_s (a drifting liar) [m/s] (-100 .. 100) -->
  <adversary_drift_mps>0</adversary_drift_mps>
  <!-- simulated time the attack starts; before the end of the run [s] (0 .. 1e+06) -->
  <adversary_start_s>0</adversary_start_s>
  <!-- jam: probability that an exchange with an attacked agent is lost (0 .. 1) -->
  <adversary_jam_loss>0.5</adversary_jam_loss>
  <!-- replay/forge: injected frames per second per victim [Hz] (0 .. 1000) -->
  <adversary_rate_hz>10</adversary_rate_hz>
  <!-- replay: age of the frames resent [s] (0 .. 10000) -->
  <adversary_delay_s>2</adversary_delay_s>
  <!-- on: every v1 peer frame carries a frame counter and a SipHash-2-4 tag under the swarm key (firmware/include/uwb_auth.h); forged and replayed frames are dropped and counted; off: the CRC only (the drone before issue 24) (on | off) -->
  <peer_auth>on</peer_auth>
  <!-- on: per-peer windowed innovation test; a peer whose ranges fail is excluded (not fused, still tested) and readmitted when they pass (off | on) -->
  <peer_check>off</peer_check>
  <!-- peer_check: ranges of one peer in the test window (1 .. 1000) -->
  <peer_check_window>5</peer_check_window>
  <!-- peer_check: fixed excludes a peer when its window's NIS sum exceeds peer_check_window times peer_check_nis; chi2 tests a window of k ranges against the chi-square(k) quantile of the false-alarm probability peer_check_false_per_h allows, on NIS divided by the agent's over-confidence (the mean NIS in its other peers' windows, at least 1): derived, but it excludes honest peers here (docs/security.md) (fixed | chi2) -->
  <peer_check_rule>fixed</peer_check_rule>
  <!-- peer_check_rule=chi2: expected false exclusions per agent and hour of flight; the false-alarm probability per test is this / (3600 s/h x 2 x ranging_hz), the tests an agent makes as requester and responder [1/h] (1e-09 .. 1000) -->
  <peer_check_false_per_h>0.001</peer_check_false_per_h>
  <!-- peer_check_rule=fixed: exclude a peer when the NIS sum of its window exceeds peer_check_window times this (0.1 .. 1e+06) -->
  <peer_check_nis>20</peer_check_nis>
  <!-- peer_check: an excluded peer keeps every this-th of its ranging turns (probes that can readmit it); the others go to the next peer (1 .. 1000000) -->
  <peer_check_probe>4</peer_check_probe>
  <!-- channel=fitted: the placement laws of scripts/channel/fit_persistent.py; a blocked link's error is then a bias per (link, obstacle), smooth in the tag's position (err_link_bias_corr_m), plus noise and the clustered gross errors; empty = the pooled laws of channel_file -->
  <channel_placement_file></channel_placement_file>
</parameters>
