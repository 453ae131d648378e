<?xml version="1.0"?>
<!-- Real flights (issue 19; docs/real_flights.md): the agent EKF's settings for ./swarmulator --real-flight DIR
     and --twin DIR, chosen once from the two UTIL flights (Zhao, Goudar, Qiao, Schoellig, IJRR 2024) and the
     same for both (docs/real_flights.md, "Settings"). Preferences not given here take the defaults.
       ./swarmulator --conf conf/real_flights.xml --real-flight FLIGHT [--set real_height_m=1.5] --summary S.json -->
<parameters>
  <!-- prediction at 250 Hz from the ~1 kHz IMU (4 samples per step) -->
  <ekf_hz>250</ekf_hz>
  <!-- the real accelerometer with motors running: vibration and the attitude filter's gravity leak,
       per 1 kHz sample; the model term covers the attitude error that a mean over 4 samples does not -->
  <ekf_accel_noise_sigma_mps2>2</ekf_accel_noise_sigma_mps2>
  <ekf_accel_model_mps2>1</ekf_accel_model_mps2>
  <!-- the world-frame bias (accelerometer bias plus the tilt error's gravity leak) wanders in flight -->
  <ekf_accel_bias_sigma_mps2>0.1</ekf_accel_bias_sigma_mps2>
  <ekf_bias_walk_mps2_sqrt_s>0.05</ekf_bias_walk_mps2_sqrt_s>
  <!-- the airborne TDOA residuals' MAD-sigma of both flights (0.164, 0.227 m), rounded up for their tails -->
  <ekf_sigma_tdoa_m>0.25</ekf_sigma_tdoa_m>
  <!-- Huber down-weighting beyond 1.345 sigma, rejection beyond 5 sigma of S -->
  <robust>huber</robust>
  <!-- the twin's generator: the same Gaussian TDOA sigma (errors off) and the accelerometer of SPEC 3.4 -->
  <sigma_tdoa_m>0.25</sigma_tdoa_m>
</parameters>
