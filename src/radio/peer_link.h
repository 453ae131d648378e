// The radio link of a dynamic anchor: every TWR reply goes through the same
// byte encoding the Crazyflie sends (firmware/include/uwb_peer_msg.h), so the
// receiver sees exactly what the firmware would, float rounding included.
// The sender seals a frame, the receiver opens it: between the two a
// bystander may record or forge frames (src/adversary/bystander.h).
#pragma once
#include <array>
#include <cstdint>

#include "uwb_peer_msg.h"

namespace uwbsim {

struct PeerState {
  double x_m, y_m, pxx, pxy, pyy;
};

/// One v1 peer frame as it goes on air.
struct PeerFrame {
  std::array<uint8_t, UWB_PEER_MSG_MAX_BYTES> bytes{};
  uint8_t len = 0;
};

/// Sender: `in` as sender's peer message to `dest` (with the covariance when `with_covariance`).
/// False if it cannot be encoded (never for finite input).
bool peer_link_seal(uint8_t sender_id, uint8_t dest_id, uint8_t seq, bool with_covariance, const PeerState& in,
                    PeerFrame& out);

enum class PeerOpen { kOk, kMalformed };

/// Receiver: the frame's content into `out` (and its sender id), or why it was refused.
PeerOpen peer_link_open(const PeerFrame& f, PeerState& out, uint8_t& sender_id);

/// Encodes sender's state into a peer message, decodes it back as the receiver.
/// Returns false if the frame would be rejected (it never is for finite input).
bool peer_link_transfer(uint8_t sender_id, uint8_t dest_id, uint8_t seq, bool with_covariance, const PeerState& in,
                        PeerState& out);

}  // namespace uwbsim
