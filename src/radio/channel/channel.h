// The UWB channel model (SPEC 3.6, docs/channel.md): obstacles as polygons with
// a material, LOS/NLOS per link from the segment between the true positions,
// the fitted error laws, packet loss and per-device clock drift. Built once from
// the preferences and the channel file (immutable); every draw comes from an Rng
// the caller owns (a stream of its own, so the channel off changes no stream).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "radio/channel/error_law.h"
#include "radio/twr_noise.h"
#include "uwbsim/params.h"

namespace uwbsim::channel {

/// A group's placement law (issue 20, conf/channel/util_placement.xml): one bias per (link, obstacle)
/// from the spread of the placements' medians, the within-placement noise, and clustered gross errors.
struct PlacementLaw {
  bool have = false;
  double bias_mean_m = 0, bias_sd_m = 0, noise_sigma_m = 0;
  double gross_rate = 0, cluster_frac = 0, cluster_mean_m = 0, cluster_sd_m = 0;
  double gross_lo_m = 0, gross_hi_m = 0, gross_pos_frac = 0;
  /// One measurement's part that changes from draw to draw: noise, or a gross error (offset from the bias).
  double sample_noise(Rng& rng) const;
};

/// One material's laws: an obstacle on an anchor-tag (or agent-agent) link, and on the anchor-anchor link.
struct Material {
  std::string name;
  ErrorLaw anchor_tag;
  ErrorLaw anchor_anchor;
  bool has_anchor_anchor = false;  // else the anchor-anchor link uses the LOS law (the data have no such case)
  PlacementLaw placement_at, placement_aa;  // issue 20: when a placement file is loaded
};

/// The laws of a channel file (conf/channel/util.xml).
struct ChannelLaws {
  ErrorLaw los;
  std::vector<Material> materials;
  /// Index of the material called `name`, -1 when there is none.
  int find(const std::string& name) const;
  /// The names, for error messages ("a|b|c").
  std::string names() const;
};

/// Reads a channel file written by scripts/channel/fit_channel.py. Throws InputError (file:line, attribute).
ChannelLaws load_channel_laws(const std::string& path);
/// Adds the placement laws of a file written by scripts/channel/fit_persistent.py to `laws` (issue 20).
void load_placement_laws(const std::string& path, ChannelLaws& laws);

// Obstacles are uwbsim::Obstacle (uwbsim/params.h): preferences, parsed by core/obstacles_text.h and obstacles.h.

/// Settings of the channel that are preferences rather than fitted values.
struct ChannelSettings {
  double loss_los = 0;         // packet loss probability on a LOS link
  double loss_nlos = 0;        // packet loss probability on a NLOS link
  double loss_per_m = 0;       // added loss probability per metre of link length
  double drift_sigma_ppm = 0;  // per-device clock drift ~ N(0, sigma^2), ppm
  TwrNoiseLaw twr_los;         // LOS TWR noise (src/radio/twr_noise.h; the static data hold no TWR)
  bool placements = false;     // issue 20: blocked links draw from the placement laws
  double placement_corr_m = 0.5;  // correlation length of a placement's bias field
  uint64_t seed = 0;
  /// The height of every radio the 2-D simulator places (its x-y positions: the held flight height
  /// flow_height_m, anchors at the vehicle's height as SPEC 3.7's 2.5-D model reads today's layouts);
  /// the Point2 calls below test their links at it. Only obstacles with a height range see it.
  double radio_height_m = 1.0;
};

/// True when the segment a-b crosses an edge of the closed polygon `ring` (touching
/// at one point counts as crossing; a segment wholly inside a polygon crosses nothing
/// and is NLOS too: see Channel::blocking).
bool segment_crosses_ring(const std::vector<Point2>& ring, Point2 a, Point2 b);
/// True when p lies inside the closed polygon `ring` (even-odd rule).
bool point_in_ring(const std::vector<Point2>& ring, Point2 p);
/// Issue 19: true when the 3-D segment a-b meets the vertical prism `ring` x [z_bottom, z_top] (closed:
/// touching counts, as in 2-D). Exact: the segment's parameter interval at those heights, then the 2-D
/// test of that sub-segment against the footprint.
bool segment_meets_prism(const std::vector<Point2>& ring, double z_bottom_m, double z_top_m, Point3 a, Point3 b);

class Channel;
/// The channel the preferences describe: null when channel=off (then nothing of the channel
/// runs or draws). Reads channel_file; throws InputError (file:line and key).
std::shared_ptr<const Channel> build_channel(const Params& p);
/// Agent `agent`'s radio clock drift under `ch` (fraction; Channel::agent_drift).
double agent_clock_drift(const Channel& ch, uint64_t seed, uint64_t agent);

class Channel {
 public:
  /// Resolves each obstacle's material in `laws`; throws InputError naming the obstacle's file:line.
  Channel(ChannelLaws laws, std::vector<Obstacle> obstacles, ChannelSettings settings);

  /// Material on the link a-b (of the obstacles it crosses, the one with the largest median
  /// excess; the first of equals in preference order); -1 when the link is LOS. The *_3d forms test
  /// the 3-D segment between the radios (issue 19: an obstacle with a height range blocks only at its
  /// heights); the Point2 forms place both radios at settings().radio_height_m.
  int blocking_3d(Point3 a, Point3 b) const;
  int blocking(Point2 a, Point2 b) const { return blocking_3d(lift(a), lift(b)); }
  /// A 2-D simulator radio's 3-D position: at settings().radio_height_m.
  Point3 lift(Point2 p) const { return {p.x_m, p.y_m, settings_.radio_height_m}; }
  /// Error x (m) of the TDOA difference d_ij = |p - a_j| - |p - a_i| (fit_channel.py's sense):
  /// LOS law when no link is blocked, else the blocked links' laws, summed.
  double tdoa_error_3d_m(Point3 p, Point3 a_i, Point3 a_j, Rng& rng) const;
  double tdoa_error_m(Point2 p, Point2 a_i, Point2 a_j, Rng& rng) const { return tdoa_error_3d_m(lift(p), lift(a_i), lift(a_j), rng); }
  /// Error (m) of a TWR range between p and q: N(0, sigma_twr_los^2) when LOS, else
  /// the blocking material's anchor-tag law (the error of a TDOA with one link blocked).
  double twr_error_m(Point2 p, Point2 q, Rng& rng) const;
  /// What a filter that knows the obstacle map and the laws (robust=nlos_map) expects of the error of
  /// a TDOA difference d_ij seen from p (its estimate): the same sum as tdoa_error_m, as the laws'
  /// body means and variances (independent links). nlos: a link of the three is blocked.
  struct ErrorPrior {
    double mean_m = 0;
    double variance_m2 = 0;
    bool nlos = false;
  };
  ErrorPrior tdoa_error_prior_3d(Point3 p, Point3 a_i, Point3 a_j) const;
  ErrorPrior tdoa_error_prior(Point2 p, Point2 a_i, Point2 a_j) const { return tdoa_error_prior_3d(lift(p), lift(a_i), lift(a_j)); }
  /// The same for a TWR range p-q; LOS: mean 0, variance 0 (the filter's own sigma_twr stands).
  ErrorPrior twr_error_prior(Point2 p, Point2 q) const;
  /// Issue 20 (settings().placements): the error of d_ij when a link is blocked is, per blocked link, the
  /// placement bias of (link, obstacle) at p plus its noise; LOS: the LOS law. `agent` and the anchors'
  /// indices key the links.
  double tdoa_error_placement_3d_m(Point3 p, Point3 a_i, Point3 a_j, uint64_t agent, int i, int j, Rng& rng) const;
  double tdoa_error_placement_m(Point2 p, Point2 a_i, Point2 a_j, uint64_t agent, int i, int j, Rng& rng) const {
    return tdoa_error_placement_3d_m(lift(p), lift(a_i), lift(a_j), agent, i, j, rng);
  }
  /// The same for a TWR range between agents a (at p) and b (at q).
  double twr_error_placement_m(Point2 p, Point2 q, int a, int b, Rng& rng) const;
  /// The obstacle that decides the link a-b (as blocking()), -1 when LOS.
  int blocking_obstacle_3d(Point3 a, Point3 b) const;
  int blocking_obstacle(Point2 a, Point2 b) const { return blocking_obstacle_3d(lift(a), lift(b)); }
  /// Draws whether a packet on the link a-b is lost (one uniform per call).
  bool lost(Point2 a, Point2 b, Rng& rng) const;
  /// Loss probability of a packet on the link a-b.
  double loss_probability(Point2 a, Point2 b) const;
  /// A device's clock drift (fraction, not ppm), drawn once per device from its own stream.
  double draw_drift(Rng& rng) const { return settings_.drift_sigma_ppm * 1e-6 * rng.normal(); }

  const ChannelLaws& laws() const { return laws_; }
  /// Agent `agent`'s clock drift: one draw of its own stream (seed, agent, kClockDrift), so any
  /// thread gets the same value without shared state.
  double agent_drift(uint64_t seed, uint64_t agent) const {
    Rng rng(seed, agent, Purpose::kClockDrift);
    return draw_drift(rng);
  }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  const ChannelSettings& settings() const { return settings_; }

 private:
  ChannelLaws laws_;
  std::vector<Obstacle> obstacles_;
  std::vector<int> material_of_;  // per obstacle, index into laws_.materials
  ChannelSettings settings_;
};

}  // namespace uwbsim::channel
