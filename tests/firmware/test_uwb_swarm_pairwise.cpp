// A swarm of deck-B protocol engines (uwb_peer_twr.c, scheme 4 = pairwise,
// Luft et al. 2018 through uwb_pairwise.h) over the fake air, each drone with
// its own fake Kalman filter (fakes/fake_kalman_filter.hpp: upstream's
// distance update) fed through the distance hand-off (uwb_range_step_pairwise).
// Checks: (a) every exchange is decoded and applied at both ends, lost and
// corrupted frames are counted and leave the pairs in step; (b) the filters
// are consistent over Monte-Carlo trials (mean NEES in a chi-square band), and
// the same trials with the factor update dropped are not (the test can fail);
// (c) for two drones the result is the centralised filter's on the same ranges.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <cstring>
#include <random>
#include <vector>

#include "fake_kalman_filter.hpp"
#include "swarm.hpp"

namespace {

using fake::Air;
using fake::KalmanXY;
using fake::Swarm;

constexpr float kSigmaTwrM = 0.16f;
// RX timestamp jitter giving DS-TWR ranges of about kSigmaTwrM (measured in
// RangeNoiseIsWhatTheFilterAssumes): the range error is ~0.66 x the jitter.
constexpr double kRxJitterTicks = 54.3;
constexpr double kInitSigmaM = 0.5;  // initial position error and its stated sigma

struct Range {
  int resp, req;
  double range_m;
};

struct TrialResult {
  double nees_mid = 0, nees_end = 0;  // mean over the drones of e^T P^-1 e
  std::vector<double> range_err_m;
  std::vector<Range> ranges;  // responder halves, in order
  std::vector<KalmanXY> kf;
  std::vector<std::pair<double, double>> truth;
  std::vector<uint32_t> seen_ok;  // exchanges_ok per drone at its last fused half
};

struct TrialSpec {
  int n = 4;
  uint64_t seed = 1;
  float rate_hz = 10.0f;
  double run_ms = 3000;
  double drop = 0, corrupt = 0;
  bool drop_factor_update = false;  // negative control: every factor zeroed after each update
  // Private absolute fixes (deck A's TDoA, the flow deck stand-in): a direct x and y
  // measurement of sigma fix_sigma_m every fix_period_ms into each fake filter.
  double fix_period_ms = 0, fix_sigma_m = 0.3;
  // Random-walk truth (the drones drift, the fake air's times of flight follow)
  // and the filters' matching process noise, stepped every 10 ms: predictions
  // and private updates interleave, as on the drone.
  double q_m2_per_s = 0;
  // Constant-velocity drones and filters (upstream's filter has velocity
  // states the factors do not cover): white acceleration of this intensity,
  // initial velocity sigma cv_sigma_v_mps; 0: the random-walk xy filter.
  double cv_q_m2_per_s3 = 0, cv_sigma_v_mps = 0.1;
};

// Runs one trial and leaves the swarm for the caller's checks.
void RunTrial(Swarm &s, const TrialSpec &spec, TrialResult &r) {
  const int n = spec.n;
  std::mt19937_64 rng(spec.seed * 7919u + 17u);
  std::normal_distribution<double> init_err(0.0, kInitSigmaM);
  r.kf.assign(static_cast<size_t>(n), KalmanXY{});
  r.truth.clear();
  r.seen_ok.assign(static_cast<size_t>(n), 0);
  const bool drop_factors = spec.drop_factor_update;
  for (int i = 0; i < n; i++) {
    auto &rc = Air::Get().Config(&s[i].dev);
    rc.rx_stamp_sigma_ticks = kRxJitterTicks;
    rc.rx_drop_prob = spec.drop;
    rc.rx_corrupt_prob = spec.corrupt;
    r.truth.emplace_back(rc.x_m, rc.y_m);
    KalmanXY &kf = r.kf[static_cast<size_t>(i)];
    kf.x = rc.x_m + init_err(rng);
    kf.y = rc.y_m + init_err(rng);
    kf.pxx = kf.pyy = kInitSigmaM * kInitSigmaM;
    if (spec.cv_q_m2_per_s3 > 0) kf.StartCv(spec.cv_sigma_v_mps);
    s[i].cfg.scheme = UWB_TWR_SCHEME_PAIRWISE;
    s[i].cfg.sigma_twr_m = kSigmaTwrM;
    KalmanXY *kfp = &kf;  // captured by value: the lambdas outlive this loop's reference
    s[i].estimate_fn = [kfp](uwb_pos_estimate_t *e, float *z) { return kfp->Estimate(e, z); };
    // Captures outlive this function: the swarm and the result are the caller's.
    Swarm *sp = &s;
    TrialResult *rp = &r;
    s[i].on_fused = [sp, rp, kfp, drop_factors, i](const distanceMeasurement_t &m) {
      Swarm &s = *sp;
      TrialResult &r = *rp;
      kfp->UpdateWithDistance(m);
      auto &a = s[i];
      if (a.twr.cnt.exchanges_ok != r.seen_ok[static_cast<size_t>(i)]) {  // a responder half: this range is ours
        r.seen_ok[static_cast<size_t>(i)] = a.twr.cnt.exchanges_ok;
        const int j = m.anchorId;
        const double true_d = std::hypot(r.truth[static_cast<size_t>(i)].first - r.truth[static_cast<size_t>(j)].first,
                                         r.truth[static_cast<size_t>(i)].second - r.truth[static_cast<size_t>(j)].second);
        r.range_err_m.push_back(a.twr.peers[j].range_m - true_d);
        r.ranges.push_back(Range{i, j, a.twr.peers[j].range_m});
      }
      if (drop_factors) {
        for (auto &p : a.pw.peers) {
          std::memset(p.sigma, 0, sizeof p.sigma);
          std::memset(p.alt, 0, sizeof p.alt);
        }
      }
    };
  }
  s.StartAll();
  auto mean_nees = [&] {
    double sum = 0;
    for (int i = 0; i < n; i++)
      sum += r.kf[static_cast<size_t>(i)].Nees(r.truth[static_cast<size_t>(i)].first, r.truth[static_cast<size_t>(i)].second);
    return sum / n;
  };
  std::normal_distribution<double> fix_noise(0.0, spec.fix_sigma_m);
  std::normal_distribution<double> unit(0.0, 1.0);
  auto fix = [&](int i) {  // a direct x and y measurement into drone i's filter, which the scheme never sees
    KalmanXY &kf = r.kf[static_cast<size_t>(i)];
    if (kf.cv) {
      const double rr = spec.fix_sigma_m * spec.fix_sigma_m;
      kf.UpdateCv(1, 0, r.truth[static_cast<size_t>(i)].first + fix_noise(rng) - kf.x, rr);
      kf.UpdateCv(0, 1, r.truth[static_cast<size_t>(i)].second + fix_noise(rng) - kf.y, rr);
      return;
    }
    for (int axis = 0; axis < 2; axis++) {
      const double truth_v =
          axis == 0 ? r.truth[static_cast<size_t>(i)].first : r.truth[static_cast<size_t>(i)].second;
      const double rr = spec.fix_sigma_m * spec.fix_sigma_m;
      const double p_aa = axis == 0 ? kf.pxx : kf.pyy, p_ab = kf.pxy;
      const double sv = p_aa + rr, ka = p_aa / sv, kb = p_ab / sv;
      const double nu = truth_v + fix_noise(rng) - (axis == 0 ? kf.x : kf.y);
      double &own = axis == 0 ? kf.x : kf.y, &other = axis == 0 ? kf.y : kf.x;
      double &p_own = axis == 0 ? kf.pxx : kf.pyy, &p_other = axis == 0 ? kf.pyy : kf.pxx;
      own += ka * nu;
      other += kb * nu;
      p_other -= kb * p_ab;
      kf.pxy -= ka * p_ab;
      p_own -= ka * p_aa;
    }
  };
  const bool stepped = spec.fix_period_ms > 0 || spec.q_m2_per_s > 0 || spec.cv_q_m2_per_s3 > 0;
  std::vector<std::pair<double, double>> true_v(static_cast<size_t>(n));
  std::normal_distribution<double> v0(0.0, spec.cv_sigma_v_mps);
  if (spec.cv_q_m2_per_s3 > 0)
    for (auto &v : true_v) v = {v0(rng), v0(rng)};
  double since_fix_ms = 0;
  auto run = [&](double ms) {
    if (!stepped) {
      s.RunForMs(ms);
      return;
    }
    const double step_ms = 10;
    for (double done = 0; done < ms; done += step_ms) {
      s.RunForMs(step_ms);
      for (int i = 0; i < n; i++) {
        if (spec.cv_q_m2_per_s3 > 0) {
          // exact discrete white-acceleration step per axis: [p, v] += L w, L L^T = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]
          const double dt = step_ms * 1e-3, sq = std::sqrt(spec.cv_q_m2_per_s3);
          auto &rc = Air::Get().Config(&s[i].dev);
          auto &v = true_v[static_cast<size_t>(i)];
          for (int axis = 0; axis < 2; axis++) {
            const double w1 = unit(rng), w2 = unit(rng);
            double &p = axis == 0 ? rc.x_m : rc.y_m;
            double &vv = axis == 0 ? v.first : v.second;
            p += vv * dt + sq * std::sqrt(dt * dt * dt / 3) * w1;
            vv += sq * (std::sqrt(3 * dt) / 2 * w1 + std::sqrt(dt / 4) * w2);
          }
          r.truth[static_cast<size_t>(i)] = {rc.x_m, rc.y_m};
          r.kf[static_cast<size_t>(i)].PredictCv(spec.cv_q_m2_per_s3, dt);
        }
        if (spec.q_m2_per_s > 0) {
          const double sd = std::sqrt(spec.q_m2_per_s * step_ms * 1e-3);
          auto &rc = Air::Get().Config(&s[i].dev);
          rc.x_m += sd * unit(rng);
          rc.y_m += sd * unit(rng);
          r.truth[static_cast<size_t>(i)] = {rc.x_m, rc.y_m};
          r.kf[static_cast<size_t>(i)].Predict(spec.q_m2_per_s, step_ms * 1e-3);
        }
      }
      since_fix_ms += step_ms;
      if (spec.fix_period_ms > 0 && since_fix_ms >= spec.fix_period_ms - 1e-9) {
        since_fix_ms = 0;
        for (int i = 0; i < n; i++) fix(i);
      }
    }
  };
  run(spec.run_ms / 2);
  r.nees_mid = mean_nees();
  run(spec.run_ms / 2);
  r.nees_end = mean_nees();
}

// Wilson-Hilferty: the p-quantile of chi-square with k degrees of freedom
// (relative error < 1e-3 for k >= 40), z the standard normal quantile.
double Chi2Quantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
}

TEST(UwbSwarmPairwise, RangeNoiseIsWhatTheFilterAssumes) {
  double sum = 0, sum2 = 0;
  size_t count = 0;
  for (uint64_t seed = 1; seed <= 5; seed++) {
    Swarm s(4, UWB_SCHEME_CU, 10.0f, 3.0, seed);
    TrialResult r;
    RunTrial(s, TrialSpec{4, seed}, r);
    for (double e : r.range_err_m) {
      sum += e;
      sum2 += e * e;
      count++;
    }
  }
  ASSERT_GT(count, 500u);
  const double mean = sum / count, sd = std::sqrt(sum2 / count - mean * mean);
  std::printf("DS-TWR range error over %zu ranges: mean %.4f m, sd %.4f m (filter assumes %.2f)\n", count, mean, sd,
              static_cast<double>(kSigmaTwrM));
  EXPECT_LT(std::fabs(mean), 0.02);
  EXPECT_NEAR(sd, kSigmaTwrM, 0.015);  // a 10 % mismatch moves NEES by ~ +-20 % of the range share
}

// (a) clean air: every exchange reaches both ends and both apply it.
TEST(UwbSwarmPairwise, EveryExchangeIsAppliedAtBothEnds) {
  const int n = 4;
  Swarm s(n, UWB_SCHEME_CU, 10.0f, 3.0, 3);
  TrialResult r;
  RunTrial(s, TrialSpec{n, 3}, r);
  uint32_t as_resp = 0, as_req = 0;
  for (int i = 0; i < n; i++) {
    const auto &a = s[i];
    const uwb_pw_counters_t &c = a.pw.agent.count;
    EXPECT_EQ(a.twr.sched.frames_per_exchange, UWB_PW_FRAMES_PER_EXCHANGE);
    EXPECT_GT(c.committed_as_responder, 15u) << "agent " << i;
    EXPECT_EQ(c.committed_as_responder, a.twr.cnt.exchanges_ok) << "every range became a joint update";
    EXPECT_EQ(a.pw.cnt.applied, c.committed_as_responder + c.committed_as_requester) << "both halves handed off";
    EXPECT_EQ(r.kf[static_cast<size_t>(i)].distance_updates, a.pw.cnt.applied) << "and applied by the filter";
    EXPECT_EQ(a.twr.cnt.bad_frames, 0u);
    EXPECT_EQ(a.twr.cnt.timeouts, 0u);
    EXPECT_EQ(a.pw.cnt.handoff_fail, 0u);
    EXPECT_EQ(a.pw.cnt.reports_lost, 0u);
    EXPECT_EQ(c.desync, 0u);
    EXPECT_EQ(c.refused + c.nak_received, 0u);
    as_resp += c.committed_as_responder;
    as_req += c.committed_as_requester;
    // every peer ranged both ways
    for (int j = 0; j < n; j++)
      if (j != i) {
        EXPECT_GT(a.twr.peers[j].fused, 0u) << i << "<-" << j;
      }
  }
  // a Report still in flight at the end is the only difference
  EXPECT_LE(as_resp - as_req, static_cast<uint32_t>(n));
  // the pairs' commit counts agree at both ends
  for (int i = 0; i < n; i++)
    for (int j = i + 1; j < n; j++) {
      const auto &pi = s[i].pw.agent.peers[uwb_pw_find_peer(&s[i].pw.agent, static_cast<uint8_t>(j))];
      const auto &pj = s[j].pw.agent.peers[uwb_pw_find_peer(&s[j].pw.agent, static_cast<uint8_t>(i))];
      if (!pi.unresolved && !pj.unresolved && !s[i].pw.agent.pending.active && !s[j].pw.agent.pending.active) {
        EXPECT_EQ(pi.gen, pj.gen) << i << "-" << j;
      }
    }
  // the channel budget with four frames per exchange
  const double frames_per_s = Air::Get().TotalFrames() / 3.0;
  EXPECT_LE(frames_per_s, 400.0);
}

struct NeesStats {
  double mid = 0, end = 0;
  uint32_t lost = 0, bad = 0, resolved = 0, desync = 0, handoff_fail = 0, naks = 0, silent = 0, resets = 0;
};

NeesStats MonteCarlo(int trials, const TrialSpec &base) {
  NeesStats st;
  for (int k = 0; k < trials; k++) {
    TrialSpec spec = base;
    spec.seed = base.seed + static_cast<uint64_t>(k);
    Swarm s(spec.n, UWB_SCHEME_CU, spec.rate_hz, 3.0, spec.seed);
    TrialResult r;
    RunTrial(s, spec, r);
    st.mid += r.nees_mid / trials;
    st.end += r.nees_end / trials;
    for (int i = 0; i < spec.n; i++) {
      const auto &a = s[i];
      st.lost += a.pw.cnt.reports_lost;
      // a corrupted frame is refused by its length/type/sender checks or, past them, by its tag
      st.bad += a.twr.cnt.bad_frames + a.twr.cnt.forged + a.twr.cnt.unexpected;
      st.resolved += a.pw.agent.count.resolved_committed + a.pw.agent.count.resolved_not;
      st.desync += a.pw.agent.count.desync;
      st.handoff_fail += a.pw.cnt.handoff_fail;
      st.naks += a.pw.cnt.naks;
      st.silent += a.pw.cnt.silent;
      st.resets += a.pw.cnt.resets;
    }
  }
  return st;
}

// The band: each drone's NEES is chi-square(2) when consistent (SPEC 6). The
// per-trial mean over the drones has mean 2 and at most the variance of one
// chi-square(2) (the drones' errors are correlated through the ranges), so
// the 95 % band of M independent chi-square(2), [chi2_0.025(2M), chi2_0.975(2M)]/M,
// is conservative for the mean over M trials. M = 60: about [1.51, 2.54].
constexpr int kTrials = 60;
double BandLo() { return Chi2Quantile(2.0 * kTrials, -1.959964) / kTrials; }
double BandHi() { return Chi2Quantile(2.0 * kTrials, 1.959964) / kTrials; }
// Beyond two drones the scheme itself is approximate (Luft 2018): on this
// scenario (static drones, ranges only, no anchors) the scheme alone gives
// mean NEES ~2.56 at n = 4 (SchemeAloneReference below), so n = 4 is held to
// the acceptance bound instead of the band, and to the scheme alone.
constexpr double kAcceptNees = 3.0;

// The scheme alone (uwb_pairwise.h, float as on the drone), without radio,
// fake air or hand-off: the same drones, initial errors and range noise, the
// same round-robin order, each half applied with the scheme's own scalar
// update on the 6-state prior of uwb_pw_prior_from_estimate. What the
// firmware swarm must reproduce.
double SchemeAloneReference(int n, int trials, int rounds, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  double mean = 0;
  for (int tr = 0; tr < trials; tr++) {
    std::vector<uwb_pw_agent_t> ag(static_cast<size_t>(n));
    std::vector<std::vector<uwb_pw_peer_t>> peers(static_cast<size_t>(n), std::vector<uwb_pw_peer_t>(n - 1));
    std::vector<std::vector<uwb_real>> x(static_cast<size_t>(n)), P(static_cast<size_t>(n));
    std::vector<double> tx(static_cast<size_t>(n)), ty(static_cast<size_t>(n));
    for (int i = 0; i < n; i++) {
      const size_t si = static_cast<size_t>(i);
      uint8_t ids[UWB_MAX_AGENTS];
      int c = 0;
      for (int j = 0; j < n; j++)
        if (j != i) ids[c++] = static_cast<uint8_t>(j);
      uwb_pw_agent_init(&ag[si], static_cast<uint8_t>(i), peers[si].data(), static_cast<uint16_t>(n - 1), ids);
      const double th = 2.0 * 3.14159265358979 * i / n;
      tx[si] = 3.0 * std::cos(th);
      ty[si] = 3.0 * std::sin(th);
      const uwb_pos_estimate_t e{static_cast<float>(tx[si] + kInitSigmaM * g(rng)),
                                 static_cast<float>(ty[si] + kInitSigmaM * g(rng)),
                                 static_cast<float>(kInitSigmaM * kInitSigmaM), 0.0f,
                                 static_cast<float>(kInitSigmaM * kInitSigmaM)};
      x[si].resize(UWB_PW_N);
      P[si].resize(UWB_PW_NN);
      uwb_pw_prior_from_estimate(&e, x[si].data(), P[si].data());
    }
    uint8_t seq = 0;
    const double slot_s = 0.1 / n;  // 10 Hz rounds of n slots, as the firmware's schedule
    for (int r = 0; r < rounds; r++)
      for (int k = 0; k < n; k++) {
        for (auto &a : ag) uwb_pw_predict_cvb(&a, static_cast<uwb_real>(slot_s));  // the clock of the scheme
        const size_t sk = static_cast<size_t>(k), sj = static_cast<size_t>((k + 1 + r % (n - 1)) % n);
        uwb_pw_request_t rq;
        if (uwb_pw_begin(&ag[sk], static_cast<uint16_t>(uwb_pw_find_peer(&ag[sk], static_cast<uint8_t>(sj))), seq++,
                         x[sk].data(), P[sk].data(), &rq) != UWB_PW_OK)
          continue;
        const double d = std::hypot(tx[sk] - tx[sj], ty[sk] - ty[sj]) + static_cast<double>(kSigmaTwrM) * g(rng);
        uwb_pw_report_t rep;
        uwb_pw_scalar_t u;
        if (uwb_pw_respond(&ag[sj], &rq, static_cast<uwb_real>(d), kSigmaTwrM, x[sj].data(), P[sj].data(), &rep,
                           &u) == UWB_PW_OK)
          uwb_pw_apply_scalar(&u, x[sj].data(), P[sj].data());
        if (uwb_pw_finish(&ag[sk], &rep, kSigmaTwrM, P[sk].data(), &u) == UWB_PW_OK)
          uwb_pw_apply_scalar(&u, x[sk].data(), P[sk].data());
      }
    double sum = 0;
    for (int i = 0; i < n; i++) {
      const size_t si = static_cast<size_t>(i);
      const double ex = tx[si] - x[si][0], ey = ty[si] - x[si][1];
      const double a = P[si][0], b = P[si][1], c = P[si][UWB_PW_N + 1];
      sum += (c * ex * ex - 2 * b * ex * ey + a * ey * ey) / (a * c - b * b);
    }
    mean += sum / n / trials;
  }
  return mean;
}

// (b) two drones, where the scheme is exact: the chi-square band.
TEST(UwbSwarmPairwise, TwoDronesStayConsistentOverMonteCarloTrials) {
  const NeesStats st = MonteCarlo(kTrials, TrialSpec{2, 100});
  std::printf("pairwise n=2, 10 Hz, %d trials: mean NEES %.3f at 1.5 s, %.3f at 3 s, band [%.3f, %.3f]\n", kTrials,
              st.mid, st.end, BandLo(), BandHi());
  EXPECT_GE(st.end, BandLo());
  EXPECT_LE(st.end, BandHi());
  EXPECT_GE(st.mid, BandLo());
  EXPECT_LE(st.mid, BandHi());
  EXPECT_EQ(st.desync, 0u);
  EXPECT_EQ(st.handoff_fail, 0u);
}

// (b) four drones: within the acceptance bound, and what the scheme alone
// gives on the same scenario (the radio, frames and hand-off add nothing).
TEST(UwbSwarmPairwise, FourDronesMatchTheSchemeAloneOverMonteCarloTrials) {
  const NeesStats st = MonteCarlo(kTrials, TrialSpec{4, 100});
  // ~29 rounds of 4 slots in the 3 s after the first listening round
  const double ref = SchemeAloneReference(4, 500, 29, 12345);
  std::printf("pairwise n=4, 10 Hz, %d trials: mean NEES %.3f at 1.5 s, %.3f at 3 s; scheme alone %.3f\n", kTrials,
              st.mid, st.end, ref);
  EXPECT_GE(st.end, BandLo());
  EXPECT_LE(st.end, kAcceptNees);
  EXPECT_LE(st.mid, kAcceptNees);
  // Monte-Carlo spread of the firmware mean: sd of a per-trial mean <= 2 (one
  // chi-square(2)), so 3 sd / sqrt(M) ~ 0.77 at M = 60 is a loose bound; the
  // reference's own spread is a few hundredths.
  EXPECT_NEAR(st.end, ref, 6.0 / std::sqrt(static_cast<double>(kTrials)));
  EXPECT_EQ(st.desync, 0u);
  EXPECT_EQ(st.handoff_fail, 0u);
}

// The same four-drone trials with the factor update dropped (factors held
// at 0: the pair's correlation forgotten after every range) must fail both
// bounds: this is what makes the tests above able to fail.
TEST(UwbSwarmPairwise, DroppingTheFactorUpdateIsCaught) {
  TrialSpec spec{4, 100};
  spec.drop_factor_update = true;
  const NeesStats st = MonteCarlo(kTrials, spec);
  TrialSpec two{2, 100};
  two.drop_factor_update = true;
  const NeesStats st2 = MonteCarlo(kTrials, two);
  std::printf("factor update dropped: mean NEES %.3f (n=4), %.3f (n=2) at 3 s\n", st.end, st2.end);
  EXPECT_GT(st.end, kAcceptNees);
  EXPECT_GT(st2.end, BandHi());
}

// (a) + (b) with 10 % of frames lost and 5 % corrupted at every receiver:
// losses are counted, the unresolved pairs settle, nothing desynchronises and
// the filters stay consistent.
TEST(UwbSwarmPairwise, LostAndCorruptFramesAreCountedAndLeaveFiltersConsistent) {
  for (int n : {2, 4}) {
    TrialSpec spec{n, 300};
    spec.drop = 0.10;
    spec.corrupt = 0.05;
    const NeesStats st = MonteCarlo(kTrials, spec);
    std::printf("lossy air n=%d: mean NEES %.3f at 3 s; %u Reports lost, %u frames refused, %u pairs settled, %u NAKs, "
                "%u silent\n",
                n, st.end, st.lost, st.bad, st.resolved, st.naks, st.silent);
    EXPECT_GT(st.lost, 0u);
    EXPECT_GT(st.bad, 0u);
    EXPECT_GT(st.resolved, 0u);
    EXPECT_EQ(st.desync, 0u);
    EXPECT_EQ(st.resets, 0u) << "losses alone never need a pair reset";
    EXPECT_EQ(st.handoff_fail, 0u);
    EXPECT_GE(st.end, BandLo());
    EXPECT_LE(st.end, n == 2 ? BandHi() : kAcceptNees);
  }
}

// A drone whose deck restarts (reboot, reconfiguration: its factors and
// commit counts start again at 0, its estimate too) is refused by its peers
// (gen mismatch) until the pair re-synchronises; then it ranges again and
// every filter stays finite and positive definite.
TEST(UwbSwarmPairwise, ARestartedDroneResynchronisesItsPairs) {
  const int n = 4;
  Swarm s(n, UWB_SCHEME_CU, 10.0f, 3.0, 9);
  TrialResult r;
  TrialSpec spec{n, 9};
  spec.run_ms = 2000;
  RunTrial(s, spec, r);
  // drone 2 reboots: new filter (the stated prior, reset), new deck state
  KalmanXY &kf2 = r.kf[2];
  kf2.x = r.truth[2].first + 0.3;
  kf2.y = r.truth[2].second - 0.2;
  kf2.pxx = kf2.pyy = kInitSigmaM * kInitSigmaM;
  kf2.pxy = 0;
  s[2].Start();
  const uint32_t before = s[2].pw.agent.count.committed_as_responder + s[2].pw.agent.count.committed_as_requester;
  EXPECT_EQ(before, 0u);
  s.RunForMs(3000);
  uint32_t resets = 0;
  for (int i = 0; i < n; i++) resets += s[i].pw.cnt.resets;
  EXPECT_GT(resets, 0u);
  EXPECT_GT(s[2].pw.agent.count.committed_as_responder, 10u);
  EXPECT_GT(s[2].pw.agent.count.committed_as_requester, 10u);
  for (int i = 0; i < n; i++) {
    const KalmanXY &kf = r.kf[static_cast<size_t>(i)];
    EXPECT_TRUE(std::isfinite(kf.x) && std::isfinite(kf.y));
    EXPECT_GT(kf.pxx, 0);
    EXPECT_GT(kf.pxx * kf.pyy - kf.pxy * kf.pxy, 0);
    EXPECT_EQ(s[i].pw.cnt.handoff_fail, 0u);
  }
}

// Upstream's other updates (deck A's TDoA, flow) reach the factors only
// through what the engine infers from the covariance it reads (pw_untold in
// uwb_peer_twr.c): upstream exposes neither K nor H. Direct position fixes
// into the fake filters, never shown to the scheme: static drones (pure
// updates: the inferred transition is exact), then drifting drones with the
// filters' matching process noise (predictions and updates interleaved: the
// inference is approximate). Without the inference the mean NEES was 2.73
// (n = 2) and ~2,900 (n = 4) on the static case (firmware/README.md).
TEST(UwbSwarmPairwise, PrivateUpdatesReachTheFactorsThroughTheCovariance) {
  for (int n : {2, 4}) {
    TrialSpec fixes{n, 500};
    fixes.fix_period_ms = 100;
    TrialSpec drift = fixes;
    drift.q_m2_per_s = 0.01;
    const NeesStats a = MonteCarlo(kTrials, fixes), b = MonteCarlo(kTrials, drift);
    std::printf("n=%d, 10 Hz position fixes (0.3 m) unseen by the scheme: mean NEES %.3f static, %.3f drifting "
                "(q 0.01 m^2/s)\n",
                n, a.end, b.end);
    EXPECT_GE(a.end, BandLo());
    EXPECT_LE(a.end, n == 2 ? BandHi() : kAcceptNees);
    EXPECT_GE(b.end, BandLo());
    EXPECT_LE(b.end, n == 2 ? BandHi() : kAcceptNees);
    EXPECT_EQ(a.desync + b.desync, 0u);
    EXPECT_EQ(a.handoff_fail + b.handoff_fail, 0u);
  }
}

// Constant-velocity drones with constant-velocity filters (as upstream's):
// the factors cover the position only, so the correlation of the own
// velocity with the peer, which a range creates through upstream's own
// P_pv and the prediction turns into position correlation, is not tracked.
// Measured with 10 Hz position fixes (the anchors), white acceleration
// 0.05 m^2/s^3 (~0.2 m/s drift per s), initial velocity sigma 0.1 m/s.
TEST(UwbSwarmPairwise, ConstantVelocityDronesAndFilters) {
  for (int n : {2, 4}) {
    TrialSpec spec{n, 700};
    spec.fix_period_ms = 100;
    spec.cv_q_m2_per_s3 = 0.05;
    const NeesStats st = MonteCarlo(kTrials, spec);
    std::printf("n=%d, constant-velocity drones and filters, 10 Hz fixes: mean NEES %.3f at 1.5 s, %.3f at 3 s\n", n,
                st.mid, st.end);
    EXPECT_GE(st.end, BandLo());
    EXPECT_LE(st.end, n == 2 ? BandHi() : kAcceptNees);
    EXPECT_EQ(st.desync + st.handoff_fail, 0u);
  }
}

// (c) two drones: the pairwise scheme is exact (Luft 2018), so through the
// hand-off both fake filters must end where the centralised EKF on the same
// ranges ends (float rounding of the firmware path aside).
TEST(UwbSwarmPairwise, TwoDronesMatchTheCentralisedFilter) {
  Swarm s(2, UWB_SCHEME_CU, 10.0f, 3.0, 5);
  TrialResult r;
  TrialSpec spec{2, 5};
  spec.run_ms = 4000;
  RunTrial(s, spec, r);
  // Stop between exchanges: both halves of every range applied.
  auto settled = [&] {
    return s[0].pw.agent.count.committed_as_responder == s[1].pw.agent.count.committed_as_requester &&
           s[1].pw.agent.count.committed_as_responder == s[0].pw.agent.count.committed_as_requester;
  };
  if (!settled()) Air::Get().RunUntil(Air::Get().NowTicks() + fake::UsToTicks(100000), settled);
  ASSERT_TRUE(settled());
  ASSERT_GT(r.ranges.size(), 50u);
  // Initial estimates: replay the trial's draws.
  std::mt19937_64 rng(spec.seed * 7919u + 17u);
  std::normal_distribution<double> init_err(0.0, kInitSigmaM);
  double x[4], P[4][4] = {};
  for (int i = 0; i < 2; i++) {
    x[2 * i] = r.truth[static_cast<size_t>(i)].first + init_err(rng);
    x[2 * i + 1] = r.truth[static_cast<size_t>(i)].second + init_err(rng);
    P[2 * i][2 * i] = P[2 * i + 1][2 * i + 1] = kInitSigmaM * kInitSigmaM;
  }
  const double rr = static_cast<double>(kSigmaTwrM) * kSigmaTwrM;
  for (const Range &m : r.ranges) {
    // h(x) = |p_resp - p_req|, H = [u, -u] (SPEC 5.1), joint EKF update
    const int a = 2 * m.resp, b = 2 * m.req;
    const double dx = x[a] - x[b], dy = x[a + 1] - x[b + 1], d = std::hypot(dx, dy);
    double H[4] = {};
    H[a] = dx / d;
    H[a + 1] = dy / d;
    H[b] = -dx / d;
    H[b + 1] = -dy / d;
    double PH[4] = {}, S = rr;
    for (int i = 0; i < 4; i++)
      for (int k = 0; k < 4; k++) PH[i] += P[i][k] * H[k];
    for (int i = 0; i < 4; i++) S += H[i] * PH[i];
    const double nu = m.range_m - d;
    for (int i = 0; i < 4; i++) x[i] += PH[i] / S * nu;
    for (int i = 0; i < 4; i++)
      for (int k = 0; k < 4; k++) P[i][k] -= PH[i] * PH[k] / S;
  }
  for (int i = 0; i < 2; i++) {
    const KalmanXY &kf = r.kf[static_cast<size_t>(i)];
    EXPECT_NEAR(kf.x, x[2 * i], 1e-4) << "drone " << i;
    EXPECT_NEAR(kf.y, x[2 * i + 1], 1e-4) << "drone " << i;
    EXPECT_NEAR(kf.pxx, P[2 * i][2 * i], 1e-3 * P[2 * i][2 * i]) << "drone " << i;
    EXPECT_NEAR(kf.pyy, P[2 * i + 1][2 * i + 1], 1e-3 * P[2 * i + 1][2 * i + 1]) << "drone " << i;
    EXPECT_NEAR(kf.pxy, P[2 * i][2 * i + 1], 1e-3 * std::sqrt(P[2 * i][2 * i] * P[2 * i + 1][2 * i + 1]));
  }
}

}  // namespace

// Issue 22: upstream's estimator queue refuses measurements when full. A
// pairwise half it refuses must not be counted as applied, and the pair's
// factors must not move as if it were: the responder then sends a refusal
// (neither end applies the range) and the requester keeps the factors of a
// filter without its half. 30 % of every drone's hand-offs refused: every half
// the scheme counts reached the filter, the pairs' counts agree, nothing
// desynchronises and the filters stay consistent.
TEST(UwbSwarmPairwise, AFullEstimatorQueueNeverDesynchronisesTheFactors) {
  for (int n : {2, 4}) {
    NeesStats st;
    uint32_t drops = 0, applied = 0;
    const int trials = kTrials;
    for (int k = 0; k < trials; k++) {
      TrialSpec spec{n, 700u + static_cast<uint64_t>(k)};
      Swarm s(n, UWB_SCHEME_CU, spec.rate_hz, 3.0, spec.seed);
      auto rng = std::make_shared<std::mt19937_64>(spec.seed * 31u + 5u);
      for (int i = 0; i < n; i++) {
        s[i].queue_full = [rng] { return std::uniform_real_distribution<double>(0.0, 1.0)(*rng) < 0.3; };
      }
      TrialResult r;
      RunTrial(s, spec, r);
      st.end += r.nees_end / trials;
      for (int i = 0; i < n; i++) {
        const auto &a = s[i];
        drops += a.queue_drops;
        applied += a.pw.cnt.applied;
        ASSERT_EQ(r.kf[static_cast<size_t>(i)].distance_updates, a.pw.cnt.applied)
            << "n=" << n << " trial " << k << " drone " << i << ": a half counted as applied never reached the filter";
        ASSERT_EQ(a.pw.agent.count.desync, 0u) << "n=" << n << " trial " << k << " drone " << i;
      }
      for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
          const auto &pi = s[i].pw.agent.peers[uwb_pw_find_peer(&s[i].pw.agent, static_cast<uint8_t>(j))];
          const auto &pj = s[j].pw.agent.peers[uwb_pw_find_peer(&s[j].pw.agent, static_cast<uint8_t>(i))];
          if (!pi.unresolved && !pj.unresolved && !s[i].pw.agent.pending.active && !s[j].pw.agent.pending.active) {
            EXPECT_EQ(pi.gen, pj.gen) << "trial " << k << " pair " << i << "-" << j;
          }
        }
    }
    std::printf("full queue n=%d: %u halves refused by the queue, %u applied, mean NEES %.3f at 3 s\n", n, drops,
                applied, st.end);
    EXPECT_GT(drops, 100u) << "the queue really was full";
    EXPECT_GE(st.end, BandLo());
    EXPECT_LE(st.end, n == 2 ? BandHi() : kAcceptNees);
  }
}

// Issue 22: the virtual anchor of a pairwise half is built at the estimate read
// at the exchange and applied by upstream's filter at its next iteration, after
// the state moved (prediction, deck A's TDoA, the flow deck). An absolute anchor
// makes the filter's innovation d - |p_apply - a|, which cancels the motion
// along the range (about K * 1 cm at 1 m/s over a 10 ms loop); the anchor
// relative to the state at apply time gives exactly the correction computed at
// read time. Here drone 0's filter moves 1 cm between every hand-off and its
// application.
TEST(UwbSwarmPairwise, MotionBetweenReadAndApplyDoesNotCancelTheCorrection) {
  const int n = 2;
  Swarm s(n, UWB_SCHEME_CU, 10.0f, 3.0, 41);
  KalmanXY kf0, kf1;
  for (int i = 0; i < n; i++) {
    auto &rc = Air::Get().Config(&s[i].dev);
    KalmanXY &kf = i == 0 ? kf0 : kf1;
    kf.x = rc.x_m + (i == 0 ? 0.3 : -0.2);
    kf.y = rc.y_m + (i == 0 ? -0.25 : 0.15);
    kf.pxx = kf.pyy = 0.25;
    s[i].cfg.scheme = UWB_TWR_SCHEME_PAIRWISE;
    KalmanXY *kfp = &kf;
    s[i].estimate_fn = [kfp](uwb_pos_estimate_t *e, float *z) { return kfp->Estimate(e, z); };
  }
  s[1].on_fused = [&kf1](const distanceMeasurement_t &m) { kf1.UpdateWithDistance(m); };
  const double dx = 0.008, dy = 0.006;  // 1 cm of motion between read and apply
  std::vector<double> diff_m;
  auto check = [&](const distanceMeasurement_t &read_form, const distanceMeasurement_t &apply_form, bool relative) {
    KalmanXY at_read = kf0;  // the correction the scheme computed: applied at the read-time state
    at_read.UpdateWithDistance(read_form);
    const double want_x = at_read.x - kf0.x, want_y = at_read.y - kf0.y;
    kf0.x += dx;  // the filter moves before it applies the queued measurement
    kf0.y += dy;
    const double x0 = kf0.x, y0 = kf0.y;
    distanceMeasurement_t m = apply_form;
    if (relative) {
      m.x += static_cast<float>(kf0.x);
      m.y += static_cast<float>(kf0.y);
      m.z += static_cast<float>(kf0.z);
    }
    kf0.UpdateWithDistance(m);
    diff_m.push_back(std::hypot(kf0.x - x0 - want_x, kf0.y - y0 - want_y));
  };
  // A host that takes the relative form applies it at its own position; one
  // that only gets absolute distances (an engine without the hook) applies those.
  s[0].on_pairwise = [&](const distanceMeasurement_t &rel, const distanceMeasurement_t &abs) { check(abs, rel, true); };
  s[0].on_fused = [&](const distanceMeasurement_t &m) { check(m, m, false); };
  s.StartAll();
  s.RunForMs(3000);
  ASSERT_GT(diff_m.size(), 10u);
  const double worst = *std::max_element(diff_m.begin(), diff_m.end());
  std::printf("read-to-apply motion 1 cm: %zu halves, worst change of the correction %.2e m\n", diff_m.size(), worst);
  EXPECT_LT(worst, 2e-5) << "the correction applied must be the one computed at read time";
}
