// The radio link of a dynamic anchor: every TWR reply goes through the same
// byte encoding the Crazyflie sends (firmware/include/uwb_peer_msg.h), so the
// receiver sees exactly what the firmware would, float rounding included.
// With peer_auth = on (the default, as on the drone: issue 24) the frame also
// carries the trailer of firmware/include/uwb_auth.h: the sender's 32-bit
// frame counter and a SipHash-2-4 tag under the swarm key over the frame, the
// counter and the counter of the request it answers; the receiver checks its
// per-sender replay window first, then the tag, and drops (and counts) what
// fails. The sender seals, the receiver opens: between the two a bystander
// may record or forge frames (src/adversary/bystander.h).
#pragma once
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "uwb_auth.h"
#include "uwb_peer_msg.h"

namespace uwbsim {

class Rng;

struct PeerState {
  double x_m, y_m, pxx, pxy, pyy;
};

/// One v1 peer frame as it goes on air (with its trailer when authenticated).
struct PeerFrame {
  std::array<uint8_t, UWB_PEER_MSG_MAX_BYTES + UWB_AUTH_TRAILER_BYTES> bytes{};
  uint8_t len = 0;
};

/// The swarm's authentication: on or off, and the key (provisioned to every member, never to a bystander).
struct PeerAuth {
  bool on = false;
  uwb_auth_key_t key{};
};

/// A receiver's replay windows, one per sender heard (sorted by sender; bounded by the peers it hears).
struct PeerRx {
  std::vector<std::pair<int, uwb_replay_t>> windows;
};

/// Sender: `in` as sender's peer message to `dest` (with the covariance when `with_covariance`), sealed
/// with frame counter `ctr` answering the request counted `reply_to` when auth is on. False if it cannot
/// be encoded (never for finite input).
bool peer_link_seal(const PeerAuth& auth, uint8_t sender_id, uint8_t dest_id, uint8_t seq, bool with_covariance,
                    const PeerState& in, uint32_t ctr, uint32_t reply_to, PeerFrame& out);

enum class PeerOpen { kOk, kMalformed, kForged, kReplayed };

/// Receiver: a frame claiming to come from `sender` in answer to our request `reply_to`. Auth on: the
/// replay window of `sender` first (a stale counter costs no MAC), then the tag; only a frame that
/// passes both is accepted into the window and decoded into `out`.
PeerOpen peer_link_open(const PeerAuth& auth, const PeerFrame& f, int sender, uint32_t reply_to, PeerRx& rx,
                        PeerState& out);

/// What a forger without the key puts behind a frame (auth on): a fresh-looking counter and a tag it
/// cannot compute, drawn from `rng`.
void peer_link_forge_trailer(const PeerAuth& auth, PeerFrame& f, Rng& rng);

/// Encodes sender's state into a peer message, decodes it back as the receiver (no authentication).
/// Returns false if the frame would be rejected (it never is for finite input).
bool peer_link_transfer(uint8_t sender_id, uint8_t dest_id, uint8_t seq, bool with_covariance, const PeerState& in,
                        PeerState& out);

}  // namespace uwbsim
