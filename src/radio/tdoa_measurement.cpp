#include "tdoa_measurement.h"

#include <cmath>

#include "channel/channel.h"
#include "channel/clock_drift.h"
#include "uwbsim/geometry.h"

namespace uwbsim {

bool in_zone(const Scenario& s, double x, double y) {
  const Params& p = s.prefs;
  return s.limited() && std::fabs(x - p.zone_center_x_m) < 0.5 * p.zone_size_x_m &&
         std::fabs(y - p.zone_center_y_m) < 0.5 * p.zone_size_y_m;
}

double tdoa_link_error_m(const Scenario& s, Point2 p, Point2 a_i, Point2 a_j, uint64_t agent, int i, int j,
                         Rng& channel_rng, Rng& noise_rng) {
  if (!s.channel) return noise_rng.normal(s.prefs.sigma_tdoa_m);
  const channel::Channel& c = *s.channel;
  return tdoa_link_error_3d_m(s, c.lift(p), c.lift(a_i), c.lift(a_j), agent, i, j, channel_rng, noise_rng);
}

double tdoa_link_error_3d_m(const Scenario& s, Point3 p, Point3 a_i, Point3 a_j, uint64_t agent, int i, int j,
                         Rng& channel_rng, Rng& noise_rng) {
  if (!s.channel) return noise_rng.normal(s.prefs.sigma_tdoa_m);
  const channel::Channel& c = *s.channel;
  if (s.errors && c.blocking_3d(p, a_i) < 0 && c.blocking_3d(p, a_j) < 0 && c.blocking_3d(a_i, a_j) < 0)
    return noise_rng.normal(s.prefs.sigma_tdoa_m);
  return c.settings().placements ? c.tdoa_error_placement_3d_m(p, a_i, a_j, agent, i, j, channel_rng)
                                 : c.tdoa_error_3d_m(p, a_i, a_j, channel_rng);
}

TdoaReceiver::TdoaReceiver(const Scenario& s, uint64_t agent_id)
    : agent_id_(agent_id),
      noise_(s.prefs.seed, agent_id, Purpose::kTdoaNoise),
      channel_error_(s.prefs.seed, agent_id, Purpose::kChannelTdoa),
      channel_loss_(s.prefs.seed, agent_id, Purpose::kChannelLoss) {
  if (s.channel) drift_ = channel::agent_clock_drift(*s.channel, s.prefs.seed, agent_id);
  if (s.errors && s.errors->link_fields())
    for (int j = 0; j < s.n_anchors(); ++j) link_fields_.push_back(errors::draw_link_field(s.prefs, agent_id, j));
}

bool TdoaReceiver::receive(const Scenario& s, const AnchorPacket& pk, double x, double y, int64_t t) {
  const Params& p = s.prefs;
  if (in_zone(s, x, y)) return false;
  const Point2& aj = p.anchors[static_cast<size_t>(pk.anchor)];
  if (p.anchor_range_m > 0 && distance_m(x - aj.x_m, y - aj.y_m) > p.anchor_range_m) return false;
  if (s.channel && s.channel->lost({x, y}, aj, channel_loss_)) return true;  // SPEC 3.6: lost on the link
  // A TDOA needs the previous packet of the same frame window. Only the freshest pair reaches the
  // filter (at tdoa_update_hz), so the pair is kept as heard and its value drawn when it is taken.
  if (last_anchor_ >= 0 && last_anchor_ != pk.anchor && t - last_tick_ <= s.tdoa_frame_ticks) {
    pair_i_ = last_anchor_;
    pair_j_ = pk.anchor;
    pair_x_m_ = x;
    pair_y_m_ = y;
    pending_ = true;
  }
  last_anchor_ = pk.anchor;
  last_tick_ = t;
  return false;
}

bool TdoaReceiver::take(const Scenario& s, TdoaPair& out) {
  if (!pending_) return false;
  pending_ = false;
  const Params& p = s.prefs;
  // Issue 20: with survey errors the radios are where the anchors really are, not where the preferences say.
  const Point2 ai = s.errors ? s.errors->true_anchor(pair_i_) : p.anchors[static_cast<size_t>(pair_i_)];
  const Point2 aj = s.errors ? s.errors->true_anchor(pair_j_) : p.anchors[static_cast<size_t>(pair_j_)];
  const double x = pair_x_m_, y = pair_y_m_;
  // d_ij = |p - a_j| - |p - a_i| + n at the true position where the second packet was heard.
  const double rj = distance_m(x - aj.x_m, y - aj.y_m), ri = distance_m(x - ai.x_m, y - ai.y_m);
  // Issue 20: the errors that persist (anchor offsets, link bias fields, LOS geometry), drawing nothing.
  const double persistent = s.errors ? errors::tdoa_persistent_m(*s.errors, link_fields_, pair_i_, pair_j_, x, y) : 0.0;
  // SPEC 3.6 with the channel on: the fitted LOS/NLOS error of the links' state, the tag's clock scaling the difference.
  const double x_err = tdoa_link_error_m(s, {x, y}, ai, aj, agent_id_, pair_i_, pair_j_, channel_error_, noise_);
  out = {pair_i_, pair_j_, (s.channel ? channel::tdoa_with_drift_m(rj - ri, drift_) : rj - ri) + x_err};
  if (s.errors) out.d_m += persistent;
  return true;
}

}  // namespace uwbsim
