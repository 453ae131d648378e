// Peer message codec (wire version 3): round trip, byte layout, rejection of
// short, oversized, old-version and nonsense frames; integrity is the
// authentication trailer's (uwb_auth.h, test_uwb_auth.cpp; sealed frames here).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

extern "C" {
#include "uwb_auth.h"
#include "uwb_peer_msg.h"
}

namespace {

uwb_peer_msg_t Sample() {
  uwb_peer_msg_t m{};
  m.sender_id = 7;
  m.dest_id = 3;
  m.seq = 200;
  m.t_tx_poll_ticks = 0xFFFFFFFF00ull;  // near the 40-bit wrap
  m.t_rx_answer_ticks = 0x0000001234ull;
  m.t_tx_final_ticks = 0x0005061234ull;  // Da = 0x05060000
  m.x_m = -7.25f;
  m.y_m = 2.5f;
  m.pxx_m2 = 0.04f;
  m.pxy_m2 = -0.01f;
  m.pyy_m2 = 0.09f;
  m.flags = UWB_PEER_MSG_FLAG_COV_VALID | UWB_PEER_MSG_FLAG_POS_VALID;
  return m;
}

std::vector<uint8_t> Encode(const uwb_peer_msg_t &m) {
  std::vector<uint8_t> buf(UWB_PEER_MSG_BYTES);
  EXPECT_EQ(uwb_peer_msg_encode(&m, buf.data(), buf.size()), static_cast<int>(UWB_PEER_MSG_BYTES));
  return buf;
}

TEST(UwbPeerMsg, FitsDw1000FrameWithTheAuthenticationTrailer) {
  static_assert(UWB_PEER_MSG_FRAME_BYTES + 2 <= 127, "must fit a standard DW1000 frame with its FCS");
  EXPECT_EQ(UWB_PEER_MSG_BYTES, 33u);
  EXPECT_EQ(UWB_PEER_MSG_FRAME_BYTES, 45u);
  EXPECT_EQ(UWB_PEER_MSG_VERSION, 0xC4u);
}

TEST(UwbPeerMsg, Crc16KnownAnswer) {
  const char *s = "123456789";
  EXPECT_EQ(uwb_crc16_ccitt(reinterpret_cast<const uint8_t *>(s), 9), 0x29B1);
}

TEST(UwbPeerMsg, RoundTripKeepsTheDsTwrDifferencesExactly) {
  const auto m = Sample();
  const auto buf = Encode(m);
  uwb_peer_msg_t out{};
  ASSERT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), 0);
  EXPECT_EQ(out.sender_id, m.sender_id);
  EXPECT_EQ(out.dest_id, m.dest_id);
  EXPECT_EQ(out.seq, m.seq);
  // relative to the Poll's departure: Ra and Da, modulo 2^40
  EXPECT_EQ(out.t_tx_poll_ticks, 0u);
  EXPECT_EQ(out.t_rx_answer_ticks, (m.t_rx_answer_ticks - m.t_tx_poll_ticks) & UWB_TICKS_MASK_40);
  EXPECT_EQ((out.t_tx_final_ticks - out.t_rx_answer_ticks) & UWB_TICKS_MASK_40,
            (m.t_tx_final_ticks - m.t_rx_answer_ticks) & UWB_TICKS_MASK_40);
  EXPECT_EQ(out.x_m, m.x_m);
  EXPECT_EQ(out.y_m, m.y_m);
  EXPECT_EQ(out.pxx_m2, m.pxx_m2);
  EXPECT_EQ(out.pxy_m2, m.pxy_m2);
  EXPECT_EQ(out.pyy_m2, m.pyy_m2);
  EXPECT_EQ(out.flags, m.flags);
}

TEST(UwbPeerMsg, ExplicitLittleEndianLayout) {
  const auto buf = Encode(Sample());
  EXPECT_EQ(buf[0], UWB_PEER_MSG_VERSION);
  EXPECT_EQ(buf[1], 7);
  EXPECT_EQ(buf[2], 3);
  EXPECT_EQ(buf[3], 200);
  const uint8_t ra[4] = {0x34, 0x13, 0x00, 0x00};  // 0x1234 + 0x100 over the wrap
  EXPECT_EQ(0, std::memcmp(&buf[4], ra, 4));
  const uint8_t da[4] = {0x00, 0x00, 0x06, 0x05};
  EXPECT_EQ(0, std::memcmp(&buf[8], da, 4));
  // -7.25f = 0xC0E80000
  const uint8_t x[4] = {0x00, 0x00, 0xE8, 0xC0};
  EXPECT_EQ(0, std::memcmp(&buf[12], x, 4));
  EXPECT_EQ(buf[32], UWB_PEER_MSG_FLAG_COV_VALID | UWB_PEER_MSG_FLAG_POS_VALID);
}

TEST(UwbPeerMsg, TimestampDeltasBeyond32BitsAreRefused) {
  auto m = Sample();
  m.t_tx_final_ticks = m.t_rx_answer_ticks + 0x100000000ull;  // 67 ms: no exchange lasts that long
  uint8_t buf[UWB_PEER_MSG_BYTES];
  EXPECT_EQ(uwb_peer_msg_encode(&m, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
}

TEST(UwbPeerMsg, EncodeRejectsSmallBufferAndBadFields) {
  auto m = Sample();
  uint8_t buf[UWB_PEER_MSG_BYTES + 4];
  std::memset(buf, 0xEE, sizeof buf);
  EXPECT_EQ(uwb_peer_msg_encode(&m, buf, UWB_PEER_MSG_BYTES - 1), UWB_PEER_MSG_ERR_SHORT);
  EXPECT_EQ(buf[0], 0xEE);  // untouched on error
  EXPECT_EQ(uwb_peer_msg_encode(nullptr, buf, sizeof buf), UWB_PEER_MSG_ERR_ARG);
  EXPECT_EQ(uwb_peer_msg_encode(&m, nullptr, sizeof buf), UWB_PEER_MSG_ERR_ARG);
  EXPECT_EQ(uwb_peer_msg_encode(&m, buf, sizeof buf), static_cast<int>(UWB_PEER_MSG_BYTES));
  m.y_m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(uwb_peer_msg_encode(&m, buf, sizeof buf), UWB_PEER_MSG_ERR_NONFINITE);
  m = Sample();
  m.flags = 0x80;
  EXPECT_EQ(uwb_peer_msg_encode(&m, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  m = Sample();
  m.pxx_m2 = -0.1f;
  EXPECT_EQ(uwb_peer_msg_encode(&m, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  m.flags = UWB_PEER_MSG_FLAG_POS_VALID;  // covariance not carried: its sign is irrelevant
  EXPECT_EQ(uwb_peer_msg_encode(&m, buf, sizeof buf), static_cast<int>(UWB_PEER_MSG_BYTES));
}

TEST(UwbPeerMsg, DecodeRejectsShortAndOversized) {
  auto buf = Encode(Sample());
  uwb_peer_msg_t out{};
  for (size_t len = 0; len < buf.size(); len++) {
    EXPECT_EQ(uwb_peer_msg_decode(buf.data(), len, &out), UWB_PEER_MSG_ERR_SHORT) << len;
  }
  buf.push_back(0);
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_OVERSIZED);
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), 127, &out), UWB_PEER_MSG_ERR_OVERSIZED);
  EXPECT_EQ(uwb_peer_msg_decode(nullptr, 33, &out), UWB_PEER_MSG_ERR_ARG);
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), 33, nullptr), UWB_PEER_MSG_ERR_ARG);
}

// Integrity is the trailer's: every single bit flip of a sealed Final is refused.
TEST(UwbPeerMsg, EverySingleBitFlipOfASealedFinalIsRefused) {
  uint8_t k[16] = {9, 8, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6};
  uwb_auth_key_t key;
  uwb_auth_key_from_bytes(&key, k);
  auto good = Encode(Sample());
  good.resize(UWB_PEER_MSG_FRAME_BYTES);
  ASSERT_EQ(uwb_auth_seal(&key, good.data(), UWB_PEER_MSG_BYTES, good.size(), 42u, 41u),
            static_cast<int>(UWB_PEER_MSG_FRAME_BYTES));
  uint32_t ctr = 0;
  ASSERT_EQ(uwb_auth_open(&key, good.data(), good.size(), 41u, &ctr), static_cast<int>(UWB_PEER_MSG_BYTES));
  for (size_t byte = 0; byte < good.size(); byte++) {
    for (int bit = 0; bit < 8; bit++) {
      auto bad = good;
      bad[byte] ^= static_cast<uint8_t>(1u << bit);
      EXPECT_EQ(uwb_auth_open(&key, bad.data(), bad.size(), 41u, &ctr), UWB_AUTH_ERR_FORGED)
          << "byte " << byte << " bit " << bit;
    }
  }
}

TEST(UwbPeerMsg, OldVersionsAreRefusedAsSuch) {
  auto buf = Encode(Sample());
  uwb_peer_msg_t out{};
  for (uint8_t old : {0xC1, 0xC2, 0xC3, 0xA1, 0xA2, 0xA3}) {
    buf[0] = old;
    EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_OLD_VERSION) << int(old);
    EXPECT_TRUE(uwb_frame_type_is_old(old));
  }
  buf[0] = 0x55;
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_VERSION);
  EXPECT_FALSE(uwb_frame_type_is_old(UWB_PEER_MSG_VERSION));
}

TEST(UwbPeerMsg, DecodeRejectsNonFiniteBadFieldsAndSelfAddressed) {
  uwb_peer_msg_t out{};
  out.sender_id = 99;
  auto buf = Encode(Sample());
  buf[12 + 3] = 0x7F;  // x = 0x7F E8 .. with exponent all ones: NaN
  buf[12 + 2] = 0xC0;
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_NONFINITE);
  buf = Encode(Sample());
  buf[32] = 0x04;
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_FIELD);
  buf = Encode(Sample());
  buf[2] = buf[1];  // sender = destination
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  EXPECT_EQ(out.sender_id, 99);  // untouched on error
}

TEST(UwbPeerMsg, PlausibilityRefusesWhatNoHonestPeerSends) {
  uwb_plausible_t p;
  uwb_plausible_default(&p);
  auto m = Sample();
  EXPECT_EQ(uwb_peer_msg_plausible(&p, &m), 0);
  m.x_m = 1.0e6f;  // 1,000 km
  EXPECT_EQ(uwb_peer_msg_plausible(&p, &m), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  m = Sample();
  m.pxy_m2 = 0.07f;  // 0.04 * 0.09 - 0.07^2 < 0: not positive definite
  EXPECT_EQ(uwb_peer_msg_plausible(&p, &m), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  m = Sample();
  m.pxx_m2 = 1e-9f;  // below the estimator's floor
  EXPECT_EQ(uwb_peer_msg_plausible(&p, &m), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  m = Sample();
  m.pyy_m2 = 1e9f;
  EXPECT_EQ(uwb_peer_msg_plausible(&p, &m), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  m = Sample();
  m.dest_id = m.sender_id;
  EXPECT_EQ(uwb_peer_msg_plausible(&p, &m), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  m = Sample();
  m.flags = 0;  // nothing valid claimed: nothing to refuse
  m.x_m = 1.0e6f;
  EXPECT_EQ(uwb_peer_msg_plausible(&p, &m), 0);
  EXPECT_EQ(uwb_plausible_range(&p, 3.0f), 0);
  EXPECT_EQ(uwb_plausible_range(&p, -0.3f), 0);  // DS-TWR noise near 0
  EXPECT_EQ(uwb_plausible_range(&p, 1000.0f), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  uwb_plausible_set_area(&p, 0.0f, 10.0f, 0.0f, 10.0f);
  m = Sample();  // x = -7.25 is outside [0, 10]
  EXPECT_EQ(uwb_peer_msg_plausible(&p, &m), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  EXPECT_EQ(uwb_plausible_range(&p, 30.0f), UWB_PEER_MSG_ERR_IMPLAUSIBLE);  // 14.1 + 10 m
}

// ---- v2: the pairwise exchange's frames ----

uwb_pw_req_a_msg_t SampleA() {
  uwb_pw_req_a_msg_t m{};
  m.h = {UWB_PW_KIND_REQ_A, 4, 6, 17, 250, UWB_PW_FLAG_UNRESOLVED};
  m.x_m = -7.25f;
  m.y_m = 2.5f;
  for (int k = 0; k < 11; k++) m.pcol[k] = 0.01f * static_cast<float>(k + 1) * (k % 2 ? -1.0f : 1.0f);
  m.pcol[0] = 0.04f;
  m.pcol[2] = 0.09f;
  for (int k = 0; k < 12; k++) m.sigma_r01[k] = 0.5f - 0.1f * static_cast<float>(k);
  return m;
}

uwb_pw_req_b_msg_t SampleB() {
  uwb_pw_req_b_msg_t m{};
  m.h = {UWB_PW_KIND_REQ_B, 4, 6, 17, 250, 0};
  m.t_tx_poll_ticks = 0x0;
  m.t_rx_answer_ticks = 0x0000001234ull;
  m.t_tx_final_ticks = 0x0005061234ull;
  for (int k = 0; k < 24; k++) m.sigma_r25[k] = -1.0f + 0.07f * static_cast<float>(k);
  m.omega = 0.375f;
  return m;
}

uwb_pw_report_msg_t SampleR() {
  uwb_pw_report_msg_t m{};
  m.h = {UWB_PW_KIND_REPORT, 6, 4, 17, 251, UWB_PW_FLAG_COMMITTED};
  m.range_m = 4.75f;
  m.x_m = 1.5f;
  m.y_m = -0.25f;
  m.pxx_m2 = 0.02f;
  m.pxy_m2 = -0.003f;
  m.pyy_m2 = 0.03f;
  for (int k = 0; k < 12; k++) m.sigma_r01[k] = 0.125f * static_cast<float>(k) - 0.5f;
  m.omega = 0.25f;
  return m;
}

template <typename M, typename Enc>
std::vector<uint8_t> EncodeV2(const M &m, Enc enc, size_t bytes) {
  std::vector<uint8_t> buf(bytes);
  EXPECT_EQ(enc(&m, buf.data(), buf.size()), static_cast<int>(bytes));
  return buf;
}

TEST(UwbPeerMsgV2, SizesFitStandardDw1000Frames) {
  // raw frames (no 802.15.4 header) with the 12-byte trailer + 2-byte FCS <= 127
  static_assert(UWB_PW_REQ_A_FRAME_BYTES + 2 <= 127 && UWB_PW_REQ_B_FRAME_BYTES + 2 <= 127 &&
                    UWB_PW_REPORT_FRAME_BYTES + 2 <= 127,
                "");
  EXPECT_EQ(UWB_PW_REQ_A_BYTES, 106u);
  EXPECT_EQ(UWB_PW_REQ_B_BYTES, 112u);
  EXPECT_EQ(UWB_PW_REPORT_BYTES, 82u);
  EXPECT_EQ(UWB_PW_REQ_B_FRAME_BYTES, 124u);
}

TEST(UwbPeerMsgV2, RoundTripsAreBitExact) {
  const auto a = SampleA();
  const auto ba = EncodeV2(a, uwb_pw_req_a_encode, UWB_PW_REQ_A_BYTES);
  uwb_pw_req_a_msg_t da{};
  ASSERT_EQ(uwb_pw_req_a_decode(ba.data(), ba.size(), &da), 0);
  EXPECT_EQ(da.h.sender_id, 4);
  EXPECT_EQ(da.h.dest_id, 6);
  EXPECT_EQ(da.h.seq, 17);
  EXPECT_EQ(da.h.gen, 250);
  EXPECT_EQ(da.h.flags, UWB_PW_FLAG_UNRESOLVED);
  EXPECT_EQ(da.h.kind, UWB_PW_KIND_REQ_A);
  EXPECT_EQ(da.x_m, a.x_m);
  EXPECT_EQ(0, std::memcmp(da.pcol, a.pcol, sizeof a.pcol));
  EXPECT_EQ(0, std::memcmp(da.sigma_r01, a.sigma_r01, sizeof a.sigma_r01));

  const auto b = SampleB();
  const auto bb = EncodeV2(b, uwb_pw_req_b_encode, UWB_PW_REQ_B_BYTES);
  uwb_pw_req_b_msg_t db{};
  ASSERT_EQ(uwb_pw_req_b_decode(bb.data(), bb.size(), &db), 0);
  EXPECT_EQ(db.t_tx_poll_ticks, b.t_tx_poll_ticks);
  EXPECT_EQ(db.t_rx_answer_ticks, b.t_rx_answer_ticks);
  EXPECT_EQ(db.t_tx_final_ticks, b.t_tx_final_ticks);
  EXPECT_EQ(0, std::memcmp(db.sigma_r25, b.sigma_r25, sizeof b.sigma_r25));
  EXPECT_EQ(db.omega, b.omega);

  const auto r = SampleR();
  const auto br = EncodeV2(r, uwb_pw_report_encode, UWB_PW_REPORT_BYTES);
  uwb_pw_report_msg_t dr{};
  ASSERT_EQ(uwb_pw_report_decode(br.data(), br.size(), &dr), 0);
  EXPECT_EQ(dr.range_m, r.range_m);
  EXPECT_EQ(dr.pxy_m2, r.pxy_m2);
  EXPECT_EQ(dr.h.flags, UWB_PW_FLAG_COMMITTED);
  EXPECT_EQ(0, std::memcmp(dr.sigma_r01, r.sigma_r01, sizeof r.sigma_r01));
  EXPECT_EQ(dr.omega, r.omega);
}

TEST(UwbPeerMsgV2, LittleEndianHeaderAndBody) {
  const auto ba = EncodeV2(SampleA(), uwb_pw_req_a_encode, UWB_PW_REQ_A_BYTES);
  const uint8_t hdr[6] = {UWB_PW_TYPE_REQ_A, 4, 6, 17, UWB_PW_FLAG_UNRESOLVED, 250};
  EXPECT_EQ(0, std::memcmp(ba.data(), hdr, 6));
  const uint8_t x[4] = {0x00, 0x00, 0xE8, 0xC0};  // -7.25f
  EXPECT_EQ(0, std::memcmp(&ba[6], x, 4));
  const auto bb = EncodeV2(SampleB(), uwb_pw_req_b_encode, UWB_PW_REQ_B_BYTES);
  const uint8_t da[4] = {0x00, 0x00, 0x06, 0x05};
  EXPECT_EQ(0, std::memcmp(&bb[8], da, 4));
  const uint8_t omega[4] = {0x00, 0x00, 0xC0, 0x3E};  // 0.375f, after the 24 factor floats
  EXPECT_EQ(0, std::memcmp(&bb[108], omega, 4));
  const auto br = EncodeV2(SampleR(), uwb_pw_report_encode, UWB_PW_REPORT_BYTES);
  const uint8_t quarter[4] = {0x00, 0x00, 0x80, 0x3E};  // 0.25f
  EXPECT_EQ(0, std::memcmp(&br[78], quarter, 4));
}

TEST(UwbPeerMsgV2, RejectsShortOversizedOldAndOtherKinds) {
  auto br = EncodeV2(SampleR(), uwb_pw_report_encode, UWB_PW_REPORT_BYTES);
  uwb_pw_report_msg_t out{};
  out.range_m = 99.0f;
  for (size_t len = 0; len < br.size(); len++) {
    EXPECT_EQ(uwb_pw_report_decode(br.data(), len, &out), UWB_PEER_MSG_ERR_SHORT) << len;
  }
  br.push_back(0);
  EXPECT_EQ(uwb_pw_report_decode(br.data(), br.size(), &out), UWB_PEER_MSG_ERR_OVERSIZED);
  br.pop_back();
  br[0] = 0xC3;  // the version-2 pairwise frame
  EXPECT_EQ(uwb_pw_report_decode(br.data(), br.size(), &out), UWB_PEER_MSG_ERR_OLD_VERSION);
  br[0] = UWB_PW_TYPE_REQ_A;
  EXPECT_EQ(uwb_pw_report_decode(br.data(), br.size(), &out), UWB_PEER_MSG_ERR_KIND);
  br[0] = UWB_PW_TYPE_REPORT;
  br[2] = br[1];
  EXPECT_EQ(uwb_pw_report_decode(br.data(), br.size(), &out), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  EXPECT_EQ(out.range_m, 99.0f);  // untouched on error
  const auto v1 = Encode(Sample());
  uwb_pw_req_a_msg_t a{};
  EXPECT_EQ(uwb_pw_req_a_decode(v1.data(), v1.size(), &a), UWB_PEER_MSG_ERR_VERSION);
}

TEST(UwbPeerMsgV2, RejectsNonFiniteAndBadFieldsOnBothSides) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  uint8_t buf[UWB_PW_REQ_B_BYTES];
  std::memset(buf, 0xEE, sizeof buf);
  auto a = SampleA();
  a.sigma_r01[5] = inf;
  EXPECT_EQ(uwb_pw_req_a_encode(&a, buf, sizeof buf), UWB_PEER_MSG_ERR_NONFINITE);
  EXPECT_EQ(buf[0], 0xEE);
  a = SampleA();
  a.pcol[0] = -0.01f;  // negative variance
  EXPECT_EQ(uwb_pw_req_a_encode(&a, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  a = SampleA();
  a.h.flags = UWB_PW_FLAG_COMMITTED;  // a report flag on a request
  EXPECT_EQ(uwb_pw_req_a_encode(&a, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  a = SampleA();
  EXPECT_EQ(uwb_pw_req_a_encode(&a, buf, UWB_PW_REQ_A_BYTES - 1), UWB_PEER_MSG_ERR_SHORT);
  auto b = SampleB();
  b.sigma_r25[23] = nan;
  EXPECT_EQ(uwb_pw_req_b_encode(&b, buf, sizeof buf), UWB_PEER_MSG_ERR_NONFINITE);
  b = SampleB();
  for (const float w : {0.0f, -0.25f, 1.0001f}) {  // the CI weight must be in (0, 1]
    b.omega = w;
    EXPECT_EQ(uwb_pw_req_b_encode(&b, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD) << w;
  }
  b.omega = inf;
  EXPECT_EQ(uwb_pw_req_b_encode(&b, buf, sizeof buf), UWB_PEER_MSG_ERR_NONFINITE);
  auto r = SampleR();
  r.omega = 0.0f;
  EXPECT_EQ(uwb_pw_report_encode(&r, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  r.omega = nan;
  EXPECT_EQ(uwb_pw_report_encode(&r, buf, sizeof buf), UWB_PEER_MSG_ERR_NONFINITE);
  r = SampleR();
  r.range_m = -0.5f;
  EXPECT_EQ(uwb_pw_report_encode(&r, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  r = SampleR();
  r.pyy_m2 = nan;
  EXPECT_EQ(uwb_pw_report_encode(&r, buf, sizeof buf), UWB_PEER_MSG_ERR_NONFINITE);
  EXPECT_EQ(uwb_pw_report_encode(nullptr, buf, sizeof buf), UWB_PEER_MSG_ERR_ARG);
  // decode side: a frame carrying NaN is still refused
  auto bb = EncodeV2(SampleB(), uwb_pw_req_b_encode, UWB_PW_REQ_B_BYTES);
  bb[12 + 3] = 0x7F;
  bb[12 + 2] = 0xC0;
  uwb_pw_req_b_msg_t db{};
  EXPECT_EQ(uwb_pw_req_b_decode(bb.data(), bb.size(), &db), UWB_PEER_MSG_ERR_NONFINITE);
  EXPECT_EQ(uwb_pw_req_b_decode(nullptr, bb.size(), &db), UWB_PEER_MSG_ERR_ARG);
  // a report whose weight is 2: FIELD on decode
  auto br = EncodeV2(SampleR(), uwb_pw_report_encode, UWB_PW_REPORT_BYTES);
  const uint8_t two[4] = {0x00, 0x00, 0x00, 0x40};
  std::memcpy(&br[78], two, 4);
  uwb_pw_report_msg_t dr{};
  EXPECT_EQ(uwb_pw_report_decode(br.data(), br.size(), &dr), UWB_PEER_MSG_ERR_FIELD);
}

}  // namespace
