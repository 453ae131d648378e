// Peer message codec: round trip, byte layout, and rejection of short,
// oversized and corrupt frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

extern "C" {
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
  m.t_tx_final_ticks = 0x0102030405ull;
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

// Rewrite the CRC after a deliberate field change, to reach the field checks.
void Reseal(std::vector<uint8_t> &buf) {
  const uint16_t crc = uwb_crc16_ccitt(buf.data(), UWB_PEER_MSG_BYTES - 2);
  buf[UWB_PEER_MSG_BYTES - 2] = static_cast<uint8_t>(crc & 0xFF);
  buf[UWB_PEER_MSG_BYTES - 1] = static_cast<uint8_t>(crc >> 8);
}

TEST(UwbPeerMsg, FitsDw1000FrameWithMacHeader) {
  // 802.15.4 header with 64-bit addresses (21 bytes) + FCS (2) + payload <= 127
  static_assert(UWB_PEER_MSG_MAX_BYTES + 21 + 2 <= 127, "must fit a standard DW1000 frame");
  EXPECT_EQ(UWB_PEER_MSG_BYTES, 42u);
}

TEST(UwbPeerMsg, Crc16KnownAnswer) {
  const char *s = "123456789";
  EXPECT_EQ(uwb_crc16_ccitt(reinterpret_cast<const uint8_t *>(s), 9), 0x29B1);
}

TEST(UwbPeerMsg, RoundTrip) {
  const auto m = Sample();
  const auto buf = Encode(m);
  uwb_peer_msg_t out{};
  ASSERT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), 0);
  EXPECT_EQ(out.sender_id, m.sender_id);
  EXPECT_EQ(out.dest_id, m.dest_id);
  EXPECT_EQ(out.seq, m.seq);
  EXPECT_EQ(out.t_tx_poll_ticks, m.t_tx_poll_ticks);
  EXPECT_EQ(out.t_rx_answer_ticks, m.t_rx_answer_ticks);
  EXPECT_EQ(out.t_tx_final_ticks, m.t_tx_final_ticks);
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
  const uint8_t t_final[5] = {0x05, 0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(0, std::memcmp(&buf[14], t_final, 5));
  // -7.25f = 0xC0E80000
  const uint8_t x[4] = {0x00, 0x00, 0xE8, 0xC0};
  EXPECT_EQ(0, std::memcmp(&buf[19], x, 4));
  EXPECT_EQ(buf[39], UWB_PEER_MSG_FLAG_COV_VALID | UWB_PEER_MSG_FLAG_POS_VALID);
}

TEST(UwbPeerMsg, TimestampsAreMaskedTo40Bits) {
  auto m = Sample();
  m.t_tx_poll_ticks = 0xABCD'FFFF'FFFF'FFFFull;
  const auto buf = Encode(m);
  uwb_peer_msg_t out{};
  ASSERT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), 0);
  EXPECT_EQ(out.t_tx_poll_ticks, UWB_TICKS_MASK_40);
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
  EXPECT_EQ(uwb_peer_msg_decode(nullptr, 42, &out), UWB_PEER_MSG_ERR_ARG);
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), 42, nullptr), UWB_PEER_MSG_ERR_ARG);
}

TEST(UwbPeerMsg, DecodeRejectsEverySingleBitFlip) {
  const auto good = Encode(Sample());
  uwb_peer_msg_t out{};
  for (size_t byte = 0; byte < good.size(); byte++) {
    for (int bit = 0; bit < 8; bit++) {
      auto bad = good;
      bad[byte] ^= static_cast<uint8_t>(1u << bit);
      const int rc = uwb_peer_msg_decode(bad.data(), bad.size(), &out);
      EXPECT_LT(rc, 0) << "byte " << byte << " bit " << bit;
      if (byte != 0) {
        EXPECT_EQ(rc, UWB_PEER_MSG_ERR_CRC) << "byte " << byte << " bit " << bit;
      }
    }
  }
}

TEST(UwbPeerMsg, DecodeRejectsUnknownVersion) {
  auto buf = Encode(Sample());
  buf[0] = 0xC2;
  Reseal(buf);
  uwb_peer_msg_t out{};
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_VERSION);
}

TEST(UwbPeerMsg, DecodeRejectsNonFiniteAndBadFieldsEvenWithValidCrc) {
  uwb_peer_msg_t out{};
  out.sender_id = 99;
  auto buf = Encode(Sample());
  buf[19 + 3] = 0x7F;  // x = 0x7F E8 .. with exponent all ones: NaN
  buf[19 + 2] = 0xC0;
  Reseal(buf);
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_NONFINITE);
  buf = Encode(Sample());
  buf[39] = 0x04;
  Reseal(buf);
  EXPECT_EQ(uwb_peer_msg_decode(buf.data(), buf.size(), &out), UWB_PEER_MSG_ERR_FIELD);
  EXPECT_EQ(out.sender_id, 99);  // untouched on error
  EXPECT_STREQ(uwb_peer_msg_strerror(UWB_PEER_MSG_ERR_CRC), "checksum mismatch");
}

}  // namespace
