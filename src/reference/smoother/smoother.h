// The full-information reference (SPEC 5.3): the batch maximum a-posteriori estimate of every
// agent's trajectory from all of a run's measurements, by Gauss-Newton in Kalman-smoother form.
//
// The problem: the prior x_0 ~ N(x0, P0) (the agents' own initial draws), the accelerometer process
// model of SPEC 4 (x_e = F_e x_{e-1} + g_e + w_e, w_e ~ N(0, Q_e), the filters' EkfNoise), and every
// scalar measurement z = h(x_e) + n, n ~ N(0, r) (TDOA, TWR between two agents, or a linear row).
// The MAP minimises J = |x_0 - x0|^2_{P0^-1} / 2 + sum |w_e|^2_{Q_e^-1} / 2 + sum (z - h(x))^2 / (2 r).
//
// Why this form (docs/results.md, "The smoother"): Q_e is singular at every tick (one white
// acceleration per axis drives position and velocity; the bias is constant when its walk is 0), so
// the batch normal equations in the states, which weight each step by Q_e^-1, do not exist, and the
// whole run's states (6 n per tick at 250 Hz) would not fit a sparse factorisation's fill at n = 32.
// Bell (1994, "The iterated Kalman smoother as a Gauss-Newton method", SIAM J. Optim.) shows that one
// Kalman filter + smoother pass on the model linearised about a trajectory is exactly the
// Gauss-Newton step of J from it; the filter and the smoother are the linear solver of the step's
// block-tridiagonal normal equations, needing P0 and Q only, never their inverses. We run:
//   pass 0: the EKF + smoother (linearised at the running estimate: an extended Kalman smoother);
//   pass k: the linear filter + smoother about pass k-1's trajectory, with a backtracking line search
//           on J (damped Gauss-Newton, so J never increases) and, where two full steps in a row are
//           parallel and shrink by a steady ratio rho (GN's linear convergence along a weakly observed
//           direction), the step extended to 1 / (1 - rho) when J is lower there (Aitken); until the
//           largest position step of a full Gauss-Newton step is below step_tol_m, or max_iterations;
//   last:   one more pass about the final trajectory for the covariance (the Laplace approximation:
//           the inverse of J's Gauss-Newton Hessian there), whose 2x2 position marginals give NEES.
// The smoother is the modified Bryson-Frazier form (Bierman 1973): a backward adjoint lambda over the
// stored gains, x_s = x - P lambda; the smoothed mean is swept forward from the smoothed process
// noise w_e = -Q_e lambda_e, so no covariance is stored per tick; the covariance's adjoint Lambda
// (P_s = P - P Lambda P) runs in the last pass only, read at the covariance ticks.
// Cost per pass: the joint filter's (JointCovariance: O(m^2) per scalar update, m = 6 n), plus the
// gains stored for the backward pass (m doubles per measurement).
#pragma once
#include <cstdint>
#include <vector>

#include "uwbsim/ekf.h"

namespace uwbsim {

/// One agent's prediction at one tick: the mean accelerometer reading over dt_s (dt_s = 0: none).
struct SmootherStep {
  double ax_mps2 = 0, ay_mps2 = 0, dt_s = 0;
};

/// One scalar measurement of the states at its tick.
struct SmootherMeasurement {
  enum class Kind : uint8_t {
    kTdoa,    // z = |p - a_j| - |p - a_i| (mm_tdoa); a = {a_i x, a_i y, a_j x, a_j y}
    kRange,   // z = |p_agent - p_peer| (mm_twr with the peer's state as the anchor, both blocks)
    kLinear,  // z = a . x_agent + b . x_peer (b only when peer >= 0; both over [px, py, vx, vy, bx, by])
  };
  Kind kind = Kind::kTdoa;
  int agent = 0, peer = -1;
  double a[6] = {0, 0, 0, 0, 0, 0};
  double b[6] = {0, 0, 0, 0, 0, 0};
  double z = 0, r = 0;  // value and noise variance
};

/// A whole run's estimation problem (kept from the tape by SmootherReference, or built by a test).
struct SmootherProblem {
  static constexpr int kB = Ekf::kN;  // states per agent
  int agents = 0;
  std::vector<double> x0;      // kB * agents: the prior mean
  std::vector<double> sigma0;  // 3 * agents: the prior's sigma of position, velocity, bias (diagonal P0)
  EkfNoise q{};
  std::vector<SmootherStep> steps;         // ticks x agents
  std::vector<uint32_t> first{0};          // tick e's measurements are meas[first[e], first[e + 1])
  std::vector<SmootherMeasurement> meas;
  std::vector<uint8_t> covariance_tick;    // per tick: 1 = the smoothed position covariance is wanted

  size_t ticks() const { return first.size() - 1; }
  /// Appends a tick (its agents' steps and measurements are pushed before the next end_tick).
  void end_tick(bool want_covariance) {
    first.push_back(static_cast<uint32_t>(meas.size()));
    covariance_tick.push_back(want_covariance ? 1 : 0);
  }
};

struct SmootherOptions {
  int max_iterations = 50;   // Gauss-Newton passes after the extended smoother
  double step_tol_m = 1e-6;  // converged when no position moves more than this in a step
  // Aitken's extrapolation of a steady linear convergence (smoother.cpp) up to this step ratio; 0 = off.
  double extrapolate_max_ratio = 0.95;
};

struct SmootherSolution {
  std::vector<double> x;        // ticks x (kB * agents): the smoothed states after each tick's measurements
  std::vector<double> pos_cov;  // per covariance tick, per agent: pxx, pxy, pyy of the smoothed marginal
  double cost = 0;              // J at x
  double cost_eks = 0;          // J at the extended smoother's trajectory (pass 0)
  double last_step_m = 0;       // largest position change of the last accepted step
  int iterations = 0;           // Gauss-Newton passes run (pass 0 and the covariance pass not counted)
  int extrapolations = 0;       // of them, steps extended by Aitken's extrapolation
  bool converged = false;
  int64_t dropped = 0;          // measurements whose model was undefined at the final linearisation (not fused)
};

/// Solves the MAP problem (deterministic: a fixed order of floating-point operations).
SmootherSolution smooth(const SmootherProblem& p, const SmootherOptions& o = {});

}  // namespace uwbsim
