// Gauss-Newton MAP smoother in Kalman form (SPEC 5.3; the derivation is in smoother.h).
#include "smoother.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "../../estimator/central_ekf.h"
#include "uwbsim/measurement.h"

namespace uwbsim {
namespace {

constexpr int kB = SmootherProblem::kB;

// One fused scalar update of a pass: its row (at most 2 kB non-zero entries), S = H P H^T + r and the
// innovation of the linearised model; its gain is stored apart. nh = 0: not fused (model undefined).
struct Update {
  int c[2 * kB] = {};
  double h[2 * kB] = {};
  int nh = 0;
  double s = 0, nu = 0;
};

struct Pass {
  std::vector<Update> upd;   // one per measurement
  std::vector<double> gain;  // m per measurement
  std::vector<double> ppos;  // covariance pass: per covariance tick, rows 6i and 6i+1 of P for every agent i
  int64_t dropped = 0;
};

Ekf::Vec block_at(const double* x, int agent) { return Eigen::Map<const Ekf::Vec>(x + kB * agent); }

// Measurement `me` linearised at the joint state xl: its row and inn = z - h(xl); false where undefined.
bool linearise(const SmootherMeasurement& me, const double* xl, JointRow& row, double& inn) {
  row.clear();
  const Ekf::Vec xi = block_at(xl, me.agent);
  switch (me.kind) {
    case SmootherMeasurement::Kind::kTdoa: {
      const auto m = mm_tdoa(xi, me.a[0], me.a[1], me.a[2], me.a[3], me.z, 1.0);
      if (!m) return false;
      row.add_block(me.agent, m->H);
      inn = m->innovation;
      return true;
    }
    case SmootherMeasurement::Kind::kRange: {
      if (me.agent == me.peer) return false;
      const auto m = mm_twr(xi, xl[kB * me.peer], xl[kB * me.peer + 1], me.z, me.r);
      if (!m) return false;
      // H_i = u^T, H_j = -u^T (SPEC 5.1), entries in increasing index order.
      if (me.agent < me.peer) {
        row.add_block(me.agent, m->H);
        row.add_block(me.peer, m->H, -1.0);
      } else {
        row.add_block(me.peer, m->H, -1.0);
        row.add_block(me.agent, m->H);
      }
      inn = m->innovation;
      return true;
    }
    case SmootherMeasurement::Kind::kLinear: {
      Ekf::Row A, Bp;
      for (int c = 0; c < kB; ++c) {
        A(c) = me.a[c];
        Bp(c) = me.b[c];
      }
      inn = me.z - A.dot(xi);
      if (me.peer < 0 || me.peer == me.agent) {
        row.add_block(me.agent, A);
        return true;
      }
      inn -= Bp.dot(block_at(xl, me.peer));
      if (me.peer < me.agent) row.add_block(me.peer, Bp);
      row.add_block(me.agent, A);
      if (me.peer > me.agent) row.add_block(me.peer, Bp);
      return true;
    }
  }
  return false;
}

// The residual z - h(x) of measurement `me` at the joint state x (0 where the model is undefined).
double residual(const SmootherMeasurement& me, const double* x) {
  JointRow row;
  double inn = 0;
  return linearise(me, x, row, inn) ? inn : 0.0;
}

// p += v dt + c (a - b), v += (a - b) dt (Ekf::predict's mean, exact for a constant input over dt).
void predict_mean(double* xi, const SmootherStep& st) {
  const double dt = st.dt_s, c = 0.5 * dt * dt;
  const double ux = st.ax_mps2 - xi[4], uy = st.ay_mps2 - xi[5];
  xi[0] += xi[2] * dt + c * ux;
  xi[1] += xi[3] * dt + c * uy;
  xi[2] += ux * dt;
  xi[3] += uy * dt;
}

struct StepNoise {
  double pp, pv, vv, bb;  // Q per axis (Ekf::predict): white acceleration held over dt, bias walk
};
StepNoise step_noise(const EkfNoise& q, double dt) {
  const double sa2 = q.accel_var_per_step_mps2_2, c = 0.5 * dt * dt;
  return {sa2 * c * c, sa2 * c * dt, sa2 * dt * dt, q.bias_walk_var_per_s * dt};
}

// One filter pass over the problem, linearised about xbar (ticks x m) or, when xbar is null, at the
// running estimate (the EKF). Keeps what the backward pass needs.
void forward(const SmootherProblem& p, const double* xbar, bool covariance, Pass& out) {
  const int n = p.agents, m = kB * n;
  const size_t T = p.ticks();
  JointCovariance P(n);
  for (int i = 0; i < n; ++i) P.init_agent(i, p.sigma0[3 * i], p.sigma0[3 * i + 1], p.sigma0[3 * i + 2]);
  std::vector<double> x = p.x0;
  out.upd.assign(p.meas.size(), Update{});
  out.gain.assign(p.meas.size() * static_cast<size_t>(m), 0.0);
  out.ppos.clear();
  out.dropped = 0;
  JointRow row;
  for (size_t e = 0; e < T; ++e) {
    for (int i = 0; i < n; ++i) {
      const SmootherStep& st = p.steps[e * n + i];
      if (!(st.dt_s > 0)) continue;
      predict_mean(&x[kB * i], st);
      P.predict(i, st.dt_s, p.q);
    }
    for (uint32_t k = p.first[e]; k < p.first[e + 1]; ++k) {
      const SmootherMeasurement& me = p.meas[k];
      const double* xl = xbar ? xbar + e * m : x.data();
      double inn = 0, s = 0;
      if (!linearise(me, xl, row, inn) || !P.innovation_covariance(row, me.r, s)) {
        ++out.dropped;
        continue;
      }
      // The innovation of the model linearised at xl, at the current estimate x: z - h(xl) - H (x - xl).
      double nu = inn;
      if (xbar)
        for (const auto& [c, h] : row.entries) nu -= h * (x[c] - xl[c]);
      Update& u = out.upd[k];
      u.nh = static_cast<int>(row.entries.size());
      for (int j = 0; j < u.nh; ++j) {
        u.c[j] = row.entries[j].first;
        u.h[j] = row.entries[j].second;
      }
      u.s = s;
      u.nu = nu;
      const Eigen::VectorXd& K = P.gain();
      double* g = &out.gain[k * static_cast<size_t>(m)];
      for (int r = 0; r < m; ++r) {
        g[r] = K(r);
        x[r] += K(r) * nu;
      }
      P.joseph_update(s);
    }
    if (covariance && p.covariance_tick[e]) {
      const Eigen::MatrixXd& PP = P.P();
      for (int i = 0; i < n; ++i)
        for (int a = 0; a < 2; ++a)
          for (int c = 0; c < m; ++c) out.ppos.push_back(PP(kB * i + a, c));
    }
  }
}

// lambda <- F_i^T lambda on agent i's block, F = [[I, dt I, -c I], [0, I, -dt I], [0, 0, I]].
void adjoint_predict(double* l, double dt) {
  const double c = 0.5 * dt * dt;
  for (int a = 0; a < 2; ++a) {
    const double lp = l[a], lv = l[2 + a];
    l[2 + a] = lv + dt * lp;
    l[4 + a] -= c * lp + dt * lv;
  }
}

// Lambda <- F_i^T Lambda F_i (rows, then columns of agent i's block).
void adjoint_predict_cov(Eigen::MatrixXd& L, int i, double dt) {
  const double c = 0.5 * dt * dt;
  const int o = kB * i;
  for (int a = 0; a < 2; ++a) {
    const Eigen::RowVectorXd lp = L.row(o + a), lv = L.row(o + 2 + a);
    L.row(o + 2 + a) = lv + dt * lp;
    L.row(o + 4 + a) -= c * lp + dt * lv;
  }
  for (int a = 0; a < 2; ++a) {
    const Eigen::VectorXd lp = L.col(o + a), lv = L.col(o + 2 + a);
    L.col(o + 2 + a) = lv + dt * lp;
    L.col(o + 4 + a) -= c * lp + dt * lv;
  }
}

// The backward (adjoint) pass: lambda right after each tick's prediction (lam, ticks x m) and before the
// first tick (init), with x_s = x - P lambda at every point of the filter. With pos_cov, also the
// covariance adjoint Lambda and the smoothed position marginals at the covariance ticks.
void backward(const SmootherProblem& p, const Pass& f, std::vector<double>& lam, std::vector<double>& init,
              std::vector<double>* pos_cov) {
  const int n = p.agents, m = kB * n;
  const size_t T = p.ticks();
  Eigen::VectorXd l = Eigen::VectorXd::Zero(m);
  lam.assign(T * m, 0.0);
  Eigen::MatrixXd L;
  Eigen::VectorXd a(m);
  size_t cov_left = 0;
  if (pos_cov) {
    L = Eigen::MatrixXd::Zero(m, m);
    for (size_t e = 0; e < T; ++e) cov_left += p.covariance_tick[e];
    pos_cov->assign(cov_left * 3 * n, 0.0);
  }
  for (size_t e = T; e-- > 0;) {
    if (pos_cov && p.covariance_tick[e]) {
      // P_s = P - P Lambda P on each agent's position block; P's rows as stored by the forward pass.
      --cov_left;
      const Eigen::Map<const Eigen::MatrixXd> Pt(&f.ppos[cov_left * 2 * n * m], m, 2 * n);  // P rows as columns
      const Eigen::MatrixXd W = L * Pt;
      for (int i = 0; i < n; ++i) {
        const Eigen::Matrix2d B = Pt.middleCols<2>(2 * i).transpose() * W.middleCols<2>(2 * i);
        double* out = &(*pos_cov)[(cov_left * n + i) * 3];
        out[0] = Pt(kB * i, 2 * i) - B(0, 0);
        out[1] = Pt(kB * i + 1, 2 * i) - 0.5 * (B(0, 1) + B(1, 0));
        out[2] = Pt(kB * i + 1, 2 * i + 1) - B(1, 1);
      }
    }
    for (uint32_t k = p.first[e + 1]; k-- > p.first[e];) {
      const Update& u = f.upd[k];
      if (u.nh == 0) continue;
      const Eigen::Map<const Eigen::VectorXd> K(&f.gain[k * static_cast<size_t>(m)], m);
      if (pos_cov) {
        // Lambda <- (I - K H)^T Lambda (I - K H) + H^T H / s = Lambda - H^T a^T - a H + (K.a + 1/s) H^T H, a = Lambda K.
        a.noalias() = L * K;
        const double beta = K.dot(a) + 1.0 / u.s;
        for (int j = 0; j < u.nh; ++j) {
          L.row(u.c[j]) -= u.h[j] * a.transpose();
          L.col(u.c[j]) -= u.h[j] * a;
        }
        for (int j = 0; j < u.nh; ++j)
          for (int q = 0; q < u.nh; ++q) L(u.c[j], u.c[q]) += beta * u.h[j] * u.h[q];
      }
      // lambda <- (I - K H)^T lambda - H^T nu / s
      const double g = K.dot(l) + u.nu / u.s;
      for (int j = 0; j < u.nh; ++j) l(u.c[j]) -= u.h[j] * g;
    }
    std::copy(l.data(), l.data() + m, &lam[e * m]);
    for (int i = 0; i < n; ++i) {
      const double dt = p.steps[e * n + i].dt_s;
      if (!(dt > 0)) continue;
      adjoint_predict(l.data() + kB * i, dt);
      if (pos_cov) adjoint_predict_cov(L, i, dt);
    }
  }
  init.assign(l.data(), l.data() + m);
}

// The smoothed mean from the adjoint: x_s(start) = x0 - P0 init, then the model with the smoothed
// process noise w_e = -Q_e lambda_e (the trajectory is affine in lambda).
void sweep(const SmootherProblem& p, const std::vector<double>& lam, const std::vector<double>& init,
           std::vector<double>& xs) {
  const int n = p.agents, m = kB * n;
  const size_t T = p.ticks();
  std::vector<double> x = p.x0;
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < kB; ++c) {
      const double sg = p.sigma0[3 * i + c / 2];
      x[kB * i + c] -= sg * sg * init[kB * i + c];
    }
  xs.resize(T * m);
  for (size_t e = 0; e < T; ++e) {
    const double* l = &lam[e * m];
    for (int i = 0; i < n; ++i) {
      const SmootherStep& st = p.steps[e * n + i];
      if (!(st.dt_s > 0)) continue;
      double* xi = &x[kB * i];
      const double* li = l + kB * i;
      predict_mean(xi, st);
      const StepNoise w = step_noise(p.q, st.dt_s);
      for (int a = 0; a < 2; ++a) {
        xi[a] -= w.pp * li[a] + w.pv * li[2 + a];
        xi[2 + a] -= w.pv * li[a] + w.vv * li[2 + a];
        xi[4 + a] -= w.bb * li[4 + a];
      }
    }
    std::copy(x.begin(), x.end(), &xs[e * m]);
  }
}

// J at the trajectory xs given by (lam, init): the prior and process terms from the adjoint
// (|x_0 - x0|^2_{P0^-1} = init^T P0 init, |w|^2_{Q^+} = lambda^T Q lambda), the measurements from xs.
double cost(const SmootherProblem& p, const std::vector<double>& xs, const std::vector<double>& lam,
            const std::vector<double>& init) {
  const int n = p.agents, m = kB * n;
  double j_prior = 0, j_proc = 0, j_meas = 0;
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < kB; ++c) {
      const double sg = p.sigma0[3 * i + c / 2], li = init[kB * i + c];
      j_prior += sg * sg * li * li;
    }
  for (size_t e = 0; e < p.ticks(); ++e) {
    for (int i = 0; i < n; ++i) {
      const SmootherStep& st = p.steps[e * n + i];
      if (!(st.dt_s > 0)) continue;
      const StepNoise w = step_noise(p.q, st.dt_s);
      const double* li = &lam[e * m + kB * i];
      for (int a = 0; a < 2; ++a)
        j_proc += w.pp * li[a] * li[a] + 2 * w.pv * li[a] * li[2 + a] + w.vv * li[2 + a] * li[2 + a] +
                  w.bb * li[4 + a] * li[4 + a];
    }
    for (uint32_t k = p.first[e]; k < p.first[e + 1]; ++k) {
      const double r = residual(p.meas[k], &xs[e * m]);
      j_meas += r * r / p.meas[k].r;
    }
  }
  return 0.5 * (j_prior + j_proc + j_meas);
}

double largest_position_step(const std::vector<double>& a, const std::vector<double>& b) {
  double step = 0;
  for (size_t k = 0; k < a.size(); k += kB)
    step = std::max({step, std::abs(a[k] - b[k]), std::abs(a[k + 1] - b[k + 1])});
  return step;
}

// The positions of the step b - a (ticks x agents x 2).
void position_step(const std::vector<double>& a, const std::vector<double>& b, std::vector<double>& d) {
  d.resize(a.size() / kB * 2);
  for (size_t k = 0, j = 0; k < a.size(); k += kB, j += 2) {
    d[j] = b[k] - a[k];
    d[j + 1] = b[k + 1] - a[k + 1];
  }
}

// w = u + alpha (v - u).
void blend(double alpha, const std::vector<double>& u, const std::vector<double>& v, std::vector<double>& w) {
  w.resize(u.size());
  for (size_t k = 0; k < u.size(); ++k) w[k] = u[k] + alpha * (v[k] - u[k]);
}

}  // namespace

SmootherSolution smooth(const SmootherProblem& p, const SmootherOptions& o) {
  SmootherSolution sol;
  Pass f;
  // a: the accepted trajectory and its adjoint; b: the Gauss-Newton candidate; c: a damped or extended step.
  std::vector<double> lam_a, init_a, x_a, lam_b, init_b, x_b, lam_c, init_c, x_c;
  std::vector<double> d_prev, d_cur;  // positions of the previous and the current plain Gauss-Newton step
  bool have_prev = false;
  forward(p, nullptr, false, f);
  backward(p, f, lam_a, init_a, nullptr);
  sweep(p, lam_a, init_a, x_a);
  double J = cost(p, x_a, lam_a, init_a);
  sol.cost_eks = J;
  // The trajectory is affine in the adjoint, so any point a + alpha (b - a) is a trajectory of the model
  // with its own J, computed from (lam, init) and x alike.
  auto try_step = [&](double alpha) {
    blend(alpha, lam_a, lam_b, lam_c);
    blend(alpha, init_a, init_b, init_c);
    blend(alpha, x_a, x_b, x_c);
    return cost(p, x_c, lam_c, init_c);
  };
  auto take_c = [&] {
    lam_b.swap(lam_c);
    init_b.swap(init_c);
    x_b.swap(x_c);
  };
  for (int it = 0; it < o.max_iterations; ++it) {
    forward(p, x_a.data(), false, f);
    backward(p, f, lam_b, init_b, nullptr);
    sweep(p, lam_b, init_b, x_b);
    const double full_step = largest_position_step(x_a, x_b);
    position_step(x_a, x_b, d_cur);
    double Jb = cost(p, x_b, lam_b, init_b);
    ++sol.iterations;
    // Backtracking on J along the Gauss-Newton direction.
    double alpha = 1.0;
    while (!(Jb <= J) && alpha > 1.0 / 1024) {
      alpha *= 0.5;
      Jb = try_step(alpha);
    }
    if (!(Jb <= J)) {  // no descent left along the step: the minimum to rounding if the step is that small
      sol.converged = full_step < o.step_tol_m;
      break;
    }
    bool extended = false;
    if (alpha < 1.0) {
      take_c();
    } else if (have_prev) {
      // Gauss-Newton converges linearly where the curvature it drops (the residuals times the models'
      // Hessians) is not small against the information it keeps, i.e. along weakly observed directions
      // (a range-limited cluster's rotation in the no-coverage zone): there successive steps are nearly
      // parallel and shrink by a steady ratio rho (0.6 per pass measured at n = 32, twr_range_m=4).
      // Then the limit of the iteration lies at alpha = 1 / (1 - rho) along the step (Aitken's
      // extrapolation of the dominant mode); taken only where J is lower there than at the full step.
      double dd = 0, pp = 0, cc = 0;
      for (size_t k = 0; k < d_cur.size(); ++k) {
        dd += d_cur[k] * d_prev[k];
        pp += d_prev[k] * d_prev[k];
        cc += d_cur[k] * d_cur[k];
      }
      const double rho = pp > 0 ? dd / pp : 0;
      if (pp > 0 && cc > 0 && dd > 0.99 * std::sqrt(pp * cc) && rho > 0 && rho < o.extrapolate_max_ratio) {
        const double Jc = try_step(1.0 / (1.0 - rho));
        if (Jc < Jb) {
          take_c();
          Jb = Jc;
          extended = true;
          ++sol.extrapolations;
        }
      }
    }
    // The next step is compared with this one only when this one was a plain full step.
    have_prev = alpha == 1.0 && !extended;
    d_prev.swap(d_cur);
    sol.last_step_m = largest_position_step(x_a, x_b);
    lam_a.swap(lam_b);
    init_a.swap(init_b);
    x_a.swap(x_b);
    J = Jb;
    if (full_step < o.step_tol_m) {
      sol.converged = true;
      break;
    }
  }
  // The covariance at the final trajectory: one more pass linearised there, with the covariance adjoint.
  forward(p, x_a.data(), true, f);
  backward(p, f, lam_b, init_b, &sol.pos_cov);
  sol.x = std::move(x_a);
  sol.cost = J;
  sol.dropped = f.dropped;
  return sol;
}

}  // namespace uwbsim
