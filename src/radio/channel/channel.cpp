// Channel model: the channel file's laws, link geometry, error draws and loss.
#include "radio/channel/channel.h"

#include <pugixml.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <set>

#include "io/xml_file.h"
#include "uwbsim/error.h"

namespace uwbsim::channel {

int ChannelLaws::find(const std::string& name) const {
  for (size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == name) return static_cast<int>(i);
  return -1;
}

std::string ChannelLaws::names() const {
  std::string s;
  for (const Material& m : materials) s += (s.empty() ? "" : "|") + m.name;
  return s;
}

namespace {

// Every law parameter is bounded, not only finite: a scale of 1e200 m would be accepted and surface
// as a diverged run (exit 4) instead of as the bad input it is. 100 m is the simulator's own bound on
// the noise (sigma_tdoa_m, sigma_twr_m); gross errors may reach 1 km.
double attr_real(const pugi::xml_node& n, const char* key, const std::string& where, bool required, double fallback,
                 double lo, double hi) {
  const pugi::xml_attribute a = n.attribute(key);
  if (!a) {
    if (required) throw InputError(where, key, "missing attribute", std::string("a number ") + key + "=\"...\"");
    return fallback;
  }
  const std::string text = a.value();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw InputError(where, key, "'" + text + "' is not a number", "a finite real number");
  if (v < lo || v > hi) {
    char b[96];
    std::snprintf(b, sizeof b, "a number in %g .. %g", lo, hi);
    throw InputError(where, key, "'" + text + "' is out of range", b);
  }
  return v;
}

constexpr double kMaxBodyM = 100, kMaxGrossM = 1000, kMaxShape = 1e6;

void require(bool ok, const std::string& where, const char* key, const std::string& wrong, const char* expected) {
  if (!ok) throw InputError(where, key, wrong, expected);
}

ErrorLaw parse_law(const pugi::xml_node& n, const std::string& where) {
  ErrorLaw law;
  const std::string fam = n.attribute("family").value();
  if (!family_from_name(fam, law.family))
    throw InputError(where, "family", "'" + fam + "' is not a known law", "normal|student_t|exgauss|skew_normal");
  std::set<std::string> allowed = {"group", "family", "rows", "gross_rate", "gross_median_m",
                                   "gross_lo_m", "gross_hi_m", "gross_pos_frac"};
  switch (law.family) {
    case Family::kNormal:
      law.loc_m = attr_real(n, "mu_m", where, true, 0, -kMaxBodyM, kMaxBodyM);
      law.scale_m = attr_real(n, "sigma_m", where, true, 0, 0, kMaxBodyM);
      allowed.insert({"mu_m", "sigma_m"});
      break;
    case Family::kStudentT:
      law.loc_m = attr_real(n, "loc_m", where, true, 0, -kMaxBodyM, kMaxBodyM);
      law.scale_m = attr_real(n, "scale_m", where, true, 0, 0, kMaxBodyM);
      law.shape = attr_real(n, "dof", where, true, 0, 0, kMaxShape);
      require(law.shape > 0, where, "dof", "degrees of freedom must be positive", "dof > 0");
      allowed.insert({"loc_m", "scale_m", "dof"});
      break;
    case Family::kExGauss:
      law.loc_m = attr_real(n, "mu_m", where, true, 0, -kMaxBodyM, kMaxBodyM);
      law.scale_m = attr_real(n, "sigma_m", where, true, 0, 0, kMaxBodyM);
      law.tau_m = attr_real(n, "tau_m", where, true, 0, 0, kMaxBodyM);
      require(law.tau_m >= 0, where, "tau_m", "negative exponential mean", "tau_m >= 0");
      allowed.insert({"mu_m", "sigma_m", "tau_m"});
      break;
    case Family::kSkewNormal:
      law.loc_m = attr_real(n, "loc_m", where, true, 0, -kMaxBodyM, kMaxBodyM);
      law.scale_m = attr_real(n, "scale_m", where, true, 0, 0, kMaxBodyM);
      law.shape = attr_real(n, "alpha", where, true, 0, -kMaxShape, kMaxShape);
      allowed.insert({"loc_m", "scale_m", "alpha"});
      break;
  }
  require(law.scale_m > 0, where, law.family == Family::kNormal || law.family == Family::kExGauss ? "sigma_m" : "scale_m",
          "scale must be positive", "a value > 0");
  for (const pugi::xml_attribute& a : n.attributes())
    if (!allowed.count(a.name()))
      throw InputError(where, a.name(), "unknown attribute for family " + fam, "only the attributes of that family");
  law.gross_rate = attr_real(n, "gross_rate", where, false, 0, 0, 1);
  law.gross_median_m = attr_real(n, "gross_median_m", where, false, 0, -kMaxGrossM, kMaxGrossM);
  law.gross_lo_m = attr_real(n, "gross_lo_m", where, false, 0, 0, kMaxGrossM);
  law.gross_hi_m = attr_real(n, "gross_hi_m", where, false, 0, 0, kMaxGrossM);
  law.gross_pos_frac = attr_real(n, "gross_pos_frac", where, false, 0, 0, 1);
  require(law.gross_rate >= 0 && law.gross_rate <= 1, where, "gross_rate", "not a probability", "a value in [0, 1]");
  require(law.gross_pos_frac >= 0 && law.gross_pos_frac <= 1, where, "gross_pos_frac", "not a probability",
          "a value in [0, 1]");
  require(law.gross_lo_m >= 0 && law.gross_hi_m >= law.gross_lo_m, where, "gross_hi_m", "bad gross-error interval",
          "0 <= gross_lo_m <= gross_hi_m");
  return law;
}

double cross(Point2 o, Point2 p, Point2 q) { return (p.x_m - o.x_m) * (q.y_m - o.y_m) - (p.y_m - o.y_m) * (q.x_m - o.x_m); }

bool on_segment(Point2 a, Point2 b, Point2 p) {
  return std::fmin(a.x_m, b.x_m) <= p.x_m && p.x_m <= std::fmax(a.x_m, b.x_m) && std::fmin(a.y_m, b.y_m) <= p.y_m &&
         p.y_m <= std::fmax(a.y_m, b.y_m);
}

bool segments_intersect(Point2 a, Point2 b, Point2 c, Point2 d) {
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  // Touching or collinear overlap counts as crossing: a link grazing a corner is blocked.
  if (d1 == 0 && on_segment(c, d, a)) return true;
  if (d2 == 0 && on_segment(c, d, b)) return true;
  if (d3 == 0 && on_segment(a, b, c)) return true;
  if (d4 == 0 && on_segment(a, b, d)) return true;
  return false;
}

}  // namespace

ChannelLaws load_channel_laws(const std::string& path) {
  const XmlFile file(path, "channel", InputError(path, "channel_file", "cannot open the channel file", "a readable channel XML file"));
  const pugi::xml_node root = file.root();
  auto where_of = [&](ptrdiff_t offset) { return file.where(offset); };
  ChannelLaws laws;
  bool have_los = false;
  std::set<std::string> seen;
  for (pugi::xml_node n = root.first_child(); n; n = n.next_sibling()) {
    if (n.type() != pugi::node_element) continue;
    const std::string where = where_of(n.offset_debug());
    if (std::string(n.name()) != "law") throw InputError(where, n.name(), "unknown element", "<law .../>");
    const std::string group = n.attribute("group").value();
    if (!seen.insert(group).second) throw InputError(where, "group", "'" + group + "' given twice", "each group once");
    const ErrorLaw law = parse_law(n, where);
    const size_t slash = group.find('/');
    const std::string link = slash == std::string::npos ? group : group.substr(0, slash);
    const std::string material = slash == std::string::npos ? "" : group.substr(slash + 1);
    if (group == "los") {
      laws.los = law;
      have_los = true;
    } else if ((link == "anchor_tag" || link == "anchor_anchor") && !material.empty()) {
      int k = laws.find(material);
      if (k < 0) {
        laws.materials.push_back(Material{material, {}, {}, false, {}, {}});
        k = static_cast<int>(laws.materials.size()) - 1;
      }
      Material& m = laws.materials[static_cast<size_t>(k)];
      if (link == "anchor_tag") {
        m.anchor_tag = law;
      } else {
        m.anchor_anchor = law;
        m.has_anchor_anchor = true;
      }
    } else {
      throw InputError(where, "group", "'" + group + "' is not a group", "los, anchor_tag/<material> or anchor_anchor/<material>");
    }
  }
  if (!have_los) throw InputError(path, "group", "no 'los' law", "a <law group=\"los\" .../>");
  for (const Material& m : laws.materials)
    if (!seen.count("anchor_tag/" + m.name))
      throw InputError(path, "group", "material '" + m.name + "' has no anchor_tag law", "anchor_tag/" + m.name);
  return laws;
}

void load_placement_laws(const std::string& path, ChannelLaws& laws) {
  const XmlFile file(path, "placements",
                     InputError(path, "channel_placement_file", "cannot open the placement file", "a readable placement XML file"));
  const pugi::xml_node root = file.root();
  auto where_of = [&](ptrdiff_t offset) { return file.where(offset); };
  for (pugi::xml_node n = root.first_child(); n; n = n.next_sibling()) {
    if (n.type() != pugi::node_element) continue;
    const std::string where = where_of(n.offset_debug());
    if (std::string(n.name()) != "placement") throw InputError(where, n.name(), "unknown element", "<placement .../>");
    const std::string group = n.attribute("group").value();
    PlacementLaw law;
    law.have = true;
    law.bias_mean_m = attr_real(n, "bias_mean_m", where, true, 0, -kMaxBodyM, kMaxBodyM);
    law.bias_sd_m = attr_real(n, "bias_sd_m", where, true, 0, 0, kMaxBodyM);
    law.noise_sigma_m = attr_real(n, "noise_mad_m", where, true, 0, 0, kMaxBodyM);
    law.gross_rate = attr_real(n, "gross_rate", where, true, 0, 0, 1);
    law.cluster_frac = attr_real(n, "cluster_frac", where, true, 0, 0, 1);
    law.cluster_mean_m = attr_real(n, "cluster_mean_m", where, true, 0, -kMaxGrossM, kMaxGrossM);
    law.cluster_sd_m = attr_real(n, "cluster_sd_m", where, true, 0, 0, kMaxBodyM);
    law.gross_lo_m = attr_real(n, "gross_lo_m", where, true, 0, 0, kMaxGrossM);
    law.gross_hi_m = attr_real(n, "gross_hi_m", where, true, 0, 0, kMaxGrossM);
    law.gross_pos_frac = attr_real(n, "gross_pos_frac", where, true, 0, 0, 1);
    require(law.bias_sd_m >= 0 && law.noise_sigma_m >= 0 && law.cluster_sd_m >= 0, where, "bias_sd_m", "negative spread",
            "spreads >= 0");
    require(law.gross_rate >= 0 && law.gross_rate <= 1 && law.cluster_frac >= 0 && law.cluster_frac <= 1 &&
                law.gross_pos_frac >= 0 && law.gross_pos_frac <= 1,
            where, "gross_rate", "not a probability", "gross_rate, cluster_frac, gross_pos_frac in [0, 1]");
    const size_t slash = group.find('/');
    if (group == "los") continue;  // LOS keeps the pooled law: its persistence is the link fields (errors.md)
    if (slash == std::string::npos) throw InputError(where, "group", "'" + group + "' is not a group", "los or <link>/<material>");
    const std::string link = group.substr(0, slash), material = group.substr(slash + 1);
    const int k = laws.find(material);
    if (k < 0) throw InputError(where, "group", "material '" + material + "' is not in the channel file", laws.names());
    Material& m = laws.materials[static_cast<size_t>(k)];
    if (link == "anchor_tag") m.placement_at = law;
    else if (link == "anchor_anchor") m.placement_aa = law;
    else throw InputError(where, "group", "'" + link + "' is not a link", "anchor_tag or anchor_anchor");
  }
  for (const Material& m : laws.materials)
    if (!m.placement_at.have)
      throw InputError(path, "group", "material '" + m.name + "' has no anchor_tag placement law", "anchor_tag/" + m.name);
}

bool segment_crosses_ring(const std::vector<Point2>& ring, Point2 a, Point2 b) {
  for (size_t k = 0; k + 1 < ring.size(); ++k)
    if (segments_intersect(a, b, ring[k], ring[k + 1])) return true;
  return false;
}

bool point_in_ring(const std::vector<Point2>& ring, Point2 p) {
  bool inside = false;
  for (size_t k = 0; k + 1 < ring.size(); ++k) {
    const Point2 c = ring[k], d = ring[k + 1];
    if ((c.y_m > p.y_m) != (d.y_m > p.y_m) &&
        p.x_m < c.x_m + (p.y_m - c.y_m) * (d.x_m - c.x_m) / (d.y_m - c.y_m))
      inside = !inside;
  }
  return inside;
}

Channel::Channel(ChannelLaws laws, std::vector<Obstacle> obstacles, ChannelSettings settings)
    : laws_(std::move(laws)), obstacles_(std::move(obstacles)), settings_(settings) {
  for (const Obstacle& o : obstacles_) {
    const int k = laws_.find(o.material);
    if (k < 0) throw InputError(o.where, "material", "'" + o.material + "' is not in the channel file", "one of " + laws_.names());
    material_of_.push_back(k);
  }
}

bool segment_meets_prism(const std::vector<Point2>& ring, double z_bottom_m, double z_top_m, Point3 a, Point3 b) {
  // The parameters t in [0, 1] of a + t (b - a) whose height lies in [z_bottom, z_top]: one interval [lo, hi].
  double lo = 0.0, hi = 1.0;
  const double dz = b.z_m - a.z_m;
  if (dz == 0.0) {
    if (!(a.z_m >= z_bottom_m && a.z_m <= z_top_m)) return false;
  } else {
    const double t1 = (z_bottom_m - a.z_m) / dz, t2 = (z_top_m - a.z_m) / dz;
    lo = std::fmax(lo, std::fmin(t1, t2));
    hi = std::fmin(hi, std::fmax(t1, t2));
    if (lo > hi) return false;
  }
  // The segment meets the prism iff its part at those heights meets the closed footprint in x-y: the 2-D test
  // (an edge crossed or touched, or an end inside) of that sub-segment, exact up to the rounding of its ends.
  auto at = [&](double t) -> Point2 {
    if (t == 0.0) return {a.x_m, a.y_m};
    if (t == 1.0) return {b.x_m, b.y_m};
    return {a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)};
  };
  const Point2 p = at(lo), q = at(hi);
  return segment_crosses_ring(ring, p, q) || point_in_ring(ring, p) || point_in_ring(ring, q);
}

int Channel::blocking_3d(Point3 a, Point3 b) const {
  const int k = blocking_obstacle_3d(a, b);
  return k < 0 ? -1 : material_of_[static_cast<size_t>(k)];
}

int Channel::blocking_obstacle_3d(Point3 a, Point3 b) const {
  int best = -1, best_k = -1;
  const Point2 a2{a.x_m, a.y_m}, b2{b.x_m, b.y_m};
  for (size_t i = 0; i < obstacles_.size(); ++i) {
    const Obstacle& o = obstacles_[i];
    const std::vector<Point2>& ring = o.ring;
    // A radio inside an obstacle (an agent over a plant row) is blocked too. Unbounded in height (the
    // default): the 2-D test of the x-y segment; a prism (issue 19): the 3-D segment against it.
    if (o.bounded() ? !segment_meets_prism(ring, o.z_bottom_m, o.z_top_m, a, b)
                    : !(segment_crosses_ring(ring, a2, b2) || point_in_ring(ring, a2) || point_in_ring(ring, b2)))
      continue;
    // Several obstacles on one link: the most obstructive material (largest median excess) decides.
    const int m = material_of_[i];
    if (best < 0 || laws_.materials[static_cast<size_t>(m)].anchor_tag.gross_median_m >
                        laws_.materials[static_cast<size_t>(best)].anchor_tag.gross_median_m) {
      best = m;
      best_k = static_cast<int>(i);
    }
  }
  return best_k;
}

double PlacementLaw::sample_noise(Rng& rng) const {
  // Two uniforms and a normal per draw, whatever the branch, so the stream's use never depends on the path.
  const double u = rng.uniform(), v = rng.uniform(), z = rng.normal();
  if (u < gross_rate) {
    const double w = u / gross_rate;  // uniform in [0, 1) again
    if (w < cluster_frac) return cluster_mean_m + cluster_sd_m * z;
    const double mag = gross_lo_m + (gross_hi_m - gross_lo_m) * v;
    return (w - cluster_frac) / (1.0 - cluster_frac) < gross_pos_frac ? mag : -mag;
  }
  return noise_sigma_m * z;
}

namespace {
// The bias of one (link, obstacle) at p: mean + a stationary field with the placements' spread (issue 20).
double placement_bias_m(const PlacementLaw& law, uint64_t seed, uint64_t link_a, uint64_t link_b, int obstacle,
                        double corr_m, Point2 p) {
  Rng r(seed, hash3(link_a, link_b, static_cast<uint64_t>(obstacle)), Purpose::kErrNlosPlacement);
  if (law.bias_sd_m <= 0) return law.bias_mean_m;
  constexpr int kFeatures = 16;
  const double w_sigma = std::sqrt(2.0) / corr_m;
  double s = 0;
  for (int k = 0; k < kFeatures; ++k) {
    const double wx = r.normal(w_sigma), wy = r.normal(w_sigma), ph = 2.0 * M_PI * r.uniform();
    s += std::cos(wx * p.x_m + wy * p.y_m + ph);
  }
  return law.bias_mean_m + law.bias_sd_m * std::sqrt(2.0 / kFeatures) * s;
}
constexpr uint64_t kAnchorKey = 1ULL << 40;  // anchor j's end of a link: kAnchorKey + j (agents are below)
}  // namespace

double Channel::tdoa_error_placement_3d_m(Point3 p3, Point3 a_i, Point3 a_j, uint64_t agent, int i, int j, Rng& rng) const {
  const Point2 p{p3.x_m, p3.y_m};  // the bias field is a function of the tag's x-y
  const int ki = blocking_obstacle_3d(p3, a_i), kj = blocking_obstacle_3d(p3, a_j), kij = blocking_obstacle_3d(a_i, a_j);
  if (ki < 0 && kj < 0 && kij < 0) return laws_.los.sample(rng);
  const uint64_t seed = settings_.seed;
  const double corr = settings_.placement_corr_m;
  double x = 0.0;
  auto law_at = [&](int k) -> const PlacementLaw& {
    return laws_.materials[static_cast<size_t>(material_of_[static_cast<size_t>(k)])].placement_at;
  };
  if (kj >= 0) x += placement_bias_m(law_at(kj), seed, agent, kAnchorKey + static_cast<uint64_t>(j), kj, corr, p) +
                    law_at(kj).sample_noise(rng);
  if (ki >= 0) x -= placement_bias_m(law_at(ki), seed, agent, kAnchorKey + static_cast<uint64_t>(i), ki, corr, p) +
                    law_at(ki).sample_noise(rng);
  if (kij >= 0) {
    const Material& m = laws_.materials[static_cast<size_t>(material_of_[static_cast<size_t>(kij)])];
    if (m.placement_aa.have) {
      const uint64_t lo = kAnchorKey + static_cast<uint64_t>(std::min(i, j)), hi = kAnchorKey + static_cast<uint64_t>(std::max(i, j));
      x += placement_bias_m(m.placement_aa, seed, lo, hi, kij, corr, p) + m.placement_aa.sample_noise(rng);
    } else {
      x += laws_.los.sample(rng);
    }
  }
  return x;
}

double Channel::twr_error_placement_m(Point2 p, Point2 q, int a, int b, Rng& rng) const {
  const int k = blocking_obstacle(p, q);
  if (k < 0) return settings_.twr_los.sample_m(rng);
  const PlacementLaw& law = laws_.materials[static_cast<size_t>(material_of_[static_cast<size_t>(k)])].placement_at;
  const uint64_t lo = static_cast<uint64_t>(std::min(a, b)), hi = static_cast<uint64_t>(std::max(a, b));
  return placement_bias_m(law, settings_.seed, lo, hi, k, settings_.placement_corr_m, {0.5 * (p.x_m + q.x_m), 0.5 * (p.y_m + q.y_m)}) +
         law.sample_noise(rng);
}

double Channel::tdoa_error_3d_m(Point3 p, Point3 a_i, Point3 a_j, Rng& rng) const {
  const int mi = blocking_3d(p, a_i), mj = blocking_3d(p, a_j), mij = blocking_3d(a_i, a_j);
  if (mi < 0 && mj < 0 && mij < 0) return laws_.los.sample(rng);
  // One blocked link is exactly the fitted case; several are summed (beyond the data: docs/channel.md).
  double x = 0.0;
  if (mj >= 0) x += laws_.materials[static_cast<size_t>(mj)].anchor_tag.sample(rng);  // |p - a_j| too long: d_ij grows
  if (mi >= 0) x -= laws_.materials[static_cast<size_t>(mi)].anchor_tag.sample(rng);  // |p - a_i| too long: d_ij shrinks
  if (mij >= 0) {
    const Material& m = laws_.materials[static_cast<size_t>(mij)];
    x += (m.has_anchor_anchor ? m.anchor_anchor : laws_.los).sample(rng);
  }
  return x;
}

Channel::ErrorPrior Channel::tdoa_error_prior_3d(Point3 p, Point3 a_i, Point3 a_j) const {
  const int mi = blocking_3d(p, a_i), mj = blocking_3d(p, a_j), mij = blocking_3d(a_i, a_j);
  ErrorPrior e;
  if (mi < 0 && mj < 0 && mij < 0) return e;  // LOS: the filter's own sigma_tdoa stands
  e.nlos = true;
  auto add = [&e](const ErrorLaw& law, double sign) {
    e.mean_m += sign * law.body_mean_m();
    e.variance_m2 += law.body_variance_m2();
  };
  if (mj >= 0) add(laws_.materials[static_cast<size_t>(mj)].anchor_tag, 1.0);
  if (mi >= 0) add(laws_.materials[static_cast<size_t>(mi)].anchor_tag, -1.0);
  if (mij >= 0) {
    const Material& m = laws_.materials[static_cast<size_t>(mij)];
    add(m.has_anchor_anchor ? m.anchor_anchor : laws_.los, 1.0);
  }
  return e;
}

Channel::ErrorPrior Channel::twr_error_prior(Point2 p, Point2 q) const {
  ErrorPrior e;
  const int m = blocking(p, q);
  if (m < 0) return e;
  const ErrorLaw& law = laws_.materials[static_cast<size_t>(m)].anchor_tag;
  e.nlos = true;
  e.mean_m = law.body_mean_m();
  e.variance_m2 = law.body_variance_m2();
  return e;
}

double Channel::twr_error_m(Point2 p, Point2 q, Rng& rng) const {
  const int m = blocking(p, q);
  if (m < 0) return settings_.twr_los.sample_m(rng);
  return laws_.materials[static_cast<size_t>(m)].anchor_tag.sample(rng);
}

double Channel::loss_probability(Point2 a, Point2 b) const {
  const double d_m = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  const double base = blocking(a, b) >= 0 ? settings_.loss_nlos : settings_.loss_los;
  return std::fmin(1.0, base + settings_.loss_per_m * d_m);
}

std::shared_ptr<const Channel> build_channel(const Params& p) {
  if (p.channel == "off") return nullptr;
  ChannelSettings s;
  s.loss_los = p.channel_loss_los;
  s.loss_nlos = p.channel_loss_nlos;
  s.loss_per_m = p.channel_loss_per_m;
  s.drift_sigma_ppm = p.clock_drift_ppm;
  s.twr_los = twr_noise_law(p);
  s.radio_height_m = p.flow_height_m;
  ChannelLaws laws = load_channel_laws(p.channel_file);
  if (!p.channel_placement_file.empty()) {
    load_placement_laws(p.channel_placement_file, laws);
    s.placements = true;
    s.placement_corr_m = p.err_link_bias_corr_m;
    s.seed = p.seed;
  }
  return std::make_shared<const Channel>(std::move(laws), p.obstacles, s);
}

double agent_clock_drift(const Channel& ch, uint64_t seed, uint64_t agent) { return ch.agent_drift(seed, agent); }

bool Channel::lost(Point2 a, Point2 b, Rng& rng) const { return rng.uniform() < loss_probability(a, b); }

}  // namespace uwbsim::channel
