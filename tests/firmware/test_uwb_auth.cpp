// SipHash-2-4 and the frame trailer (firmware/include/uwb_auth.h).
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "uwb_auth.h"

namespace {

// The reference's 64 test vectors (Aumasson, Bernstein: SipHash-2-4, key
// 00 01 .. 0f, message 00 01 .. len-1 for len = 0..63), the output as the
// little-endian 64-bit word of its 8 bytes.
const uint64_t kVectors[64] = {
    0x726fdb47dd0e0e31ull, 0x74f839c593dc67fdull, 0x0d6c8009d9a94f5aull, 0x85676696d7fb7e2dull,
    0xcf2794e0277187b7ull, 0x18765564cd99a68dull, 0xcbc9466e58fee3ceull, 0xab0200f58b01d137ull,
    0x93f5f5799a932462ull, 0x9e0082df0ba9e4b0ull, 0x7a5dbbc594ddb9f3ull, 0xf4b32f46226bada7ull,
    0x751e8fbc860ee5fbull, 0x14ea5627c0843d90ull, 0xf723ca908e7af2eeull, 0xa129ca6149be45e5ull,
    0x3f2acc7f57c29bdbull, 0x699ae9f52cbe4794ull, 0x4bc1b3f0968dd39cull, 0xbb6dc91da77961bdull,
    0xbed65cf21aa2ee98ull, 0xd0f2cbb02e3b67c7ull, 0x93536795e3a33e88ull, 0xa80c038ccd5ccec8ull,
    0xb8ad50c6f649af94ull, 0xbce192de8a85b8eaull, 0x17d835b85bbb15f3ull, 0x2f2e6163076bcfadull,
    0xde4daaaca71dc9a5ull, 0xa6a2506687956571ull, 0xad87a3535c49ef28ull, 0x32d892fad841c342ull,
    0x7127512f72f27cceull, 0xa7f32346f95978e3ull, 0x12e0b01abb051238ull, 0x15e034d40fa197aeull,
    0x314dffbe0815a3b4ull, 0x027990f029623981ull, 0xcadcd4e59ef40c4dull, 0x9abfd8766a33735cull,
    0x0e3ea96b5304a7d0ull, 0xad0c42d6fc585992ull, 0x187306c89bc215a9ull, 0xd4a60abcf3792b95ull,
    0xf935451de4f21df2ull, 0xa9538f0419755787ull, 0xdb9acddff56ca510ull, 0xd06c98cd5c0975ebull,
    0xe612a3cb9ecba951ull, 0xc766e62cfcadaf96ull, 0xee64435a9752fe72ull, 0xa192d576b245165aull,
    0x0a8787bf8ecb74b2ull, 0x81b3e73d20b49b6full, 0x7fa8220ba3b2eceaull, 0x245731c13ca42499ull,
    0xb78dbfaf3a8d83bdull, 0xea1ad565322a1a0bull, 0x60e61c23a3795013ull, 0x6606d7e446282b93ull,
    0x6ca4ecb15c5f91e1ull, 0x9f626da15c9625f3ull, 0xe51b38608ef25f57ull, 0x958a324ceb064572ull,
};

uwb_auth_key_t ref_key() {
  uint8_t k[16];
  for (int i = 0; i < 16; i++) k[i] = static_cast<uint8_t>(i);
  uwb_auth_key_t key;
  uwb_auth_key_from_bytes(&key, k);
  return key;
}

TEST(UwbAuth, SipHash24MatchesThe64ReferenceVectors) {
  const uwb_auth_key_t key = ref_key();
  uint8_t msg[64];
  for (int i = 0; i < 64; i++) msg[i] = static_cast<uint8_t>(i);
  for (size_t len = 0; len < 64; len++) EXPECT_EQ(uwb_siphash24(&key, msg, len), kVectors[len]) << "len " << len;
  EXPECT_EQ(key.k0, 0x0706050403020100ull);
  EXPECT_EQ(key.k1, 0x0f0e0d0c0b0a0908ull);
}

TEST(UwbAuth, IncrementalEqualsOneShotForEverySplit) {
  const uwb_auth_key_t key = ref_key();
  uint8_t msg[64];
  for (int i = 0; i < 64; i++) msg[i] = static_cast<uint8_t>(i);
  for (size_t len = 0; len < 64; len++) {
    for (size_t a = 0; a <= len; a++) {
      for (size_t b = a; b <= len; b += 3) {
        uwb_siphash_t s;
        uwb_siphash_init(&s, &key);
        uwb_siphash_update(&s, msg, a);
        uwb_siphash_update(&s, msg + a, b - a);
        uwb_siphash_update(&s, msg + b, len - b);
        ASSERT_EQ(uwb_siphash_final(&s), kVectors[len]) << len << " split " << a << "," << b;
      }
    }
  }
}

TEST(UwbAuth, SealOpenRoundTripAndEveryBitFlipIsRefused) {
  const uwb_auth_key_t key = ref_key();
  uint8_t buf[64] = {0xB4, 0x12, 7, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  const int n = uwb_auth_seal(&key, buf, 12, sizeof buf, 1234567u, 99u);
  ASSERT_EQ(n, 12 + static_cast<int>(UWB_AUTH_TRAILER_BYTES));
  uint32_t ctr = 0;
  ASSERT_EQ(uwb_auth_open(&key, buf, static_cast<size_t>(n), 99u, &ctr), 12);
  EXPECT_EQ(ctr, 1234567u);
  EXPECT_EQ(uwb_auth_peek_ctr(buf, static_cast<size_t>(n)), 1234567u);
  for (int bit = 0; bit < 8 * n; bit++) {
    uint8_t f[64];
    std::memcpy(f, buf, static_cast<size_t>(n));
    f[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    uint32_t c2 = 0;
    EXPECT_EQ(uwb_auth_open(&key, f, static_cast<size_t>(n), 99u, &c2), UWB_AUTH_ERR_FORGED) << "bit " << bit;
  }
  // another reply binding, another key, a truncated frame
  EXPECT_EQ(uwb_auth_open(&key, buf, static_cast<size_t>(n), 98u, &ctr), UWB_AUTH_ERR_FORGED);
  uwb_auth_key_t other = key;
  other.k1 ^= 1u;
  EXPECT_EQ(uwb_auth_open(&other, buf, static_cast<size_t>(n), 99u, &ctr), UWB_AUTH_ERR_FORGED);
  EXPECT_EQ(uwb_auth_open(&key, buf, static_cast<size_t>(n - 1), 99u, &ctr), UWB_AUTH_ERR_FORGED);
  EXPECT_EQ(uwb_auth_open(&key, buf, UWB_AUTH_TRAILER_BYTES, 99u, &ctr), UWB_AUTH_ERR_SHORT);
}

TEST(UwbAuth, SealRefusesCounterZeroAndShortBuffers) {
  const uwb_auth_key_t key = ref_key();
  uint8_t buf[20] = {1, 2, 3, 4, 5, 6, 7, 8};
  uint8_t copy[20];
  std::memcpy(copy, buf, sizeof buf);
  EXPECT_EQ(uwb_auth_seal(&key, buf, 8, sizeof buf, 0u, 0u), UWB_AUTH_ERR_COUNTER);
  EXPECT_EQ(uwb_auth_seal(&key, buf, 9, sizeof buf, 1u, 0u), UWB_AUTH_ERR_SHORT);
  EXPECT_EQ(uwb_auth_seal(&key, buf, 0, sizeof buf, 1u, 0u), UWB_AUTH_ERR_SHORT);
  EXPECT_EQ(std::memcmp(buf, copy, sizeof buf), 0);
  EXPECT_EQ(uwb_auth_seal(&key, buf, 8, sizeof buf, 1u, 0u), 20);
}

TEST(UwbAuth, TheTagCoversCounterReplyToAndBody) {
  const uwb_auth_key_t key = ref_key();
  // tag = SipHash(ctr || reply_to || body): recompute it by hand
  uint8_t body[5] = {0xB1, 0x23, 9, 8, 7};
  uint8_t buf[32];
  std::memcpy(buf, body, sizeof body);
  ASSERT_EQ(uwb_auth_seal(&key, buf, sizeof body, sizeof buf, 0x01020304u, 0xA0B0C0D0u), 17);
  const uint8_t in[13] = {0x04, 0x03, 0x02, 0x01, 0xD0, 0xC0, 0xB0, 0xA0, 0xB1, 0x23, 9, 8, 7};
  const uint64_t tag = uwb_siphash24(&key, in, sizeof in);
  for (int i = 0; i < 8; i++) EXPECT_EQ(buf[9 + i], static_cast<uint8_t>(tag >> (8 * i)));
  EXPECT_EQ(buf[5], 0x04);
  EXPECT_EQ(buf[8], 0x01);
}

TEST(UwbAuth, ReplayWindowAcceptsEachCounterOnceWithin32) {
  uwb_replay_t w{};
  EXPECT_EQ(uwb_replay_check(&w, 0u), UWB_AUTH_ERR_REPLAYED);
  EXPECT_EQ(uwb_replay_check(&w, 100u), 0);  // first counter heard from a peer
  uwb_replay_accept(&w, 100u);
  EXPECT_EQ(uwb_replay_check(&w, 100u), UWB_AUTH_ERR_REPLAYED);
  EXPECT_EQ(uwb_replay_check(&w, 99u), 0);  // inside the window, not seen: late but fresh
  uwb_replay_accept(&w, 105u);
  EXPECT_EQ(uwb_replay_check(&w, 100u), UWB_AUTH_ERR_REPLAYED);
  EXPECT_EQ(uwb_replay_check(&w, 104u), 0);
  uwb_replay_accept(&w, 104u);
  EXPECT_EQ(uwb_replay_check(&w, 104u), UWB_AUTH_ERR_REPLAYED);
  EXPECT_EQ(uwb_replay_check(&w, 105u - UWB_AUTH_WINDOW), UWB_AUTH_ERR_REPLAYED);  // too old
  EXPECT_EQ(uwb_replay_check(&w, 105u - UWB_AUTH_WINDOW + 1u), 0);
  uwb_replay_accept(&w, 1000u);  // a jump (a rebooted sender starts at its reservation)
  EXPECT_EQ(w.seen, 1u);
  EXPECT_EQ(uwb_replay_check(&w, 105u), UWB_AUTH_ERR_REPLAYED);
  EXPECT_EQ(uwb_replay_check(&w, 1001u), 0);
}

TEST(UwbAuth, SenderCountersStopAtTheReservation) {
  uwb_auth_tx_t tx{1u, 3u};
  EXPECT_EQ(uwb_auth_tx_next(&tx), 1u);
  EXPECT_EQ(uwb_auth_tx_next(&tx), 2u);
  EXPECT_EQ(uwb_auth_tx_next(&tx), 0u);
  EXPECT_EQ(uwb_auth_tx_next(&tx), 0u);
  tx.limit += UWB_AUTH_CTR_RESERVE;
  EXPECT_EQ(uwb_auth_tx_next(&tx), 3u);
  uwb_auth_tx_t unset{0u, 100u};
  EXPECT_EQ(uwb_auth_tx_next(&unset), 0u);
}

TEST(UwbAuth, KeyIdIsStableAndZeroOnlyForNoKey) {
  const uwb_auth_key_t key = ref_key();
  EXPECT_EQ(uwb_auth_key_id(&key), uwb_auth_key_id(&key));
  EXPECT_NE(uwb_auth_key_id(&key), 0u);
  uwb_auth_key_t zero{0u, 0u};
  EXPECT_EQ(uwb_auth_key_id(&zero), 0u);
  uwb_auth_key_t other = key;
  other.k0 ^= 1u;
  EXPECT_NE(uwb_auth_key_id(&other), uwb_auth_key_id(&key));
}

}  // namespace
