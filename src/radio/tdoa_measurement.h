// TDOA measurement generation (SPEC 3.5): an agent that hears anchor j after
// anchor i within one TDMA frame forms d_ij = |p - a_j| - |p - a_i| + n,
// n ~ N(0, sigma_tdoa^2), from its true position. Nothing is heard inside the
// no-coverage zone or beyond the anchor range limit. The freshest pair waits
// for the EKF's next TDOA slot (tdoa_update_hz); its noise is drawn then, so
// the pairs the filter never sees cost no draw.
#pragma once
#include <cstdint>
#include <vector>

#include "../errors/persistent_errors.h"

#include "tdoa_anchor.h"
#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"

namespace uwbsim {

/// True inside the no-coverage zone of a limited-coverage scenario.
bool in_zone(const Scenario& s, double x_m, double y_m);

/// The error of one TDOA d_ij at the tag position p that is drawn afresh (the persistent terms of issue 20
/// are added by the caller): N(0, sigma_tdoa_m) with channel=off; the channel's law of the links' state
/// otherwise (per placement when it has them), except that with errors that persist a pair whose three links
/// are all in line of sight gets the nugget N(0, sigma_tdoa_m): the pooled LOS law of the static data
/// already holds the spread between placements that the persistent terms model, and counting it twice made
/// the twin 1.5x too noisy (docs/real_flights.md). `agent`, i and j key the placement biases.
/// The Point2 form places the radios at the channel's radio_height_m (the 2-D simulator); the _3d form
/// (the twin: the tag's and the surveyed anchors' heights) tests the links in 3-D (issue 19).
double tdoa_link_error_m(const Scenario& s, Point2 p, Point2 a_i, Point2 a_j, uint64_t agent, int i, int j,
                         Rng& channel_rng, Rng& noise_rng);
double tdoa_link_error_3d_m(const Scenario& s, Point3 p, Point3 a_i, Point3 a_j, uint64_t agent, int i, int j,
                            Rng& channel_rng, Rng& noise_rng);

/// A formed TDOA pair waiting for the filter.
struct TdoaPair {
  int anchor_i = 0, anchor_j = 0;
  double d_m = 0;
};

/// One agent's TDOA receiver state.
class TdoaReceiver {
 public:
  TdoaReceiver() = default;
  TdoaReceiver(const Scenario& s, uint64_t agent_id);
  /// Packet `pk` reaches an agent at true position (x, y) at tick t. Returns true when the
  /// UWB channel (SPEC 3.6) lost it (counted by the caller); never with channel=off.
  bool receive(const Scenario& s, const AnchorPacket& pk, double x_m, double y_m, int64_t t);
  /// The freshest pair formed since the last call, if any, with its measured value drawn now.
  bool take(const Scenario& s, TdoaPair& out);

 private:
  uint64_t agent_id_ = 0;
  int last_anchor_ = -1;
  int64_t last_tick_ = 0;
  bool pending_ = false;
  int pair_i_ = 0, pair_j_ = 0;     // anchors of the freshest pair
  double pair_x_m_ = 0, pair_y_m_ = 0;  // the true position where its second packet was heard
  Rng noise_;
  // The UWB channel's own streams (drawn from only when it is on) and this agent's clock drift.
  Rng channel_error_, channel_loss_;
  double drift_ = 0;
  std::vector<errors::LinkField> link_fields_;  // per anchor: this agent's link bias field (issue 20), when on
};

}  // namespace uwbsim
