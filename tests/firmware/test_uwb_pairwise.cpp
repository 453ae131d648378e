// Pairwise cross-covariance scheme (firmware/src/schemes/uwb_pairwise.c,
// SPEC §5.2, Luft et al. 2018) against a joint EKF over both agents' stacked
// states written here with Eigen: two agents must match it to rounding, a lost
// or corrupted exchange must leave the pair exactly where the joint filter
// with only the ends that applied the range is, and three agents must stay
// consistent (NEES) where the scheme is only approximate.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

extern "C" {
#include "uwb_auth.h"
#include "uwb_pairwise.h"
#include "uwb_peer_msg.h"
}

namespace {

constexpr int kN = UWB_PW_N;
using Vec = Eigen::Matrix<double, kN, 1>;
using Mat = Eigen::Matrix<double, kN, kN>;
using Mrow = Eigen::Matrix<double, kN, kN, Eigen::RowMajor>;
constexpr double kSigmaTwr = 0.16;
constexpr double kPi = 3.14159265358979323846;

Mat F(double dt) {
  Mat f = Mat::Identity();
  const double c = 0.5 * dt * dt;
  for (int a = 0; a < 2; ++a) {
    f(a, 2 + a) = dt;
    f(a, 4 + a) = -c;
    f(2 + a, 4 + a) = -dt;
  }
  return f;
}

Mat Q(double dt) {
  const double sa2 = 0.02 * 0.02, c = 0.5 * dt * dt;
  Mat q = Mat::Zero();
  for (int a = 0; a < 2; ++a) {
    q(a, a) = sa2 * c * c;
    q(a, 2 + a) = q(2 + a, a) = sa2 * c * dt;
    q(2 + a, 2 + a) = sa2 * dt * dt;
    q(4 + a, 4 + a) = 1e-8 * dt;
  }
  return q;
}

// One agent as the host sees it: its own EKF plus the scheme's book.
struct Agent {
  Vec x;
  Mat P;
  uwb_pw_agent_t pw{};
  std::vector<uwb_pw_peer_t> peers;

  Agent(uint8_t id, std::vector<uint8_t> peer_ids, const Vec& x0, const Mat& P0) : x(x0), P(P0) {
    peers.resize(peer_ids.size());
    uwb_pw_agent_init(&pw, id, peers.data(), static_cast<uint16_t>(peers.size()), peer_ids.data());
  }
  void predict(double dt, double ax, double ay) {
    const double c = 0.5 * dt * dt;
    Vec u = Vec::Zero();
    u << c * ax, c * ay, dt * ax, dt * ay, 0, 0;
    x = F(dt) * x + u;
    P = F(dt) * P * F(dt).transpose() + Q(dt);
    uwb_pw_predict_cvb(&pw, dt);
  }
  // Private scalar update (a TDOA-like row on the position), Joseph form.
  void private_update(const Vec& h, double z, double r) {
    double k[kN];
    ASSERT_EQ(uwb_pw_gain(P.data(), h.data(), r, k), 0);
    const Vec K = Eigen::Map<Vec>(k);
    const double nu = z - h.dot(x);
    x += K * nu;
    const Mat A = Mat::Identity() - K * h.transpose();
    P = A * P * A.transpose() + K * r * K.transpose();
    uwb_pw_private_update(&pw, k, h.data());
  }
  const uwb_pw_peer_t& peer(uint8_t id) const { return peers[uwb_pw_find_peer(&pw, id)]; }
};

// The scheme's two halves, each applied by the host's own scalar update.
uwb_pw_status_t Respond(Agent& ag, const uwb_pw_request_t& rq, double z, uwb_pw_report_t& rep) {
  uwb_pw_scalar_t u{};
  const uwb_pw_status_t st = uwb_pw_respond(&ag.pw, &rq, z, kSigmaTwr, ag.x.data(), ag.P.data(), &rep, &u);
  if (st == UWB_PW_OK) {
    EXPECT_EQ(uwb_pw_apply_scalar(&u, ag.x.data(), ag.P.data()), 0);
  }
  return st;
}

uwb_pw_status_t Finish(Agent& ag, const uwb_pw_report_t& rep) {
  uwb_pw_scalar_t u{};
  const uwb_pw_status_t st = uwb_pw_finish(&ag.pw, &rep, kSigmaTwr, ag.P.data(), &u);
  if (st == UWB_PW_OK) {
    EXPECT_EQ(uwb_pw_apply_scalar(&u, ag.x.data(), ag.P.data()), 0);
  }
  return st;
}

// Joint (centralised) EKF over m agents' stacked states, plus optional clones
// of one agent's state at the time it sent a request (stochastic cloning), so
// a range measured on the snapshot is exact for the joint filter too.
struct Joint {
  Eigen::VectorXd X;
  Eigen::MatrixXd P;
  int m;
  Joint(const std::vector<Vec>& xs, const std::vector<Mat>& Ps) : m(static_cast<int>(xs.size())) {
    X.resize(kN * m);
    P = Eigen::MatrixXd::Zero(kN * m, kN * m);
    for (int a = 0; a < m; ++a) {
      X.segment<kN>(kN * a) = xs[a];
      P.block<kN, kN>(kN * a, kN * a) = Ps[a];
    }
  }
  int dim() const { return static_cast<int>(X.size()); }
  void predict(int a, double dt, double ax, double ay) {
    const double c = 0.5 * dt * dt;
    Vec u;
    u << c * ax, c * ay, dt * ax, dt * ay, 0, 0;
    Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(dim(), dim());
    Phi.block<kN, kN>(kN * a, kN * a) = F(dt);
    X = Phi * X;
    X.segment<kN>(kN * a) += u;
    P = Phi * P * Phi.transpose();
    P.block<kN, kN>(kN * a, kN * a) += Q(dt);
  }
  // Update with gain K restricted to `rows` blocks (the ends that applied it), Joseph form:
  // the exact covariance of that estimator whatever the gain.
  void update(const Eigen::RowVectorXd& H, double nu, double r, const std::vector<int>& blocks) {
    const double s = (H * P * H.transpose())(0, 0) + r;
    Eigen::VectorXd K = P * H.transpose() / s;
    Eigen::VectorXd mask = Eigen::VectorXd::Zero(dim());
    for (int b : blocks) mask.segment<kN>(kN * b).setOnes();
    K = K.cwiseProduct(mask);
    X += K * nu;
    const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(dim(), dim()) - K * H;
    P = A * P * A.transpose() + K * r * K.transpose();
    P = 0.5 * (P + P.transpose()).eval();
  }
  void private_update(int a, const Vec& h, double z, double r) {
    Eigen::RowVectorXd H = Eigen::RowVectorXd::Zero(dim());
    H.segment<kN>(kN * a) = h.transpose();
    update(H, z - H.dot(X), r, {a});
  }
  // Range between blocks a and b (either may be a clone), applied by `blocks`.
  void range(int a, int b, double z, const std::vector<int>& blocks) {
    const Eigen::Vector2d d = X.segment<2>(kN * a) - X.segment<2>(kN * b);
    const Eigen::Vector2d u = d / d.norm();
    Eigen::RowVectorXd H = Eigen::RowVectorXd::Zero(dim());
    H.segment<2>(kN * a) = u.transpose();
    H.segment<2>(kN * b) = -u.transpose();
    update(H, z - d.norm(), kSigmaTwr * kSigmaTwr, blocks);
  }
  int clone(int a) {
    const int n = dim();
    X.conservativeResize(n + kN);
    X.segment<kN>(n) = X.segment<kN>(kN * a);
    Eigen::MatrixXd Pn = Eigen::MatrixXd::Zero(n + kN, n + kN);
    Pn.topLeftCorner(n, n) = P;
    Pn.block(n, 0, kN, n) = P.block(kN * a, 0, kN, n);
    Pn.block(0, n, n, kN) = P.block(0, kN * a, n, kN);
    Pn.block<kN, kN>(n, n) = P.block<kN, kN>(kN * a, kN * a);
    P = Pn;
    return n / kN;
  }
  void drop_clone() {
    const int n = kN * m;
    X.conservativeResize(n);
    P = P.topLeftCorner(n, n).eval();
  }
  Mat block(int a, int b) const { return P.block<kN, kN>(kN * a, kN * b); }
};

Mat Cross(const uwb_pw_peer_t& ij, const uwb_pw_peer_t& ji) {
  Mrow out;
  uwb_pw_cross_cov(ij.sigma, ji.sigma, out.data());
  return out;
}

void ExpectNear(const Mat& a, const Mat& b, double tol, const char* what) {
  const double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol * scale) << what << "\n" << a << "\nvs\n" << b;
}

void ExpectPairMatches(Agent& i, Agent& j, uint8_t id_i, uint8_t id_j, const Joint& ref, int bi, int bj, double tol) {
  uwb_pw_flush(&i.pw);
  uwb_pw_flush(&j.pw);
  EXPECT_LE((i.x - ref.X.segment<kN>(kN * bi)).cwiseAbs().maxCoeff(), tol) << "x_i";
  EXPECT_LE((j.x - ref.X.segment<kN>(kN * bj)).cwiseAbs().maxCoeff(), tol) << "x_j";
  ExpectNear(i.P, ref.block(bi, bi), tol, "P_i");
  ExpectNear(j.P, ref.block(bj, bj), tol, "P_j");
  ExpectNear(Cross(i.peer(id_j), j.peer(id_i)), ref.block(bi, bj), tol, "Sigma_ij");
}

Mat P0() {
  Mat p = Mat::Zero();
  p.diagonal() << 0.09, 0.09, 0.01, 0.01, 1e-4, 1e-4;
  return p;
}

// Full exchange requester -> responder, no loss; returns the statuses.
void Exchange(Agent& req, Agent& resp, uint8_t seq, double range) {
  const int peer = uwb_pw_find_peer(&req.pw, resp.pw.self_id);
  ASSERT_GE(peer, 0);
  uwb_pw_request_t rq{};
  ASSERT_EQ(uwb_pw_begin(&req.pw, static_cast<uint16_t>(peer), seq, req.x.data(), req.P.data(), &rq), UWB_PW_OK);
  uwb_pw_report_t rep{};
  ASSERT_EQ(Respond(resp, rq, range, rep), UWB_PW_OK);
  ASSERT_EQ(Finish(req, rep), UWB_PW_OK);
}

Vec TdoaRow(const Vec& x, double ax, double ay, double bx, double by) {
  const Eigen::Vector2d p = x.head<2>(), a(ax, ay), b(bx, by);
  const Eigen::Vector2d g = (p - b) / (p - b).norm() - (p - a) / (p - a).norm();
  Vec h = Vec::Zero();
  h.head<2>() = g;
  return h;
}

class TwoAgents : public ::testing::Test {
 protected:
  Vec xi0, xj0;
  void SetUp() override {
    xi0 << -3.0, 1.0, 0.5, 0.0, 0.0, 0.0;
    xj0 << 2.0, -1.5, 0.0, -0.4, 0.0, 0.0;
  }
};

// Predictions and ranges only (and private updates while the two are still
// independent): the pairwise scheme is the optimal centralised EKF.
TEST_F(TwoAgents, EqualsCentralisedJointEkf) {
  Agent i(0, {1}, xi0, P0()), j(1, {0}, xj0, P0());
  Joint ref({xi0, xj0}, {P0(), P0()});
  const Vec hi = TdoaRow(xi0, -12, -1.5, 12, 3);
  i.private_update(hi, 0.3, 0.05);
  ref.private_update(0, hi, 0.3, 0.05);
  const double dt = 0.004;
  std::mt19937 gen(3);
  std::normal_distribution<double> n(0, 1);
  for (int step = 0; step < 400; ++step) {
    const double ax = 0.3 * std::sin(0.01 * step), ay = 0.2 * std::cos(0.013 * step);
    i.predict(dt, ax, ay);
    ref.predict(0, dt, ax, ay);
    j.predict(dt, -ay, ax);
    ref.predict(1, dt, -ay, ax);
    if (step % 25 == 0) {
      const bool i_asks = (step / 25) % 2 == 0;
      const double z = (i.x.head<2>() - j.x.head<2>()).norm() + 0.1 * n(gen);
      if (i_asks) {
        Exchange(i, j, static_cast<uint8_t>(step), z);
      } else {
        Exchange(j, i, static_cast<uint8_t>(step), z);
      }
      ref.range(0, 1, z, {0, 1});
      ExpectPairMatches(i, j, 0, 1, ref, 0, 1, 1e-10);
    }
  }
  ExpectPairMatches(i, j, 0, 1, ref, 0, 1, 1e-10);
  EXPECT_EQ(i.peer(1).gen, j.peer(0).gen);
  EXPECT_EQ(i.pw.count.committed_as_requester + j.pw.count.committed_as_requester, 16u);
  EXPECT_EQ(i.pw.count.desync + j.pw.count.desync, 0u);
  // The correlation the ranges built is real and tracked: far from zero.
  EXPECT_GT((ref.block(0, 1).topLeftCorner<2, 2>().cwiseAbs().maxCoeff()), 1e-3);
}

// Private updates after the ranges: each agent corrects only itself (the peer
// never hears the anchor), and the factors follow (I - K H). The scheme is the
// joint filter with that local gain, covariance included, to rounding.
TEST_F(TwoAgents, PrivateUpdatesMatchJointFilterWithLocalGain) {
  Agent i(0, {1}, xi0, P0()), j(1, {0}, xj0, P0());
  Joint ref({xi0, xj0}, {P0(), P0()});
  const double dt = 0.004;
  for (int step = 0; step < 500; ++step) {
    i.predict(dt, 0.1, -0.2);
    ref.predict(0, dt, 0.1, -0.2);
    j.predict(dt, 0.05, 0.0);
    ref.predict(1, dt, 0.05, 0.0);
    if (step % 10 == 3) {
      const Vec h = TdoaRow(i.x, -12, 3, 12, -3);
      i.private_update(h, h.dot(i.x) + 0.02, 0.0484);
      ref.private_update(0, h, h.dot(ref.X.segment<kN>(0)) + 0.02, 0.0484);
    }
    if (step % 15 == 7) {
      const Vec h = TdoaRow(j.x, 12, 1.5, -12, -1.5);
      j.private_update(h, h.dot(j.x) - 0.03, 0.0484);
      ref.private_update(1, h, h.dot(ref.X.segment<kN>(kN)) - 0.03, 0.0484);
    }
    if (step % 20 == 0) {
      const double z = (i.x.head<2>() - j.x.head<2>()).norm() + 0.05;
      Exchange((step / 20) % 3 ? i : j, (step / 20) % 3 ? j : i, static_cast<uint8_t>(step), z);
      ref.range(0, 1, z, {0, 1});
    }
  }
  ExpectPairMatches(i, j, 0, 1, ref, 0, 1, 1e-9);
}

// The requester's half is applied later than its snapshot (the simulator's
// latency, the drone's Final-to-Report time): predictions and private updates
// in between are carried by T. Reference: the joint filter with a clone of
// the requester's state at the snapshot.
TEST_F(TwoAgents, DelayedRequesterHalfEqualsClonedJointFilter) {
  Agent i(0, {1}, xi0, P0()), j(1, {0}, xj0, P0());
  Joint ref({xi0, xj0}, {P0(), P0()});
  const double dt = 0.004;
  uint8_t seq = 0;
  for (int round = 0; round < 12; ++round) {
    for (int s = 0; s < 5; ++s) {
      i.predict(dt, 0.2, 0.1);
      ref.predict(0, dt, 0.2, 0.1);
      j.predict(dt, -0.1, 0.3);
      ref.predict(1, dt, -0.1, 0.3);
    }
    uwb_pw_request_t rq{};
    ASSERT_EQ(uwb_pw_begin(&i.pw, 0, seq, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
    const int c = ref.clone(0);
    // in flight: both predict, the requester also takes an anchor update
    for (int s = 0; s < 3; ++s) {
      i.predict(dt, 0.2, 0.1);
      ref.predict(0, dt, 0.2, 0.1);
      j.predict(dt, -0.1, 0.3);
      ref.predict(1, dt, -0.1, 0.3);
    }
    const Vec h = TdoaRow(i.x, -12, -3, 12, 1.5);
    i.private_update(h, h.dot(i.x) + 0.04, 0.0484);
    ref.private_update(0, h, h.dot(ref.X.segment<kN>(0)) + 0.04, 0.0484);
    const double z = (Eigen::Vector2d(rq.x_m, rq.y_m) - j.x.head<2>()).norm() - 0.03;
    uwb_pw_report_t rep{};
    ASSERT_EQ(Respond(j, rq, z, rep), UWB_PW_OK);
    ASSERT_EQ(Finish(i, rep), UWB_PW_OK);
    ref.range(c, 1, z, {0, 1});  // the optimal update of the cloned filter (the clone is dropped after)
    ref.drop_clone();
    ExpectPairMatches(i, j, 0, 1, ref, 0, 1, 1e-9);
    ++seq;
  }
}

// Requester i sends, responder j applies the range, its Report is lost: only j
// applied it. Then i's next request is refused (its factor belongs to the old
// count) and settles the question; the one after works.
TEST_F(TwoAgents, LostReportLeavesBothConsistentAndSettles) {
  Agent i(0, {1}, xi0, P0()), j(1, {0}, xj0, P0());
  Joint ref({xi0, xj0}, {P0(), P0()});
  Exchange(i, j, 1, 5.6);
  ref.range(0, 1, 5.6, {0, 1});
  uwb_pw_request_t rq{};
  ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 2, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
  uwb_pw_report_t rep{};
  ASSERT_EQ(Respond(j, rq, 5.5, rep), UWB_PW_OK);
  uwb_pw_abort(&i.pw, /*final_sent=*/1);  // the Report never arrives
  ref.range(0, 1, 5.5, {1});              // only j applied it
  EXPECT_EQ(i.peer(1).unresolved, 1);
  // Until settled, i's candidate "peer committed" is the one the joint filter has.
  Mrow alt_cross;
  uwb_pw_flush(&i.pw);
  uwb_pw_cross_cov(i.peer(1).alt, j.peer(0).sigma, alt_cross.data());
  ExpectNear(alt_cross, ref.block(0, 1), 1e-12, "alt");
  for (int s = 0; s < 20; ++s) {
    i.predict(0.004, 0.1, 0.1);
    ref.predict(0, 0.004, 0.1, 0.1);
    j.predict(0.004, 0.0, -0.1);
    ref.predict(1, 0.004, 0.0, -0.1);
  }
  // i asks again, flagged unresolved: j committed, so it refuses and says so.
  ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 3, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
  EXPECT_EQ(rq.flags, UWB_PW_FLAG_UNRESOLVED);
  const Vec xj_before = j.x;
  ASSERT_EQ(Respond(j, rq, 5.4, rep), UWB_PW_REFUSED);
  EXPECT_EQ(j.x, xj_before);
  EXPECT_EQ(rep.flags & UWB_PW_FLAG_COMMITTED, 0);
  ASSERT_EQ(Finish(i, rep), UWB_PW_NAK);
  EXPECT_EQ(i.peer(1).unresolved, 0);
  EXPECT_EQ(i.peer(1).gen, j.peer(0).gen);
  EXPECT_EQ(i.pw.count.resolved_committed, 1u);
  ExpectPairMatches(i, j, 0, 1, ref, 0, 1, 1e-10);
  // and the pair goes on exactly
  Exchange(j, i, 4, 5.3);
  ref.range(0, 1, 5.3, {0, 1});
  Exchange(i, j, 5, 5.35);
  ref.range(0, 1, 5.35, {0, 1});
  ExpectPairMatches(i, j, 0, 1, ref, 0, 1, 1e-10);
  EXPECT_EQ(i.pw.count.desync + j.pw.count.desync, 0u);
}

// The Final is lost (j never measures): nothing changed at j, i does not know.
// Settled by the next exchange, which j can accept (same count); the other
// way round too: j polling i settles i.
TEST_F(TwoAgents, LostFinalSettlesEitherWay) {
  for (int j_polls_next = 0; j_polls_next < 2; ++j_polls_next) {
    Agent i(0, {1}, xi0, P0()), j(1, {0}, xj0, P0());
    Joint ref({xi0, xj0}, {P0(), P0()});
    Exchange(i, j, 1, 5.6);
    ref.range(0, 1, 5.6, {0, 1});
    uwb_pw_request_t rq{};
    ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 2, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
    uwb_pw_abort(&i.pw, 1);
    EXPECT_EQ(i.peer(1).unresolved, 1);
    if (j_polls_next) {
      Exchange(j, i, 7, 5.45);  // j's count is certain: i settles on it before applying
    } else {
      Exchange(i, j, 3, 5.45);  // i's request is flagged; j's count equals i's: j accepts
    }
    ref.range(0, 1, 5.45, {0, 1});
    EXPECT_EQ(i.peer(1).unresolved, 0);
    EXPECT_EQ(i.pw.count.resolved_not, 1u);
    ExpectPairMatches(i, j, 0, 1, ref, 0, 1, 1e-10);
  }
}

// Every frame through the codec and its authentication trailer (uwb_auth.h):
// a corrupted REQ_B (Final) is refused by its tag, so the responder never
// applies it and the requester treats it as lost; a corrupted Report
// likewise. Both stay consistent and carry on.
TEST_F(TwoAgents, CorruptedFramesThroughTheCodec) {
  Agent i(0, {1}, xi0, P0()), j(1, {0}, xj0, P0());
  Joint ref({xi0, xj0}, {P0(), P0()});
  auto send = [&](Agent& rqa, Agent& rsa, uint8_t seq, double z, int corrupt /*0 none, 1 final, 2 report*/) {
    uwb_pw_request_t rq{};
    ASSERT_EQ(uwb_pw_begin(&rqa.pw, 0, seq, rqa.x.data(), rqa.P.data(), &rq), UWB_PW_OK);
    uwb_pw_req_a_msg_t ma;
    uwb_pw_req_b_msg_t mb;
    uwb_pw_request_to_wire(&rq, &ma, &mb);
    uint8_t fa[UWB_PW_REQ_A_BYTES], fb[UWB_PW_REQ_B_FRAME_BYTES], fr[UWB_PW_REPORT_FRAME_BYTES];
    uwb_auth_key_t key{0x0123456789abcdefull, 0xfedcba9876543210ull};
    ASSERT_EQ(uwb_pw_req_a_encode(&ma, fa, sizeof fa), static_cast<int>(sizeof fa));
    ASSERT_EQ(uwb_pw_req_b_encode(&mb, fb, sizeof fb), static_cast<int>(UWB_PW_REQ_B_BYTES));
    ASSERT_EQ(uwb_auth_seal(&key, fb, UWB_PW_REQ_B_BYTES, sizeof fb, 2u * seq, 0u), static_cast<int>(sizeof fb));
    if (corrupt == 1) fb[40] ^= 0x10;
    uwb_pw_req_a_msg_t da;
    uwb_pw_req_b_msg_t db;
    ASSERT_EQ(uwb_pw_req_a_decode(fa, sizeof fa, &da), 0);
    uwb_pw_observe(&rsa.pw, da.h.sender_id, da.h.gen, da.h.flags);
    uint32_t ctr = 0;
    const int body_b = uwb_auth_open(&key, fb, sizeof fb, 0u, &ctr);
    if (body_b < 0 || uwb_pw_req_b_decode(fb, static_cast<size_t>(body_b), &db) != 0) {
      uwb_pw_abort(&rqa.pw, 1);
      return;
    }
    uwb_pw_request_t got{};
    ASSERT_EQ(uwb_pw_request_from_wire(&da, &db, &got), 0);
    uwb_pw_report_t rep{};
    ASSERT_EQ(Respond(rsa, got, z, rep), UWB_PW_OK);
    uwb_pw_report_msg_t mr;
    uwb_pw_report_to_wire(&rep, &mr);
    ASSERT_EQ(uwb_pw_report_encode(&mr, fr, sizeof fr), static_cast<int>(UWB_PW_REPORT_BYTES));
    ASSERT_EQ(uwb_auth_seal(&key, fr, UWB_PW_REPORT_BYTES, sizeof fr, 2u * seq + 1u, 2u * seq), static_cast<int>(sizeof fr));
    if (corrupt == 2) fr[50] ^= 0x01;
    uwb_pw_report_msg_t dr;
    const int body_r = uwb_auth_open(&key, fr, sizeof fr, 2u * seq, &ctr);
    if (body_r < 0 || uwb_pw_report_decode(fr, static_cast<size_t>(body_r), &dr) != 0) {
      uwb_pw_abort(&rqa.pw, 1);
      return;
    }
    uwb_pw_report_t back{};
    uwb_pw_report_from_wire(&dr, &back);
    ASSERT_EQ(Finish(rqa, back), UWB_PW_OK);
  };
  // float32 on the wire: compare to a joint filter fed the same rounded numbers
  // is not possible from outside, so the tolerance is float rounding.
  send(i, j, 1, 5.6, 0);
  ref.range(0, 1, 5.6, {0, 1});
  send(j, i, 2, 5.5, 1);  // Final corrupted: nobody applied it
  send(i, j, 3, 5.45, 0);
  ref.range(0, 1, 5.45, {0, 1});
  send(i, j, 4, 5.4, 2);  // Report corrupted: only j applied it
  ref.range(0, 1, 5.4, {1});
  send(j, i, 5, 5.35, 0);  // j's certain count settles i
  ref.range(0, 1, 5.35, {0, 1});
  send(i, j, 6, 5.3, 0);
  ref.range(0, 1, 5.3, {0, 1});
  ExpectPairMatches(i, j, 0, 1, ref, 0, 1, 2e-6);
  EXPECT_EQ(i.pw.count.resolved_not + j.pw.count.resolved_not, 1u);
  EXPECT_EQ(i.pw.count.resolved_committed, 1u);
  EXPECT_EQ(i.pw.count.desync + j.pw.count.desync, 0u);
}

TEST(Pairwise, RefusesDegenerateAndForeignInput) {
  Vec x0 = Vec::Zero();
  Agent i(0, {1}, x0, P0()), j(1, {0}, x0, P0());
  uwb_pw_request_t rq{};
  ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 1, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
  EXPECT_EQ(uwb_pw_begin(&i.pw, 0, 2, i.x.data(), i.P.data(), &rq), UWB_PW_BUSY);
  uwb_pw_report_t rep{};
  const Mat Pj = j.P;
  EXPECT_EQ(Respond(j, rq, 1.0, rep), UWB_PW_SKIP_COINCIDENT);
  EXPECT_EQ(j.P, Pj);
  EXPECT_EQ(rep.flags & UWB_PW_FLAG_COMMITTED, 0);
  // the NAK ends i's exchange without touching anything
  const Mat Pi = i.P;
  EXPECT_EQ(Finish(i, rep), UWB_PW_NAK);
  EXPECT_EQ(i.P, Pi);
  EXPECT_EQ(Finish(i, rep), UWB_PW_STALE);
  // a request to someone else, a negative range, a NaN estimate
  j.x(0) = 3.0;
  ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 3, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
  uwb_pw_request_t other = rq;
  other.dest_id = 9;
  EXPECT_EQ(Respond(j, other, 3.0, rep), UWB_PW_BAD_ARG);
  EXPECT_EQ(Respond(j, rq, -1.0, rep), UWB_PW_BAD_ARG);
  uwb_pw_request_t nan = rq;
  nan.x_m = std::nan("");
  EXPECT_EQ(Respond(j, nan, 3.0, rep), UWB_PW_SKIP_NONFINITE);
  EXPECT_EQ(j.P, Pj);
  // a report for another exchange is ignored
  uwb_pw_report_t stale = rep;
  stale.seq = 77;
  EXPECT_EQ(Finish(i, stale), UWB_PW_STALE);
  EXPECT_EQ(Respond(j, rq, 3.0, rep), UWB_PW_OK);
  EXPECT_EQ(Finish(i, rep), UWB_PW_OK);
  // gen mismatch on an unflagged request: refused, counted
  uwb_pw_request_t bad{};
  ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 4, i.x.data(), i.P.data(), &bad), UWB_PW_OK);
  bad.gen = static_cast<uint8_t>(bad.gen + 5);
  EXPECT_EQ(Respond(j, bad, 3.0, rep), UWB_PW_REFUSED);
  EXPECT_EQ(j.pw.count.desync, 1u);
  EXPECT_STREQ(uwb_pw_status_name(UWB_PW_REFUSED), "refused");
}

// The second-order term (uwb_pw_agent_t.second_order, joint_terms): with a relative prior wide across
// the line of sight, the measured range's mean and spread are those of |d u + e|, e ~ N(0, P_i + P_j),
// which a fine grid integrates here; both ends use the same S; off, the update is first order exactly.
TEST(Pairwise, SecondOrderTermIsTheRangesMeanAndSpread) {
  const double d = 2.0, sa = 0.1, sp = 0.6;  // relative sigmas along and across the line of sight
  Vec xi = Vec::Zero(), xj = Vec::Zero();
  xi(0) = d;  // i at (d, 0), j at the origin: u along x, the cross direction y
  Mat P = P0();
  P(0, 0) = 0.5 * sa * sa;
  P(1, 1) = 0.5 * sp * sp;
  P(0, 1) = P(1, 0) = 0;
  // E and Var of |d u + e| on a grid over +-8 sigma
  const int m = 401;
  double w_sum = 0, m1 = 0, m2 = 0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) {
      const double ex = sa * (16.0 * a / (m - 1) - 8.0), ey = sp * (16.0 * b / (m - 1) - 8.0);
      const double w = std::exp(-0.5 * (ex * ex / (sa * sa) + ey * ey / (sp * sp)));
      const double r = std::hypot(d + ex, ey);
      w_sum += w;
      m1 += w * r;
      m2 += w * r * r;
    }
  const double mean = m1 / w_sum, var = m2 / w_sum - mean * mean;
  const double r_twr = kSigmaTwr * kSigmaTwr;
  double nu[2], spread[2];
  for (int second : {0, 1}) {
    Agent i(0, {1}, xi, P), j(1, {0}, xj, P);
    i.pw.second_order = j.pw.second_order = static_cast<uint8_t>(second);
    uwb_pw_request_t rq{};
    ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 1, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
    uwb_pw_report_t rep{};
    uwb_pw_scalar_t uj{}, ui{};
    uwb_pw_staged_t sj{}, si{};
    ASSERT_EQ(uwb_pw_respond_staged(&j.pw, &rq, mean, kSigmaTwr, j.x.data(), j.P.data(), &rep, &uj, &sj), UWB_PW_OK);
    uwb_pw_commit(&j.pw, &sj, &rep);
    ASSERT_EQ(uwb_pw_finish_staged(&i.pw, &rep, kSigmaTwr, i.P.data(), &ui, &si), UWB_PW_OK);
    EXPECT_NEAR(si.s, sj.s, 1e-12);  // the pair's S, the same at both ends
    EXPECT_NEAR(ui.innovation, uj.innovation, 1e-12);
    nu[second] = uj.innovation;
    spread[second] = sj.s - r_twr;
  }
  // Off: first order exactly (the innovation is the range's mean bias, S the spread along u only).
  EXPECT_NEAR(nu[0], mean - d, 1e-12);
  EXPECT_NEAR(spread[0], sa * sa, 1e-12);
  EXPECT_GT(nu[0], 0.07);
  // On: z at the range's mean is (nearly) no innovation, and S is much closer to the range's spread
  // (what is left are the next orders, e.g. -12 s_perp^3 / (8 d^4) of the variance).
  EXPECT_LT(std::fabs(nu[1]), 0.1 * nu[0]);
  EXPECT_LT(std::fabs(spread[1] - var), 0.4 * std::fabs(spread[0] - var));
}

// Three agents: the factor toward the third peer is corrected only locally
// (Luft's approximation), so the scheme is no longer the joint filter. It
// must still be consistent: Monte-Carlo NEES of every agent near 2 (truth
// drawn from the prior, noise from the models the filters assume).
TEST(Pairwise, ThreeAgentsConsistentMonteCarlo) {
  const int trials = 300;
  std::mt19937 gen(11);
  std::normal_distribution<double> n01(0, 1);
  double nees_sum = 0, joint_gap = 0;
  int count = 0;
  for (int t = 0; t < trials; ++t) {
    std::vector<Vec> est(3), tru(3);
    Vec centres[3];
    centres[0] << -3, 0, 0, 0, 0, 0;
    centres[1] << 3, 1, 0, 0, 0, 0;
    centres[2] << 0, -3, 0, 0, 0, 0;
    const Eigen::LLT<Mat> l(P0());
    std::vector<Agent> ag;
    ag.reserve(3);
    for (int a = 0; a < 3; ++a) {
      Vec w;
      for (int k = 0; k < kN; ++k) w(k) = n01(gen);
      tru[a] = centres[a] + l.matrixL() * w;
      std::vector<uint8_t> peers;
      for (int b = 0; b < 3; ++b)
        if (b != a) peers.push_back(static_cast<uint8_t>(b));
      ag.emplace_back(static_cast<uint8_t>(a), peers, centres[a], P0());
    }
    Joint ref({centres[0], centres[1], centres[2]}, {P0(), P0(), P0()});
    uint8_t seq = 0;
    const double dt = 0.004;
    const Eigen::LLT<Mat> lq(Q(dt));
    for (int step = 0; step < 300; ++step) {
      for (int a = 0; a < 3; ++a) {
        Vec w;
        for (int k = 0; k < kN; ++k) w(k) = n01(gen);
        tru[a] = F(dt) * tru[a] + lq.matrixL() * w;
        ag[a].predict(dt, 0, 0);
        ref.predict(a, dt, 0, 0);
      }
      if (step % 30 == 5) {  // agent 0 alone hears anchors
        const Vec h = TdoaRow(ag[0].x, -12, -3, 12, 3);
        const double z = h.dot(tru[0]) + 0.22 * n01(gen);
        ag[0].private_update(h, z, 0.0484);
        ref.private_update(0, h, z, 0.0484);
      }
      if (step % 10 == 0) {
        const int a = (step / 10) % 3, b = (a + 1 + (step / 30) % 2) % 3;
        const double z = (tru[a].head<2>() - tru[b].head<2>()).norm() + kSigmaTwr * n01(gen);
        Exchange(ag[a], ag[b], seq++, z);
        ref.range(a, b, z, {a, b});
      }
    }
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector2d e = tru[a].head<2>() - ag[a].x.head<2>();
      nees_sum += e.dot(ag[a].P.topLeftCorner<2, 2>().inverse() * e);
      joint_gap += (ag[a].x - ref.X.segment<kN>(kN * a)).head<2>().norm();
      ++count;
    }
  }
  const double nees = nees_sum / count;
  // 900 samples of a chi^2(2): the mean has sd 2/sqrt(900) ~ 0.067
  EXPECT_GT(nees, 1.6);
  EXPECT_LT(nees, 2.4) << "pairwise with 3 agents over-confident";
  // and it is not the joint filter any more (the test could tell them apart)
  EXPECT_GT(joint_gap / count, 1e-6);
}

// Eight agents on a 4 m circle, one range exchange every 4 ms (each agent
// requests 31 times a second and answers as often), only agent 0 hearing
// anchors (every 0.12 s): the swarm drifts together and the true
// cross-covariances are large, while Luft's local correction of the factors
// toward the other peers keeps shrinking them, so plain Luft (window 0) counts
// the shared drift again with every range and becomes over-confident (NEES
// about 14 here). The CI weight over time (uwb_pairwise.h, docs/ranging.md)
// must bring it back near 2 with about the same error.
struct SwarmMc {
  double nees = 0, rmse_m = 0;
  long failed = 0;
};

SwarmMc EightAgentSwarm(double window_s) {
  constexpr int n = 8, trials = 20, steps = 400;  // 0.2 s here in Release, ~11 s CPU under ASan (Debug)
  std::mt19937 gen(11);
  std::normal_distribution<double> n01(0, 1);
  const Eigen::LLT<Mat> l(P0());
  const double dt = 0.004;
  const Eigen::LLT<Mat> lq(Q(dt));
  SwarmMc out;
  double se = 0;
  int count = 0;
  for (int t = 0; t < trials; ++t) {
    std::vector<Vec> tru(n);
    std::vector<Agent> ag;
    ag.reserve(n);
    for (int a = 0; a < n; ++a) {
      Vec c = Vec::Zero();
      c(0) = 4 * std::cos(2 * kPi * a / n);
      c(1) = 4 * std::sin(2 * kPi * a / n);
      Vec w;
      for (int k = 0; k < kN; ++k) w(k) = n01(gen);
      tru[a] = c + l.matrixL() * w;
      std::vector<uint8_t> ids;
      for (int b = 0; b < n; ++b)
        if (b != a) ids.push_back(static_cast<uint8_t>(b));
      ag.emplace_back(static_cast<uint8_t>(a), ids, c, P0());
      ag.back().pw.window_s = window_s;
    }
    uint8_t seq = 0;
    for (int step = 0; step < steps; ++step) {
      for (int a = 0; a < n; ++a) {
        Vec w;
        for (int k = 0; k < kN; ++k) w(k) = n01(gen);
        tru[a] = F(dt) * tru[a] + lq.matrixL() * w;
        ag[a].predict(dt, 0, 0);
      }
      if (step % 30 == 5) {
        const Vec h = TdoaRow(ag[0].x, -12, -3, 12, 3);
        ag[0].private_update(h, h.dot(tru[0]) + 0.22 * n01(gen), 0.0484);
      }
      // round robin: requester step % n, each time the next peer
      const int a = step % n, b = (a + 1 + (step / n) % (n - 1)) % n;
      const double z = (tru[a].head<2>() - tru[b].head<2>()).norm() + kSigmaTwr * n01(gen);
      uwb_pw_request_t rq{};
      uwb_pw_report_t rep{};
      const int peer = uwb_pw_find_peer(&ag[a].pw, static_cast<uint8_t>(b));
      if (uwb_pw_begin(&ag[a].pw, static_cast<uint16_t>(peer), seq++, ag[a].x.data(), ag[a].P.data(), &rq) !=
              UWB_PW_OK ||
          Respond(ag[b], rq, z, rep) != UWB_PW_OK || Finish(ag[a], rep) != UWB_PW_OK) {
        ++out.failed;
      }
    }
    for (int a = 0; a < n; ++a) {
      const Eigen::Vector2d e = tru[a].head<2>() - ag[a].x.head<2>();
      out.nees += e.dot(ag[a].P.topLeftCorner<2, 2>().inverse() * e);
      se += e.squaredNorm();
      ++count;
    }
  }
  out.nees /= count;
  out.rmse_m = std::sqrt(se / count);
  return out;
}

TEST(Pairwise, EightAgentsFastRangingConsistentWithCiWeight) {
  const SwarmMc luft = EightAgentSwarm(0.0);
  const SwarmMc ci = EightAgentSwarm(UWB_PW_CI_WINDOW_S);
  std::printf("8 agents, 31 Hz each, one hears anchors: plain Luft NEES %.2f RMSE %.3f m; CI-weighted NEES %.2f RMSE %.3f m\n",
              luft.nees, luft.rmse_m, ci.nees, ci.rmse_m);
  EXPECT_EQ(luft.failed, 0);
  EXPECT_EQ(ci.failed, 0);
  // Luft's correction alone: over-confident (the case the weight exists for)
  EXPECT_GT(luft.nees, 5.0) << "plain Luft was expected to fail here; the test no longer tells the two apart";
  // with the weight: 160 samples (correlated within a trial), near 2, not far below
  EXPECT_LT(ci.nees, 2.6) << "CI-weighted pairwise over-confident with 8 agents";
  EXPECT_GT(ci.nees, 1.1) << "CI-weighted pairwise far too conservative";
  // and it pays little for it
  EXPECT_LT(ci.rmse_m, 1.25 * luft.rmse_m);
}

// The weight itself: 1 with a single peer or a window of 0, since/window
// otherwise (floored), carried by the request, min of both ends in the report.
TEST(Pairwise, CiWeightRuleAndItsTransport) {
  Vec x0 = Vec::Zero(), x1 = Vec::Zero();
  x1(0) = 3;
  {
    Agent i(0, {1}, x0, P0()), j(1, {0}, x1, P0());
    i.predict(0.004, 0, 0);
    uwb_pw_request_t rq{};
    ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 1, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
    EXPECT_EQ(rq.omega, 1.0) << "two agents: Luft exactly";
    uwb_pw_report_t rep{};
    ASSERT_EQ(Respond(j, rq, 3.0, rep), UWB_PW_OK);
    EXPECT_EQ(rep.omega, 1.0);
    ASSERT_EQ(Finish(i, rep), UWB_PW_OK);
  }
  Agent i(0, {1, 2, 3}, x0, P0()), j(1, {0, 2, 3}, x1, P0());
  const double window = UWB_PW_CI_WINDOW_S * 2;  // W = window_s (n_peers - 1): two third parties
  EXPECT_EQ(i.pw.window_s, static_cast<uwb_real>(UWB_PW_CI_WINDOW_S));
  uwb_pw_request_t rq{};
  ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 1, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
  EXPECT_EQ(rq.omega, 1.0) << "first range after init";
  uwb_pw_report_t rep{};
  ASSERT_EQ(Respond(j, rq, 3.0, rep), UWB_PW_OK);
  ASSERT_EQ(Finish(i, rep), UWB_PW_OK);
  EXPECT_EQ(i.pw.since_s, 0.0);
  EXPECT_EQ(j.pw.since_s, 0.0);
  i.predict(0.2 * window, 0, 0);
  j.predict(0.2 * window, 0, 0);
  j.predict(0.2 * window, 0, 0);  // j's clock runs ahead: i's weight is the smaller
  ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 2, i.x.data(), i.P.data(), &rq), UWB_PW_OK);
  EXPECT_NEAR(rq.omega, 0.2, 1e-6);
  EXPECT_EQ(rq.omega, static_cast<double>(static_cast<float>(rq.omega))) << "the value the frame carries";
  ASSERT_EQ(Respond(j, rq, 3.0, rep), UWB_PW_OK);
  EXPECT_EQ(rep.omega, rq.omega) << "min of both ends";
  // the frames carry it; a weight outside (0, 1] is refused by the codec
  uwb_pw_req_a_msg_t fa;
  uwb_pw_req_b_msg_t fb;
  uwb_pw_request_to_wire(&rq, &fa, &fb);
  uint8_t buf[UWB_PW_REQ_B_BYTES];
  ASSERT_EQ(uwb_pw_req_b_encode(&fb, buf, sizeof buf), static_cast<int>(UWB_PW_REQ_B_BYTES));
  uwb_pw_req_b_msg_t back{};
  ASSERT_EQ(uwb_pw_req_b_decode(buf, sizeof buf, &back), 0);
  EXPECT_EQ(back.omega, fb.omega);
  fb.omega = 0.0f;
  EXPECT_EQ(uwb_pw_req_b_encode(&fb, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  fb.omega = 1.5f;
  EXPECT_EQ(uwb_pw_req_b_encode(&fb, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  // a committed report with an invalid weight: our half is skipped, the exchange ends
  rep.omega = 0;
  uwb_pw_scalar_t u{};
  EXPECT_EQ(uwb_pw_finish(&i.pw, &rep, kSigmaTwr, i.P.data(), &u), UWB_PW_SKIP_NONFINITE);
  EXPECT_EQ(i.pw.pending.active, 0);
  // and the floor: two ranges in the same instant
  j.pw.since_s = 0;
  rq.omega = 1;
  uwb_pw_request_t rq2{};
  i.pw.since_s = 0;
  ASSERT_EQ(uwb_pw_begin(&i.pw, 0, 3, i.x.data(), i.P.data(), &rq2), UWB_PW_OK);
  EXPECT_EQ(rq2.omega, static_cast<uwb_real>(UWB_PW_OMEGA_MIN));
  uwb_pw_abort(&i.pw, 0);
}

}  // namespace
