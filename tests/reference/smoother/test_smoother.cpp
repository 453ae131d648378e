// The batch MAP smoother (SPEC 5.3, src/reference/smoother/): on a linear-Gaussian problem it is the
// textbook RTS smoother (written out densely here, its own way); on a nonlinear one (TDOA and ranges)
// it reaches a minimum of the MAP cost (computed here independently, in the process-noise variables);
// beside a run it changes no bit of the scheme's results, gives the same numbers in every engine, is
// consistent over seeds and beats the causal joint filter (the oracle) on average.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "io/summary.h"
#include "reference/smoother/smoother.h"
#include "test_util.h"
#include "uwbsim/error.h"

namespace uwbsim {
namespace {

constexpr int kB = SmootherProblem::kB;

Eigen::MatrixXd F_of(int n, const std::vector<SmootherStep>& steps, size_t e) {
  Eigen::MatrixXd F = Eigen::MatrixXd::Identity(kB * n, kB * n);
  for (int i = 0; i < n; ++i) {
    const double dt = steps[e * n + i].dt_s, c = 0.5 * dt * dt;
    for (int a = 0; a < 2; ++a) {
      F(kB * i + a, kB * i + 2 + a) = dt;
      F(kB * i + a, kB * i + 4 + a) = -c;
      F(kB * i + 2 + a, kB * i + 4 + a) = -dt;
    }
  }
  return F;
}

Eigen::VectorXd g_of(int n, const std::vector<SmootherStep>& steps, size_t e) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(kB * n);
  for (int i = 0; i < n; ++i) {
    const SmootherStep& st = steps[e * n + i];
    const double dt = st.dt_s, c = 0.5 * dt * dt;
    g(kB * i) = c * st.ax_mps2;
    g(kB * i + 1) = c * st.ay_mps2;
    g(kB * i + 2) = dt * st.ax_mps2;
    g(kB * i + 3) = dt * st.ay_mps2;
  }
  return g;
}

Eigen::MatrixXd Q_of(int n, const EkfNoise& q, const std::vector<SmootherStep>& steps, size_t e) {
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(kB * n, kB * n);
  for (int i = 0; i < n; ++i) {
    const double dt = steps[e * n + i].dt_s, c = 0.5 * dt * dt, sa2 = q.accel_var_per_step_mps2_2;
    for (int a = 0; a < 2; ++a) {
      const int p = kB * i + a, v = p + 2, b = p + 4;
      Q(p, p) = sa2 * c * c;
      Q(p, v) = Q(v, p) = sa2 * c * dt;
      Q(v, v) = sa2 * dt * dt;
      Q(b, b) = q.bias_walk_var_per_s * dt;
    }
  }
  return Q;
}

// A problem with its truth: n agents over T ticks of 4 ms, truth drawn from the model itself.
struct Case {
  SmootherProblem p;
  std::vector<Eigen::VectorXd> truth;  // per tick
};

Case make_case(int n, size_t T, uint64_t seed, bool linear) {
  Case c;
  SmootherProblem& p = c.p;
  p.agents = n;
  p.q.accel_var_per_step_mps2_2 = 0.05 * 0.05;
  p.q.bias_walk_var_per_s = 0.002 * 0.002;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(kB * n);
  for (int i = 0; i < n; ++i) {
    x(kB * i) = 1.5 * i - 1.0;
    x(kB * i + 1) = 0.7 * i;
    x(kB * i + 2) = 0.3;
    x(kB * i + 3) = -0.2 * i;
    x(kB * i + 4) = 0.01 * N(rng);
    x(kB * i + 5) = 0.01 * N(rng);
    const double s[3] = {0.3, 0.1, 0.01};
    for (int k = 0; k < 3; ++k) p.sigma0.push_back(s[k]);
  }
  for (int r = 0; r < kB * n; ++r) p.x0.push_back(x(r) + p.sigma0[3 * (r / kB) + (r % kB) / 2] * N(rng));
  const double anchors[4][2] = {{-4, -4}, {4, -4}, {4, 4}, {-4, 4}};
  for (size_t e = 0; e < T; ++e) {
    for (int i = 0; i < n; ++i) {
      SmootherStep st;
      if (e > 0) st = {0.4 * std::sin(0.01 * e + i), 0.3 * std::cos(0.013 * e), 0.004};
      p.steps.push_back(st);
    }
    if (e > 0) {  // the truth follows the model with its noise (white acceleration, bias walk)
      const Eigen::MatrixXd Q = Q_of(n, p.q, p.steps, e);
      x = F_of(n, p.steps, e) * x + g_of(n, p.steps, e);
      for (int i = 0; i < n; ++i) {
        const double dt = 0.004, c = 0.5 * dt * dt;
        for (int a = 0; a < 2; ++a) {
          const double w = std::sqrt(p.q.accel_var_per_step_mps2_2) * N(rng);
          x(kB * i + a) += c * w;
          x(kB * i + 2 + a) += dt * w;
          x(kB * i + 4 + a) += std::sqrt(Q(kB * i + 4 + a, kB * i + 4 + a)) * N(rng);
        }
      }
    }
    c.truth.push_back(x);
    for (int i = 0; i < n; ++i) {
      SmootherMeasurement m;
      if (linear) {
        if ((e + i) % 5 == 0) {  // a position coordinate
          m.kind = SmootherMeasurement::Kind::kLinear;
          m.agent = i;
          m.a[(e / 5) % 2] = 1.0;
          m.r = 0.2 * 0.2;
          m.z = x(kB * i + (e / 5) % 2) + 0.2 * N(rng);
          p.meas.push_back(m);
        }
        if (n > 1 && e % 7 == 0) {  // a relative coordinate to the next agent (couples the blocks)
          SmootherMeasurement r;
          r.kind = SmootherMeasurement::Kind::kLinear;
          r.agent = i;
          r.peer = (i + 1) % n;
          r.a[0] = 1.0;
          r.b[0] = -1.0;
          r.a[3] = 0.5;
          r.r = 0.1 * 0.1;
          r.z = x(kB * i) - x(kB * r.peer) + 0.5 * x(kB * i + 3) + 0.1 * N(rng);
          p.meas.push_back(r);
        }
      } else {
        if (i < n - 1 && (e + i) % 5 == 0) {  // TDOA for all but the last agent, which only ranges
          const int ai = static_cast<int>((e / 5) % 4), aj = (ai + 1 + i) % 4;
          m.kind = SmootherMeasurement::Kind::kTdoa;
          m.agent = i;
          m.a[0] = anchors[ai][0];
          m.a[1] = anchors[ai][1];
          m.a[2] = anchors[aj][0];
          m.a[3] = anchors[aj][1];
          m.r = 0.2 * 0.2;
          m.z = std::hypot(x(kB * i) - m.a[2], x(kB * i + 1) - m.a[3]) - std::hypot(x(kB * i) - m.a[0], x(kB * i + 1) - m.a[1]) +
                0.2 * N(rng);
          p.meas.push_back(m);
        }
        if (e % 10 == 3) {  // a range to the next agent
          m = SmootherMeasurement{};
          m.kind = SmootherMeasurement::Kind::kRange;
          m.agent = i;
          m.peer = (i + 1) % n;
          m.r = 0.15 * 0.15;
          m.z = std::hypot(x(kB * i) - x(kB * m.peer), x(kB * i + 1) - x(kB * m.peer + 1)) + 0.15 * N(rng);
          p.meas.push_back(m);
        }
      }
    }
    p.end_tick(e % 3 == 0);
  }
  return c;
}

// The textbook RTS smoother on the joint state, densely (the inverse of the predicted covariance).
void dense_rts(const SmootherProblem& p, std::vector<Eigen::VectorXd>& xs, std::vector<Eigen::MatrixXd>& Ps) {
  const int n = p.agents, m = kB * n;
  const size_t T = p.ticks();
  Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(p.x0.data(), m);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(m, m);
  for (int r = 0; r < m; ++r) P(r, r) = std::pow(p.sigma0[3 * (r / kB) + (r % kB) / 2], 2);
  std::vector<Eigen::VectorXd> xp(T), xf(T);
  std::vector<Eigen::MatrixXd> Pp(T), Pf(T);
  for (size_t e = 0; e < T; ++e) {
    if (e > 0) {
      const Eigen::MatrixXd F = F_of(n, p.steps, e);
      x = F * x + g_of(n, p.steps, e);
      P = F * P * F.transpose() + Q_of(n, p.q, p.steps, e);
    }
    xp[e] = x;
    Pp[e] = P;
    for (uint32_t k = p.first[e]; k < p.first[e + 1]; ++k) {
      const SmootherMeasurement& me = p.meas[k];
      Eigen::RowVectorXd H = Eigen::RowVectorXd::Zero(m);
      for (int c = 0; c < kB; ++c) H(kB * me.agent + c) += me.a[c];
      if (me.peer >= 0)
        for (int c = 0; c < kB; ++c) H(kB * me.peer + c) += me.b[c];
      const double s = (H * P * H.transpose())(0, 0) + me.r;
      const Eigen::VectorXd K = P * H.transpose() / s;
      x += K * (me.z - (H * x)(0, 0));
      P = P - K * H * P;
      P = 0.5 * (P + P.transpose());
    }
    xf[e] = x;
    Pf[e] = P;
  }
  xs.assign(T, Eigen::VectorXd());
  Ps.assign(T, Eigen::MatrixXd());
  xs[T - 1] = xf[T - 1];
  Ps[T - 1] = Pf[T - 1];
  for (size_t e = T - 1; e-- > 0;) {
    const Eigen::MatrixXd F = F_of(n, p.steps, e + 1);
    const Eigen::MatrixXd G = Pf[e] * F.transpose() * Pp[e + 1].inverse();
    xs[e] = xf[e] + G * (xs[e + 1] - xp[e + 1]);
    Ps[e] = Pf[e] + G * (Ps[e + 1] - Pp[e + 1]) * G.transpose();
  }
}

TEST(Smoother, LinearGaussianEqualsTheRtsSmoother) {
  for (int n : {1, 3}) {
    const Case c = make_case(n, 400, 7 + n, true);
    const SmootherSolution s = smooth(c.p);
    std::vector<Eigen::VectorXd> xs;
    std::vector<Eigen::MatrixXd> Ps;
    dense_rts(c.p, xs, Ps);
    EXPECT_TRUE(s.converged);
    EXPECT_LE(s.iterations, 2) << "a linear problem: the first Gauss-Newton step lands on the optimum";
    const int m = kB * n;
    size_t cov = 0;
    double worst_x = 0, worst_p = 0;
    for (size_t e = 0; e < c.p.ticks(); ++e) {
      for (int r = 0; r < m; ++r) worst_x = std::max(worst_x, std::abs(s.x[e * m + r] - xs[e](r)));
      if (!c.p.covariance_tick[e]) continue;
      for (int i = 0; i < n; ++i) {
        const double* pc = &s.pos_cov[(cov * n + i) * 3];
        worst_p = std::max({worst_p, std::abs(pc[0] - Ps[e](kB * i, kB * i)), std::abs(pc[1] - Ps[e](kB * i + 1, kB * i)),
                            std::abs(pc[2] - Ps[e](kB * i + 1, kB * i + 1))});
      }
      ++cov;
    }
    EXPECT_LT(worst_x, 1e-9) << "n = " << n;
    EXPECT_LT(worst_p, 1e-9) << "n = " << n;
    EXPECT_EQ(s.dropped, 0);
  }
}

// The MAP cost computed independently: the prior, the process noise recovered from the trajectory
// (white acceleration from the velocity step, which must also explain the position step; bias walk),
// the measurements. `feasible_err` gets the largest position step the noise cannot explain.
double map_cost(const SmootherProblem& p, const std::vector<Eigen::VectorXd>& X, double& feasible_err) {
  const int n = p.agents;
  double J = 0;
  for (int r = 0; r < kB * n; ++r) J += std::pow(X[0](r) - p.x0[r], 2) / std::pow(p.sigma0[3 * (r / kB) + (r % kB) / 2], 2);
  feasible_err = 0;
  for (size_t e = 1; e < p.ticks(); ++e) {
    const Eigen::VectorXd w = X[e] - (F_of(n, p.steps, e) * X[e - 1] + g_of(n, p.steps, e));
    for (int i = 0; i < n; ++i) {
      const double dt = p.steps[e * n + i].dt_s, c = 0.5 * dt * dt;
      for (int a = 0; a < 2; ++a) {
        const double acc = w(kB * i + 2 + a) / dt;
        feasible_err = std::max(feasible_err, std::abs(w(kB * i + a) - c * acc));
        J += acc * acc / p.q.accel_var_per_step_mps2_2 + std::pow(w(kB * i + 4 + a), 2) / (p.q.bias_walk_var_per_s * dt);
      }
    }
  }
  for (size_t e = 0; e < p.ticks(); ++e)
    for (uint32_t k = p.first[e]; k < p.first[e + 1]; ++k) {
      const SmootherMeasurement& me = p.meas[k];
      const Eigen::VectorXd& x = X[e];
      const double px = x(kB * me.agent), py = x(kB * me.agent + 1);
      double h = 0;
      if (me.kind == SmootherMeasurement::Kind::kTdoa)
        h = std::hypot(px - me.a[2], py - me.a[3]) - std::hypot(px - me.a[0], py - me.a[1]);
      else
        h = std::hypot(px - x(kB * me.peer), py - x(kB * me.peer + 1));
      J += (me.z - h) * (me.z - h) / me.r;
    }
  return 0.5 * J;
}

TEST(Smoother, NonlinearReachesTheMinimumOfTheMapCost) {
  const int n = 3;
  const Case c = make_case(n, 500, 11, false);
  const SmootherSolution s = smooth(c.p);
  ASSERT_TRUE(s.converged);
  EXPECT_GE(s.iterations, 1);
  EXPECT_LT(s.cost, s.cost_eks) << "Gauss-Newton improves on the extended smoother";
  const int m = kB * n;
  const size_t T = c.p.ticks();
  std::vector<Eigen::VectorXd> X(T);
  for (size_t e = 0; e < T; ++e) X[e] = Eigen::Map<const Eigen::VectorXd>(&s.x[e * m], m);
  double feas = 0;
  const double J0 = map_cost(c.p, X, feas);
  EXPECT_LT(feas, 1e-9) << "the smoothed trajectory is one the process noise can produce";
  EXPECT_NEAR(J0, s.cost, 1e-6 * J0) << "the smoother's own J is the MAP cost";
  // Along random feasible directions (unit = one sigma of each noise), J has its minimum at t = 0.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int d = 0; d < 6; ++d) {
    std::vector<Eigen::VectorXd> D(T);
    D[0] = Eigen::VectorXd(m);
    for (int r = 0; r < m; ++r) D[0](r) = c.p.sigma0[3 * (r / kB) + (r % kB) / 2] * N(rng);
    for (size_t e = 1; e < T; ++e) {
      D[e] = F_of(n, c.p.steps, e) * D[e - 1];
      for (int i = 0; i < n; ++i)
        for (int a = 0; a < 2; ++a) {
          const double dt = 0.004, w = std::sqrt(c.p.q.accel_var_per_step_mps2_2) * N(rng);
          D[e](kB * i + a) += 0.5 * dt * dt * w;
          D[e](kB * i + 2 + a) += dt * w;
          D[e](kB * i + 4 + a) += std::sqrt(c.p.q.bias_walk_var_per_s * dt) * N(rng);
        }
    }
    const double t = 1e-2;
    auto at = [&](double u) {
      std::vector<Eigen::VectorXd> Y(T);
      for (size_t e = 0; e < T; ++e) Y[e] = X[e] + u * D[e];
      double f = 0;
      return map_cost(c.p, Y, f);
    };
    const double jp = at(t), jm = at(-t);
    const double d1 = (jp - jm) / (2 * t), d2 = (jp + jm - 2 * J0) / (t * t);
    ASSERT_GT(d2, 0.0);
    EXPECT_LT(std::abs(d1 / d2), 1e-4) << "the minimum along direction " << d << " is at t = " << -d1 / d2;
  }
}

TEST(Smoother, ExtrapolationKeepsTheMinimumAndAddsNoPasses) {
  // Gauss-Newton converges linearly here (9-19 plain passes: an agent with ranges only, weakly tied):
  // with the extended steps allowed (Aitken, smoother.cpp) the smoother must land on the same minimum
  // as the plain iteration in no more passes. (In these small cases the steps are not parallel enough
  // for an extension to be tried; the n = 32 range-limited runs of docs/results.md are where it fires.)
  int passes_on = 0, passes_off = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const Case c = make_case(3, 500, seed, false);
    SmootherOptions off;
    off.extrapolate_max_ratio = 0;
    off.max_iterations = 200;
    SmootherOptions on = off;
    on.extrapolate_max_ratio = 0.95;
    const SmootherSolution a = smooth(c.p, off), b = smooth(c.p, on);
    ASSERT_TRUE(a.converged) << "seed " << seed;
    ASSERT_TRUE(b.converged) << "seed " << seed;
    EXPECT_EQ(a.extrapolations, 0);
    EXPECT_LE(b.cost, a.cost * (1 + 1e-12)) << "seed " << seed;
    double moved = 0;
    for (size_t k = 0; k < a.x.size(); k += kB) moved = std::max({moved, std::abs(a.x[k] - b.x[k]), std::abs(a.x[k + 1] - b.x[k + 1])});
    EXPECT_LT(moved, 1e-5) << "seed " << seed;
    passes_on += b.iterations;
    passes_off += a.iterations;
  }
  EXPECT_LE(passes_on, passes_off);
}

TEST(Smoother, BesideARunItChangesNoBitAndTheSummaryCarriesIt) {
  const RunResult off = test::run(test::params({"agents=2", "duration_s=8", "oracle=on"}));
  const RunResult on = test::run(test::params({"agents=2", "duration_s=8", "oracle=on", "reference=smoother"}));
  EXPECT_EQ(on.trace_hash, off.trace_hash);
  EXPECT_EQ(on.rmse_m, off.rmse_m);
  EXPECT_EQ(on.oracle_rmse_m, off.oracle_rmse_m) << "the oracle reads the same records";
  EXPECT_FALSE(off.smoother);
  ASSERT_TRUE(on.smoother);
  EXPECT_TRUE(on.smoother_converged);
  EXPECT_GT(on.smoother_rmse_m, 0.0);
  EXPECT_GT(on.smoother_nees, 0.0);
  EXPECT_EQ(on.smoother_dropped, 0);
  const std::string js = summary_json(on);
  size_t count = 0;
  for (size_t p = js.find("\"smoother_nees\""); p != std::string::npos; p = js.find("\"smoother_nees\"", p + 1)) ++count;
  EXPECT_EQ(count, 3u) << "swarm and both agents";
  EXPECT_EQ(summary_json(off).find("smoother"), std::string::npos);
  // Without the oracle the smoother still gets the records.
  const RunResult alone = test::run(test::params({"agents=2", "duration_s=8", "reference=smoother"}));
  EXPECT_FALSE(alone.oracle);
  EXPECT_EQ(alone.smoother_rmse_m, on.smoother_rmse_m);
  EXPECT_EQ(alone.smoother_nees, on.smoother_nees);
}

TEST(Smoother, SameNumbersInEveryEngine) {
  Params a = test::params({"agents=3", "scheme=cu", "duration_s=6", "reference=smoother", "engine=serial"});
  Params b = a;
  b.engine = "pool";
  b.threads = 2;
  Params c = a;
  c.engine = "threads";
  const RunResult ra = test::run(a), rb = test::run(b), rc = test::run(c);
  EXPECT_EQ(ra.smoother_rmse_m, rb.smoother_rmse_m);
  EXPECT_EQ(ra.smoother_nees, rb.smoother_nees);
  EXPECT_EQ(ra.smoother_rmse_m, rc.smoother_rmse_m);
  EXPECT_EQ(ra.smoother_nees, rc.smoother_nees);
  for (size_t i = 0; i < ra.per_agent.size(); ++i) EXPECT_EQ(ra.per_agent[i].smoother_rmse_m, rb.per_agent[i].smoother_rmse_m);
}

TEST(Smoother, OverSeedsConsistentAndNotWorseThanTheJointFilter) {
  // Two agents, limited coverage, 10 Hz, 20 s (into the no-coverage zone and out): the smoother's mean
  // NEES in the chi-square band of M runs, and its mean RMSE at most the oracle's (the causal optimum).
  const int M = 12;
  double nees = 0, rmse_s = 0, rmse_o = 0;
  for (int seed = 1; seed <= M; ++seed) {
    Params p = test::params({"agents=2", "duration_s=20", "oracle=on", "reference=smoother"});
    p.seed = static_cast<uint64_t>(seed);
    const RunResult r = test::run(p);
    ASSERT_TRUE(r.smoother_converged) << "seed " << seed;
    nees += r.smoother_nees / M;
    rmse_s += r.smoother_rmse_m / M;
    rmse_o += r.oracle_rmse_m / M;
  }
  // chi2(0.025, 24) / 12 and chi2(0.975, 24) / 12
  EXPECT_GT(nees, 12.401 / M);
  EXPECT_LT(nees, 39.364 / M);
  EXPECT_LT(rmse_s, rmse_o);
}

TEST(Smoother, BadPreferencesAreInputErrors) {
  Params p = test::params();
  EXPECT_THROW(apply_override(p, "reference=maybe", "test"), InputError);
  EXPECT_THROW(test::run(test::params({"reference=smoother", "flow=on"})), InputError);
  EXPECT_THROW(test::run(test::params({"reference=smoother", "smoother_nees_hz=7"})), InputError);
}

}  // namespace
}  // namespace uwbsim
