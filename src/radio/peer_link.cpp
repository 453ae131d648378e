#include "peer_link.h"

namespace uwbsim {

bool peer_link_seal(uint8_t sender_id, uint8_t dest_id, uint8_t seq, bool with_covariance, const PeerState& in,
                    PeerFrame& out) {
  uwb_peer_msg_t m{};
  m.sender_id = sender_id;
  m.dest_id = dest_id;
  m.seq = seq;
  m.x_m = static_cast<float>(in.x_m);
  m.y_m = static_cast<float>(in.y_m);
  m.flags = UWB_PEER_MSG_FLAG_POS_VALID;
  if (with_covariance) {
    m.pxx_m2 = static_cast<float>(in.pxx);
    m.pxy_m2 = static_cast<float>(in.pxy);
    m.pyy_m2 = static_cast<float>(in.pyy);
    m.flags |= UWB_PEER_MSG_FLAG_COV_VALID;
  }
  const int len = uwb_peer_msg_encode(&m, out.bytes.data(), out.bytes.size());
  if (len < 0) return false;
  out.len = static_cast<uint8_t>(len);
  return true;
}

PeerOpen peer_link_open(const PeerFrame& f, PeerState& out, uint8_t& sender_id) {
  uwb_peer_msg_t r{};
  if (uwb_peer_msg_decode(f.bytes.data(), f.len, &r) != 0) return PeerOpen::kMalformed;
  out = {r.x_m, r.y_m, r.pxx_m2, r.pxy_m2, r.pyy_m2};
  sender_id = r.sender_id;
  return PeerOpen::kOk;
}

bool peer_link_transfer(uint8_t sender_id, uint8_t dest_id, uint8_t seq, bool with_covariance, const PeerState& in,
                        PeerState& out) {
  PeerFrame f;
  uint8_t from = 0;
  return peer_link_seal(sender_id, dest_id, seq, with_covariance, in, f) && peer_link_open(f, out, from) == PeerOpen::kOk;
}

}  // namespace uwbsim
