// Poll / Answer frame codec (wire version 3): round trip and rejection of
// malformed, old-version and self-addressed frames. Integrity is the
// authentication trailer's (uwb_auth.h); here bodies only, and one sealed Poll.
#include <gtest/gtest.h>

#include <vector>

extern "C" {
#include "uwb_auth.h"
#include "uwb_peer_msg.h"
#include "uwb_twr_frames.h"
}

namespace {

// UWB_MAX_AGENTS = 32: n_agents takes 6 bits of byte 9; up to 31 the byte is what it was with 5.
TEST(UwbTwrFrames, PollCarriesSwarmsOf32AndUpTo31AsBefore) {
  uint8_t buf[UWB_POLL_BYTES];
  uwb_poll_frame_t out{};
  for (uint8_t n : {2, 16, 31, 32, 63}) {
    const uwb_poll_frame_t p{1, 0, 9, 3, 7800, n, 0};
    ASSERT_EQ(uwb_poll_encode(&p, buf, sizeof buf), static_cast<int>(UWB_POLL_BYTES)) << int(n);
    if (n <= 31) {
      EXPECT_EQ(buf[9], n) << "the wire is unchanged for the swarms older firmware took";
    }
    ASSERT_EQ(uwb_poll_decode(buf, UWB_POLL_BYTES, &out), 0) << int(n);
    EXPECT_EQ(out.n_agents, n);
  }
  const uwb_poll_frame_t too_many{1, 0, 9, 3, 7800, 64, 0};
  EXPECT_EQ(uwb_poll_encode(&too_many, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  EXPECT_GE(UWB_POLL_N_AGENTS_MASK, 32u);
}

TEST(UwbTwrFrames, PollRoundTripAndRejects) {
  const uwb_poll_frame_t p{3, 5, 77, 0xBEEF, 8334, 8, 0x3A7};
  uint8_t buf[UWB_POLL_BYTES + 1];
  ASSERT_EQ(uwb_poll_encode(&p, buf, sizeof buf), static_cast<int>(UWB_POLL_BYTES));
  uwb_poll_frame_t out{};
  ASSERT_EQ(uwb_poll_decode(buf, UWB_POLL_BYTES, &out), 0);
  EXPECT_EQ(out.sender_id, 3);
  EXPECT_EQ(out.dest_id, 5);
  EXPECT_EQ(out.seq, 77);
  EXPECT_EQ(out.round, 0xBEEF);
  EXPECT_EQ(out.slot_us, 8334u);
  EXPECT_EQ(out.n_agents, 8);
  EXPECT_EQ(out.late_us, 0x3A7) << "the Poll carries its departure lag for phase adoption";
  EXPECT_EQ(uwb_poll_decode(buf, UWB_POLL_BYTES - 1, &out), UWB_PEER_MSG_ERR_SHORT);
  EXPECT_EQ(uwb_poll_decode(buf, UWB_POLL_BYTES + 1, &out), UWB_PEER_MSG_ERR_OVERSIZED);
  EXPECT_EQ(uwb_poll_encode(&p, buf, UWB_POLL_BYTES - 1), UWB_PEER_MSG_ERR_SHORT);
  buf[9] |= 0x80;  // a flag only Poll-PW may carry
  EXPECT_EQ(uwb_poll_decode(buf, UWB_POLL_BYTES, &out), UWB_PEER_MSG_ERR_FIELD);
  buf[0] = 0xA1;  // the version-2 Poll
  EXPECT_EQ(uwb_poll_decode(buf, UWB_POLL_BYTES, &out), UWB_PEER_MSG_ERR_OLD_VERSION);
  // an Answer is not a Poll
  const uwb_answer_frame_t a{5, 3, 77};
  ASSERT_EQ(uwb_answer_encode(&a, buf, sizeof buf), static_cast<int>(UWB_ANSWER_BYTES));
  EXPECT_EQ(uwb_poll_decode(buf, UWB_ANSWER_BYTES, &out), UWB_PEER_MSG_ERR_VERSION);
  const uwb_poll_frame_t long_slot{1, 2, 1, 0, UWB_SLOT_US_MAX + 1u, 4, 0};
  EXPECT_EQ(uwb_poll_encode(&long_slot, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
}

TEST(UwbTwrFrames, PollWithNonsenseFieldsRejected) {
  uint8_t buf[UWB_POLL_BYTES];
  uwb_poll_frame_t out{};
  const uwb_poll_frame_t self_addressed{4, 4, 1, 0, 8000, 4, 0};
  ASSERT_GT(uwb_poll_encode(&self_addressed, buf, sizeof buf), 0);
  EXPECT_EQ(uwb_poll_decode(buf, sizeof buf, &out), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  const uwb_poll_frame_t zero_slot{1, 2, 1, 0, 0, 4, 0};
  ASSERT_GT(uwb_poll_encode(&zero_slot, buf, sizeof buf), 0);
  EXPECT_EQ(uwb_poll_decode(buf, sizeof buf, &out), UWB_PEER_MSG_ERR_FIELD);
}

TEST(UwbTwrFrames, PollPwCarriesTheRequestAndItsFlag) {
  const uwb_poll_frame_t p{3, 5, 77, 12, 8334, 8, 9};
  uwb_pw_req_a_msg_t a{};
  a.h = {UWB_PW_KIND_REQ_A, 3, 5, 77, 200, UWB_PW_FLAG_UNRESOLVED};
  a.x_m = 1.5f;
  a.y_m = -2.0f;
  a.pcol[0] = 0.04f;
  a.pcol[2] = 0.09f;
  for (int k = 0; k < 12; k++) a.sigma_r01[k] = 0.01f * static_cast<float>(k);
  uint8_t buf[UWB_POLL_PW_FRAME_BYTES];
  ASSERT_EQ(uwb_poll_pw_encode(&p, &a, buf, sizeof buf), static_cast<int>(UWB_POLL_PW_BYTES));
  uwb_poll_frame_t po{};
  uwb_pw_req_a_msg_t ao{};
  ASSERT_EQ(uwb_poll_pw_decode(buf, UWB_POLL_PW_BYTES, &po, &ao), 0);
  EXPECT_EQ(po.n_agents, 8);
  EXPECT_EQ(ao.h.sender_id, 3);
  EXPECT_EQ(ao.h.dest_id, 5);
  EXPECT_EQ(ao.h.seq, 77);
  EXPECT_EQ(ao.h.gen, 200);
  EXPECT_EQ(ao.h.flags, UWB_PW_FLAG_UNRESOLVED);
  EXPECT_EQ(ao.x_m, 1.5f);
  EXPECT_EQ(ao.sigma_r01[11], a.sigma_r01[11]);
  EXPECT_EQ(uwb_poll_pw_decode(buf, UWB_POLL_PW_BYTES, &po, nullptr), 0);  // the Poll part alone
  a.h.seq = 78;  // REQ_A of another exchange
  EXPECT_EQ(uwb_poll_pw_encode(&p, &a, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  EXPECT_EQ(uwb_poll_decode(buf, UWB_POLL_PW_BYTES, &po), UWB_PEER_MSG_ERR_VERSION);
}

TEST(UwbTwrFrames, AnswerRoundTripAndRejects) {
  const uwb_answer_frame_t a{2, 6, 200};
  uint8_t buf[UWB_ANSWER_BYTES];
  ASSERT_EQ(uwb_answer_encode(&a, buf, sizeof buf), static_cast<int>(UWB_ANSWER_BYTES));
  uwb_answer_frame_t out{};
  ASSERT_EQ(uwb_answer_decode(buf, sizeof buf, &out), 0);
  EXPECT_EQ(out.sender_id, 2);
  EXPECT_EQ(out.dest_id, 6);
  EXPECT_EQ(out.seq, 200);
  buf[2] = 2;
  EXPECT_EQ(uwb_answer_decode(buf, sizeof buf, &out), UWB_PEER_MSG_ERR_IMPLAUSIBLE);
  buf[0] = 0xA2;
  EXPECT_EQ(uwb_answer_decode(buf, sizeof buf, &out), UWB_PEER_MSG_ERR_OLD_VERSION);
  EXPECT_EQ(uwb_answer_decode(nullptr, 4, &out), UWB_PEER_MSG_ERR_ARG);
}

TEST(UwbTwrFrames, AnswerPwRoundTripAndRejects) {
  const uwb_answer_pw_frame_t a{2, 6, 200, 17, UWB_PW_FLAG_UNRESOLVED};
  uint8_t buf[UWB_ANSWER_PW_BYTES];
  ASSERT_EQ(uwb_answer_pw_encode(&a, buf, sizeof buf), static_cast<int>(UWB_ANSWER_PW_BYTES));
  uwb_answer_pw_frame_t out{};
  ASSERT_EQ(uwb_answer_pw_decode(buf, sizeof buf, &out), 0);
  EXPECT_EQ(out.sender_id, 2);
  EXPECT_EQ(out.dest_id, 6);
  EXPECT_EQ(out.seq, 200);
  EXPECT_EQ(out.gen, 17) << "the responder's commit count reaches the requester before its Final";
  EXPECT_EQ(out.flags, UWB_PW_FLAG_UNRESOLVED);
  EXPECT_EQ(uwb_answer_pw_decode(buf, sizeof buf - 1, &out), UWB_PEER_MSG_ERR_SHORT);
  EXPECT_EQ(uwb_answer_pw_decode(buf, UWB_ANSWER_BYTES, &out), UWB_PEER_MSG_ERR_SHORT);
  // a plain Answer is not an Answer-PW and vice versa
  uwb_answer_frame_t plain{};
  EXPECT_EQ(uwb_answer_decode(buf, UWB_ANSWER_PW_BYTES, &plain), UWB_PEER_MSG_ERR_VERSION);
  buf[5] = 0x80;
  EXPECT_EQ(uwb_answer_pw_decode(buf, sizeof buf, &out), UWB_PEER_MSG_ERR_FIELD);
  const uwb_answer_pw_frame_t unknown_flag{2, 6, 1, 0, 0x80};
  EXPECT_EQ(uwb_answer_pw_encode(&unknown_flag, buf, sizeof buf), UWB_PEER_MSG_ERR_FIELD);
  EXPECT_EQ(uwb_answer_pw_encode(&a, buf, UWB_ANSWER_PW_BYTES - 1), UWB_PEER_MSG_ERR_SHORT);
}

// Every frame with its 12-byte trailer fits a standard DW1000 frame (127
// bytes with the 2-byte FCS); Poll-PW exactly.
TEST(UwbTwrFrames, EveryFrameFitsAStandardFrameWithItsTag) {
  EXPECT_EQ(UWB_POLL_PW_FRAME_BYTES + 2u, 127u);
  EXPECT_LE(UWB_PW_REQ_B_FRAME_BYTES + 2u, 127u);
  EXPECT_LE(UWB_PW_REPORT_FRAME_BYTES + 2u, 127u);
  EXPECT_LE(UWB_PEER_MSG_FRAME_BYTES + 2u, 127u);
  EXPECT_EQ(UWB_POLL_FRAME_BYTES, 24u);
  EXPECT_EQ(UWB_ANSWER_FRAME_BYTES, 16u);
}

}  // namespace
