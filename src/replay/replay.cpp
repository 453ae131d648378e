#include "replay.h"

#include "../estimators/estimator.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "../core/text.h"
#include "../io/flight_log.h"
#include "uwbsim/ekf.h"
#include "uwbsim/error.h"
#include "uwbsim/plugins.h"

namespace uwbsim {

void check_replayable(const Scenario& s, const std::string& where) {
  if (s.scheme->cross_covariance || s.scheme->joint)
    throw InputError(where, "scheme",
                     "scheme=" + s.prefs.scheme + " cannot go through a flight log: its updates are joint (" +
                         (s.scheme->joint ? "one filter over the swarm" : "cross-covariance factors at both ends") + ")",
                     "a scheme whose receiver alone applies each range, e.g. cicu");
  if (s.flow)
    throw InputError(where, "flow", "flow=on cannot go through a flight log: the Flowdeck's frames are not in its format",
                     "flow=off");
}

namespace {

// One replayed agent: its estimator (the preferences' `estimator`) and its books.
struct AgentReplay {
  bool started = false;
  double last_t_s = 0;
  std::unique_ptr<AgentEstimator> est;
  AgentResult counts;
  PeerCheckState check;
  EstimatorInput input;
  ReplayAgent out;
};

// What a flight log's numbers may be (finite is not enough: one acc_x_mps2 of 1e300 replayed to a
// position of 4e297 m with exit 0). Positions within the preferences' own bound on coordinates
// (zone_center_x_m: 1,000 km); speeds to 1 km/s; accelerations to 10^4 m/s^2 (about 1,000 g: a
// Crazyflie's accelerometer saturates at 24 g, the simulator's noise sigma is at most 100 m/s^2); a
// prediction step to 10 s; variances to 10^12 m^2 (1,000 km sigma); times in the trajectories' 0 .. 10^6 s.
struct Bound {
  double lo, hi;
};
constexpr double kPosM = 1e6, kVelMps = 1e3, kAccMps2 = 1e4, kVarM2 = 1e12;
Bound column_bound(const std::string& c) {
  static const std::map<std::string, Bound> b = {
      {"t_s", {0, 1e6}},          {"true_x_m", {-kPosM, kPosM}},    {"true_y_m", {-kPosM, kPosM}},
      {"est_x_m", {-kPosM, kPosM}}, {"est_y_m", {-kPosM, kPosM}},   {"est_vx_mps", {-kVelMps, kVelMps}},
      {"est_vy_mps", {-kVelMps, kVelMps}}, {"pxx_m2", {0, kVarM2}}, {"pxy_m2", {-kVarM2, kVarM2}},
      {"pyy_m2", {0, kVarM2}},    {"acc_x_mps2", {-kAccMps2, kAccMps2}}, {"acc_y_mps2", {-kAccMps2, kAccMps2}},
      {"pred_dt_s", {0, 10}},     {"tdoa_d_m", {-kPosM, kPosM}},    {"init_x_m", {-kPosM, kPosM}},
      {"init_y_m", {-kPosM, kPosM}}, {"init_vx_mps", {-kVelMps, kVelMps}}, {"init_vy_mps", {-kVelMps, kVelMps}}};
  const auto it = b.find(c);
  return it == b.end() ? Bound{-1e300, 1e300} : it->second;
}
// The fields of one `twr` item after the sender: range_m, peer_x_m, peer_y_m, peer_pxx, peer_pxy, peer_pyy.
constexpr Bound kTwrBounds[6] = {{0, kPosM}, {-kPosM, kPosM}, {-kPosM, kPosM}, {0, kVarM2}, {-kVarM2, kVarM2}, {0, kVarM2}};

class Reader {
 public:
  Reader(std::string file, int64_t line, const std::vector<std::string>& fields, const std::map<std::string, size_t>& col)
      : file_(std::move(file)), line_(line), f_(fields), col_(col) {}
  std::string where() const { return file_ + ":" + std::to_string(line_); }
  const std::string& text(const char* c) const { return f_[col_.at(c)]; }
  bool empty(const char* c) const { return text(c).empty(); }
  double number(const char* c, const std::string& t, Bound b, const char* field = nullptr) const {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      throw InputError(where(), c, "'" + t + "' is not a number", "a finite decimal number");
    if (v < b.lo || v > b.hi) {
      char e[96];
      std::snprintf(e, sizeof e, "a number in %g .. %g", b.lo, b.hi);
      throw InputError(where(), c, (field ? std::string(field) + " " : std::string()) + "'" + t + "' is out of range", e);
    }
    return v;
  }
  double number(const char* c) const { return number(c, text(c), column_bound(c)); }
  std::optional<double> maybe(const char* c) const {
    if (empty(c)) return std::nullopt;
    return number(c);
  }
  int integer(const char* c, const std::string& t, int lo, int hi, const std::string& what) const {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi)
      throw InputError(where(), c, "'" + t + "' is not " + what,
                       "an integer in " + std::to_string(lo) + " .. " + std::to_string(hi));
    return static_cast<int>(v);
  }
  int integer(const char* c, int lo, int hi, const std::string& what) const { return integer(c, text(c), lo, hi, what); }

 private:
  std::string file_;
  int64_t line_;
  const std::vector<std::string>& f_;
  const std::map<std::string, size_t>& col_;
};

// `twr`: `sender:range_m:peer_x_m:peer_y_m:peer_pxx:peer_pxy:peer_pyy` per range, ';' between ranges.
void parse_twr(const Reader& rd, int n_agents, int self, std::vector<TwrDelivery>& out) {
  out.clear();
  const std::string& t = rd.text("twr");
  if (t.empty()) return;
  size_t b = 0;
  for (;;) {
    const size_t e = t.find(';', b);
    const std::string item = t.substr(b, e == std::string::npos ? std::string::npos : e - b);
    std::vector<std::string> v;
    size_t c = 0;
    for (;;) {
      const size_t d = item.find(':', c);
      v.push_back(item.substr(c, d == std::string::npos ? std::string::npos : d - c));
      if (d == std::string::npos) break;
      c = d + 1;
    }
    if (v.size() != 7)
      throw InputError(rd.where(), "twr", "'" + item + "' has " + std::to_string(v.size()) + " fields",
                       "sender:range_m:peer_x_m:peer_y_m:peer_pxx:peer_pxy:peer_pyy, ';' between ranges");
    TwrDelivery w{};
    w.sender = rd.integer("twr", v[0], 0, n_agents - 1, "a sender agent of this flight");
    if (w.sender == self) throw InputError(rd.where(), "twr", "a range from the agent itself", "another agent's id");
    static const char* kField[6] = {"range_m", "peer_x_m", "peer_y_m", "peer_pxx", "peer_pxy", "peer_pyy"};
    double* dst[6] = {&w.range_m, &w.peer_x_m, &w.peer_y_m, &w.peer_pxx, &w.peer_pxy, &w.peer_pyy};
    for (int k = 0; k < 6; ++k) *dst[k] = rd.number("twr", v[static_cast<size_t>(k) + 1], kTwrBounds[k], kField[k]);
    out.push_back(w);
    if (e == std::string::npos) return;
    b = e + 1;
  }
}

// An agent's first row carries its initial state (SPEC 4: Ekf::init); a later row must not.
void start_or_check(const Reader& rd, const Scenario& s, int id, AgentReplay& a) {
  const Params& p = s.prefs;
  const bool have_init = !rd.empty("init_x_m") || !rd.empty("init_y_m") || !rd.empty("init_vx_mps") ||
                         !rd.empty("init_vy_mps");
  if (!a.started) {
    if (rd.empty("init_x_m") || rd.empty("init_y_m") || rd.empty("init_vx_mps") || rd.empty("init_vy_mps"))
      throw InputError(rd.where(), "init_x_m", "agent " + std::to_string(id) + "'s first row has no initial state",
                       "init_x_m, init_y_m, init_vx_mps, init_vy_mps on each agent's first row");
    const EstimatorStart st{rd.number("init_x_m"), rd.number("init_y_m"), rd.number("init_vx_mps"),
                            rd.number("init_vy_mps"), p.ekf_init_sigma_pos_m, p.ekf_init_sigma_vel_mps,
                            p.ekf_accel_bias_sigma_mps2};
    a.est = s.estimator->make(s, id, st);
    a.started = true;
    a.out.id = id;
  } else if (have_init) {
    throw InputError(rd.where(), "init_x_m", "an initial state on a later row of agent " + std::to_string(id),
                     "init_* only on each agent's first row");
  }
}

// The row as the estimator's input at one EKF tick (the tape's record, src/estimators/tape.h).
void read_input(const Reader& rd, const Scenario& s, int id, double t_s, AgentReplay& a) {
  EstimatorInput& in = a.input;
  in.tick = std::llround(t_s * s.prefs.sim_hz);
  in.agent = id;
  in.dt_s = 0;
  in.ax_mps2 = in.ay_mps2 = 0;
  if (const auto dt = rd.maybe("pred_dt_s")) {
    if (!(*dt > 0)) throw InputError(rd.where(), "pred_dt_s", "'" + rd.text("pred_dt_s") + "'", "a number > 0, or empty for no prediction");
    in.ax_mps2 = rd.number("acc_x_mps2");
    in.ay_mps2 = rd.number("acc_y_mps2");
    in.dt_s = *dt;
    ++a.out.predictions;
  }
  const bool ti = !rd.empty("tdoa_i"), tj = !rd.empty("tdoa_j"), td = !rd.empty("tdoa_d_m");
  in.tdoa = ti || tj || td;
  if (in.tdoa) {
    if (!(ti && tj && td))
      throw InputError(rd.where(), ti ? (tj ? "tdoa_d_m" : "tdoa_j") : "tdoa_i", "a TDOA pair with a field missing",
                       "tdoa_i, tdoa_j and tdoa_d_m all given or all empty");
    const int i = rd.integer("tdoa_i", 0, s.n_anchors() - 1, "an anchor of the preferences");
    const int j = rd.integer("tdoa_j", 0, s.n_anchors() - 1, "an anchor of the preferences");
    if (i == j) throw InputError(rd.where(), "tdoa_j", "the same anchor as tdoa_i", "two different anchors");
    in.tdoa_pair = {i, j, rd.number("tdoa_d_m")};
  }
  parse_twr(rd, s.n_agents(), id, in.twr);
}

// The replayed estimate after the row, checked finite, and compared with the logged one when the row has it.
ReplayRow replayed_row(const Reader& rd, const std::map<std::string, size_t>& col, double t_s, int id, int64_t ln,
                       AgentReplay& a) {
  const Ekf& e = a.est->estimate();
  ReplayRow r;
  r.t_s = t_s;
  r.id = id;
  r.line = ln;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.true_x_m = col.count("true_x_m") && !rd.empty("true_x_m") ? rd.number("true_x_m") : nan;
  r.true_y_m = col.count("true_y_m") && !rd.empty("true_y_m") ? rd.number("true_y_m") : nan;
  r.x_m = e.px();
  r.y_m = e.py();
  r.vx_mps = e.vx();
  r.vy_mps = e.vy();
  r.bx_mps2 = e.bx();
  r.by_mps2 = e.by();
  r.pxx = e.pxx();
  r.pxy = e.pxy();
  r.pyy = e.pyy();
  for (double v : {r.x_m, r.y_m, r.vx_mps, r.vy_mps, r.pxx, r.pxy, r.pyy})
    if (!std::isfinite(v))
      throw RunDiverged(rd.where() + ": the replayed estimate of agent " + std::to_string(id) + " is not a finite number");
  ++a.out.rows;
  static const char* kLogged[] = {"est_x_m", "est_y_m", "est_vx_mps", "est_vy_mps", "pxx_m2", "pxy_m2", "pyy_m2"};
  bool all = true;
  for (const char* c : kLogged) all = all && !rd.empty(c);
  if (all) {  // compare with the logged estimate (on-board, or the simulator's own)
    r.have_logged = true;
    r.logged_x_m = rd.number("est_x_m");
    r.logged_y_m = rd.number("est_y_m");
    r.logged_pxx = rd.number("pxx_m2");
    r.logged_pxy = rd.number("pxy_m2");
    r.logged_pyy = rd.number("pyy_m2");
    r.identical = r.x_m == r.logged_x_m && r.y_m == r.logged_y_m && r.vx_mps == rd.number("est_vx_mps") &&
                  r.vy_mps == rd.number("est_vy_mps") && r.pxx == r.logged_pxx && r.pxy == r.logged_pxy &&
                  r.pyy == r.logged_pyy;
    ++a.out.compared_rows;
    if (r.identical) ++a.out.identical_rows;
    a.out.max_abs_diff_pos_m = std::max({a.out.max_abs_diff_pos_m, std::abs(r.x_m - r.logged_x_m), std::abs(r.y_m - r.logged_y_m)});
    a.out.max_abs_diff_cov_m2 = std::max({a.out.max_abs_diff_cov_m2, std::abs(r.pxx - r.logged_pxx),
                                          std::abs(r.pxy - r.logged_pxy), std::abs(r.pyy - r.logged_pyy)});
  }
  return r;
}

}  // namespace

ReplayResult replay_flight_log(const Scenario& s, const std::string& path) {
  check_replayable(s, "--replay " + path);
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot be opened", "a readable flight-log CSV (firmware/README.md \"Flight log CSV\")");
  ReplayResult res;
  res.file = path;
  std::map<std::string, size_t> col;
  size_t n_fields = 0;
  std::vector<AgentReplay> agents(static_cast<size_t>(s.n_agents()));
  std::string line;
  int64_t ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split_fields(line);
    if (col.empty()) {  // the header
      for (size_t i = 0; i < f.size(); ++i) col[f[i]] = i;
      static const char* kNeeded[] = {"t_s", "id", "est_x_m", "est_y_m", "pxx_m2", "pxy_m2", "pyy_m2", "est_vx_mps",
                                      "est_vy_mps", "acc_x_mps2", "acc_y_mps2", "pred_dt_s", "tdoa_i", "tdoa_j",
                                      "tdoa_d_m", "twr", "init_x_m", "init_y_m", "init_vx_mps", "init_vy_mps"};
      for (const char* c : kNeeded)
        if (!col.count(c))
          throw InputError(path + ":" + std::to_string(ln), c, "column missing from the header",
                           "the flight-log columns of firmware/README.md \"Flight log CSV\"");
      n_fields = f.size();
      continue;
    }
    const std::string where = path + ":" + std::to_string(ln);
    if (f.size() != n_fields)
      throw InputError(where, "", std::to_string(f.size()) + " fields", std::to_string(n_fields) + " as in the header");
    const Reader rd(path, ln, f, col);
    const int id = rd.integer("id", 0, s.n_agents() - 1, "an agent of this flight (preference agents)");
    AgentReplay& a = agents[static_cast<size_t>(id)];
    const double t_s = rd.number("t_s");
    if (a.started && !(t_s > a.last_t_s))
      throw InputError(where, "t_s", "time " + rd.text("t_s") + " s of agent " + std::to_string(id) +
                                         " does not follow its previous row's",
                       "times increasing per agent");
    start_or_check(rd, s, id, a);
    a.last_t_s = t_s;
    // The tape read back: the row's EstimatorInput through the estimator's step, as in the run.
    read_input(rd, s, id, t_s, a);
    EstimatorBooks books{a.counts, a.check, nullptr, -1};
    a.est->step(a.input, books);
    ReplayRow r = replayed_row(rd, col, t_s, id, ln, a);
    res.rows.push_back(r);
  }
  if (col.empty()) throw InputError(path, "", "no header line", "the flight-log columns of firmware/README.md");
  if (res.rows.empty()) throw InputError(path, "", "no rows after the header", "one row per agent per EKF step");
  for (AgentReplay& a : agents) {
    if (!a.started) continue;
    a.out.tdoa_applied = a.counts.tdoa_applied;
    a.out.tdoa_rejected = a.counts.tdoa_rejected;
    a.out.twr_applied = a.counts.twr_applied;
    a.out.twr_rejected = a.counts.twr_rejected;
    a.out.twr_skipped = a.counts.twr_skipped + a.counts.twr_excluded;
    res.agents.push_back(a.out);
  }
  return res;
}

std::string replay_csv(const ReplayResult& r) {
  std::string out =
      "t_s,id,true_x_m,true_y_m,est_x_m,est_y_m,sp_x_m,sp_y_m,pxx_m2,pxy_m2,pyy_m2,est_vx_mps,est_vy_mps,"
      "bias_x_mps2,bias_y_mps2,in_zone,logged_est_x_m,logged_est_y_m,logged_pxx_m2,logged_pxy_m2,logged_pyy_m2,"
      "identical\n";
  char b[1024];
  auto num = [](double v) {
    if (std::isnan(v)) return std::string();
    char t[32];
    std::snprintf(t, sizeof t, "%.17g", v);
    return std::string(t);
  };
  for (const ReplayRow& x : r.rows) {
    // sp and in_zone are not estimator outputs: empty, as in a drone's log.
    std::snprintf(b, sizeof b, "%.17g,%d,%s,%s,%.17g,%.17g,,,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,,", x.t_s, x.id,
                  num(x.true_x_m).c_str(), num(x.true_y_m).c_str(), x.x_m, x.y_m, x.pxx, x.pxy, x.pyy, x.vx_mps,
                  x.vy_mps, x.bx_mps2, x.by_mps2);
    out += b;
    if (x.have_logged) {
      std::snprintf(b, sizeof b, "%.17g,%.17g,%.17g,%.17g,%.17g,%d\n", x.logged_x_m, x.logged_y_m, x.logged_pxx,
                    x.logged_pxy, x.logged_pyy, x.identical ? 1 : 0);
      out += b;
    } else {
      out += ",,,,,\n";
    }
  }
  return out;
}

std::string replay_summary_json(const ReplayResult& r) {
  std::ostringstream o;
  o.precision(17);
  int64_t rows = 0, identical = 0, compared = 0;
  double dp = 0, dc = 0;
  for (const ReplayAgent& a : r.agents) {
    rows += a.rows;
    identical += a.identical_rows;
    compared += a.compared_rows;
    dp = std::max(dp, a.max_abs_diff_pos_m);
    dc = std::max(dc, a.max_abs_diff_cov_m2);
  }
  std::string file;
  for (char c : r.file) {
    if (c == '"' || c == '\\') file += '\\';
    file += c;
  }
  o << "{\n  \"replay\": \"" << file << "\",\n  \"rows\": " << rows << ",\n  \"compared_rows\": " << compared
    << ",\n  \"identical_rows\": " << identical << ",\n  \"max_abs_diff_pos_m\": " << dp
    << ",\n  \"max_abs_diff_cov_m2\": " << dc << ",\n  \"per_agent\": [";
  for (size_t i = 0; i < r.agents.size(); ++i) {
    const ReplayAgent& a = r.agents[i];
    o << (i ? "," : "") << "\n    {\"id\": " << a.id << ", \"rows\": " << a.rows << ", \"compared_rows\": " << a.compared_rows
      << ", \"identical_rows\": " << a.identical_rows << ", \"predictions\": " << a.predictions
      << ", \"tdoa_applied\": " << a.tdoa_applied << ", \"tdoa_rejected\": " << a.tdoa_rejected
      << ", \"twr_applied\": " << a.twr_applied << ", \"twr_rejected\": " << a.twr_rejected
      << ", \"twr_skipped\": " << a.twr_skipped << ", \"max_abs_diff_pos_m\": " << a.max_abs_diff_pos_m
      << ", \"max_abs_diff_cov_m2\": " << a.max_abs_diff_cov_m2 << "}";
  }
  o << "\n  ]\n}\n";
  return o.str();
}

std::string replay_table(const ReplayResult& r) {
  std::string out = "replay " + r.file + "\n agent   rows  identical  tdoa ok/rej  twr ok/rej/skip  max|dpos| m  max|dcov| m2\n";
  char b[256];
  for (const ReplayAgent& a : r.agents) {
    std::snprintf(b, sizeof b, " %5d %6lld %6lld/%-6lld %5lld/%-5lld %5lld/%lld/%-5lld %11.3g %12.3g\n", a.id,
                  static_cast<long long>(a.rows), static_cast<long long>(a.identical_rows),
                  static_cast<long long>(a.compared_rows), static_cast<long long>(a.tdoa_applied),
                  static_cast<long long>(a.tdoa_rejected), static_cast<long long>(a.twr_applied),
                  static_cast<long long>(a.twr_rejected), static_cast<long long>(a.twr_skipped), a.max_abs_diff_pos_m,
                  a.max_abs_diff_cov_m2);
    out += b;
  }
  return out;
}

}  // namespace uwbsim
