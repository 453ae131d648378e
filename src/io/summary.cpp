#include "summary.h"

#include <cinttypes>
#include <cmath>
#include <sstream>

#include "outputs.h"

namespace uwbsim {
namespace {
std::string num(double v) {
  // JSON has no NaN or infinity: a non-finite result must have stopped the run before here.
  if (!std::isfinite(v)) throw std::logic_error("non-finite value in the summary");
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
// A JSON string literal (RFC 8259 section 7): quotes, backslashes and control characters escaped.
std::string str(const std::string& v) {
  std::string o = "\"";
  for (unsigned char c : v) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += static_cast<char>(c);
    } else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += static_cast<char>(c);
    }
  }
  return o + "\"";
}
}  // namespace

std::string summary_json(const RunResult& r) {
  std::ostringstream o;
  int64_t tdoa_app = 0, twr_app = 0, twr_rej = 0, budget = 0, range = 0;
  for (const auto& a : r.per_agent) {
    tdoa_app += a.tdoa_applied;
    twr_app += a.twr_applied;
    twr_rej += a.twr_rejected;
    budget += a.twr_no_reply_budget;
    range += a.twr_no_reply_range;
  }
  char hash[32];
  std::snprintf(hash, sizeof hash, "%016" PRIx64, r.trace_hash);
  o << "{\n";
  o << "  \"agents\": " << r.agents << ",\n";
  o << "  \"scheme\": " << str(r.scheme) << ",\n";
  o << "  \"coverage\": " << str(r.coverage) << ",\n";
  o << "  \"ranging_hz\": " << num(r.ranging_hz) << ",\n";
  o << "  \"seed\": " << r.seed << ",\n";
  o << "  \"engine\": " << str(r.engine) << ",\n";
  o << "  \"sim_time_s\": " << num(r.sim_time_s) << ",\n";
  o << "  \"rmse_m\": " << num(r.rmse_m) << ",\n";
  o << "  \"nees\": " << num(r.nees) << ",\n";
  if (r.oracle) {  // oracle=on (SPEC 5.1): the centralised filter and the PCRB on the same run
    o << "  \"oracle_rmse_m\": " << num(r.oracle_rmse_m) << ",\n";
    o << "  \"oracle_nees\": " << num(r.oracle_nees) << ",\n";
    o << "  \"bound_m\": " << num(r.bound_m) << ",\n";
    o << "  \"rmse_over_bound\": " << num(r.rmse_over_bound) << ",\n";
    o << "  \"oracle_rejected\": " << r.oracle_rejected << ",\n";
  }
  if (r.smoother) {  // reference=smoother (SPEC 5.3): the batch MAP smoother on the same run
    o << "  \"smoother_rmse_m\": " << num(r.smoother_rmse_m) << ",\n";
    o << "  \"smoother_nees\": " << num(r.smoother_nees) << ",\n";
    o << "  \"smoother_iterations\": " << r.smoother_iterations << ",\n";
    o << "  \"smoother_converged\": " << (r.smoother_converged ? "true" : "false") << ",\n";
    o << "  \"smoother_dropped\": " << r.smoother_dropped << ",\n";
  }
  o << "  \"rejected_updates\": " << r.rejected_updates << ",\n";
  o << "  \"tdoa_applied\": " << tdoa_app << ",\n";
  o << "  \"twr_applied\": " << twr_app << ",\n";
  o << "  \"twr_rejected\": " << twr_rej << ",\n";
  // Exchanges asked for but never answered: over the peer's packet budget, or beyond twr_range_m.
  o << "  \"twr_no_reply_budget\": " << budget << ",\n";
  o << "  \"twr_no_reply_range\": " << range << ",\n";
  if (r.ranging) {  // issue 23 (docs/ranging.md): the protocol and what it achieved per pair
    o << "  \"ranging_protocol\": " << str(r.ranging_protocol) << ",\n";
    o << "  \"pair_range_hz\": " << num(r.pair_range_hz) << ",\n";
  }
  if (r.ranging && r.ranging_protocol == "broadcast") {  // the air-time radio's frames
    int64_t sent = 0, received = 0, collided = 0, half = 0, lost = 0, refused = 0, unfused = 0;
    for (const auto& a : r.per_agent) {
      sent += a.frames_sent;
      received += a.frames_received;
      collided += a.frames_collided;
      half += a.frames_half_duplex;
      lost += a.frames_lost;
      refused += a.frames_refused;
      unfused += a.ranges_unfused;
    }
    o << "  \"frames_sent\": " << sent << ",\n";
    o << "  \"frames_received\": " << received << ",\n";
    o << "  \"frames_collided\": " << collided << ",\n";
    o << "  \"frames_half_duplex\": " << half << ",\n";
    o << "  \"frames_lost\": " << lost << ",\n";
    o << "  \"frames_refused\": " << refused << ",\n";
    o << "  \"ranges_unfused\": " << unfused << ",\n";
  }
  if (r.security) {  // issue 24 (docs/security.md): the attack, the defences' drops and exclusions
    int64_t forged = 0, replayed = 0, excluded = 0, episodes = 0;
    for (const auto& a : r.per_agent) {
      forged += a.frames_forged_dropped;
      replayed += a.frames_replayed_dropped;
      excluded += a.twr_excluded;
      episodes += static_cast<int64_t>(a.blocked_peers.size());
    }
    o << "  \"adversary\": " << str(r.adversary) << ",\n";
    o << "  \"peer_check\": " << str(r.peer_check) << ",\n";
    o << "  \"frames_forged_dropped\": " << forged << ",\n";
    o << "  \"frames_replayed_dropped\": " << replayed << ",\n";
    o << "  \"twr_excluded\": " << excluded << ",\n";
    o << "  \"exclusions\": " << episodes << ",\n";
  }
  o << "  \"per_agent\": [\n";
  for (size_t i = 0; i < r.per_agent.size(); ++i) {
    const AgentResult& a = r.per_agent[i];
    o << "    {\"id\": " << a.id << ", \"rmse_m\": " << num(a.rmse_m) << ", \"nees\": " << num(a.nees)
      << ", \"tdoa_applied\": " << a.tdoa_applied << ", \"tdoa_rejected\": " << a.tdoa_rejected
      << ", \"twr_applied\": " << a.twr_applied << ", \"twr_rejected\": " << a.twr_rejected
      << ", \"twr_skipped\": " << a.twr_skipped << ", \"twr_no_reply_budget\": " << a.twr_no_reply_budget
      << ", \"twr_no_reply_range\": " << a.twr_no_reply_range << ", \"flow_applied\": " << a.flow_applied
      << ", \"flow_rejected\": " << a.flow_rejected << ", \"flow_dropped\": " << a.flow_dropped << ", \"tdoa_lost\": " << a.tdoa_lost
      << ", \"twr_lost\": " << a.twr_no_reply_lost << ", \"robust_rejected\": " << a.robust_rejected
      << ", \"robust_downweighted\": " << a.robust_downweighted << ", \"robust_recovered\": " << a.robust_recovered;
    if (r.security) {
      o << ", \"frames_forged_dropped\": " << a.frames_forged_dropped << ", \"frames_replayed_dropped\": "
        << a.frames_replayed_dropped << ", \"frames_injected\": " << a.frames_injected << ", \"twr_excluded\": " << a.twr_excluded
        << ", \"twr_fused_adversary\": " << a.twr_fused_adversary << ", \"peer_nis_max\": " << num(a.peer_nis_max) << ", \"blocked_peers\": [";
      for (size_t k = 0; k < a.blocked_peers.size(); ++k) {
        const AgentResult::BlockedPeer& b = a.blocked_peers[k];
        o << (k ? ", " : "") << "{\"peer\": " << b.peer << ", \"at_s\": " << num(b.at_s)
          << ", \"until_s\": " << (b.until_s < 0 ? std::string("null") : num(b.until_s)) << "}";
      }
      o << "]";
    }
    if (r.oracle)
      o << ", \"oracle_rmse_m\": " << num(a.oracle_rmse_m) << ", \"oracle_nees\": " << num(a.oracle_nees)
        << ", \"bound_m\": " << num(a.bound_m) << ", \"rmse_over_bound\": " << num(a.rmse_over_bound);
    if (r.smoother) o << ", \"smoother_rmse_m\": " << num(a.smoother_rmse_m) << ", \"smoother_nees\": " << num(a.smoother_nees);
    o << "}" << (i + 1 < r.per_agent.size() ? "," : "") << "\n";
  }
  o << "  ],\n";
  o << "  \"groups\": [";
  for (size_t g = 0; g < r.groups.size(); ++g) {
    const GroupResult& gr = r.groups[g];
    o << (g ? ", " : "") << "{\"name\": " << str(gr.name) << ", \"ids\": [";
    for (size_t k = 0; k < gr.ids.size(); ++k) o << (k ? ", " : "") << gr.ids[k];
    o << "], \"rmse_m\": " << num(gr.rmse_m) << ", \"nees\": " << num(gr.nees) << "}";
  }
  o << "],\n";
  o << "  \"trace_hash\": \"" << hash << "\",\n";
  o << "  \"wall_s\": " << num(r.wall_s) << "\n";
  o << "}\n";
  return o.str();
}

void write_summary(const RunResult& r, const std::string& path) { write_file_atomically(path, summary_json(r)); }

void print_table(const RunResult& r, std::FILE* out) {
  std::fprintf(out, "\nUWB Swarmulator: %d agent(s), scheme %s, coverage %s, ranging %g Hz, seed %" PRIu64 ", %g s simulated in %.3f s (%s engine)\n",
               r.agents, r.scheme.c_str(), r.coverage.c_str(), r.ranging_hz, r.seed, r.sim_time_s, r.wall_s, r.engine.c_str());
  std::fprintf(out, "%-7s %10s %9s %12s %12s %12s %12s\n", "agent", "rmse_m", "nees", "tdoa_used", "tdoa_reject",
               "twr_used", "twr_reject");
  int64_t ta = 0, tr = 0, wa = 0, wr = 0, nb = 0, nr = 0;
  for (const AgentResult& a : r.per_agent) {
    nb += a.twr_no_reply_budget;
    nr += a.twr_no_reply_range;
    std::fprintf(out, "%-7d %10.4f %9.3f %12" PRId64 " %12" PRId64 " %12" PRId64 " %12" PRId64 "\n", a.id, a.rmse_m,
                 a.nees, a.tdoa_applied, a.tdoa_rejected, a.twr_applied, a.twr_rejected);
    ta += a.tdoa_applied;
    tr += a.tdoa_rejected;
    wa += a.twr_applied;
    wr += a.twr_rejected;
  }
  std::fprintf(out, "%-7s %10.4f %9.3f %12" PRId64 " %12" PRId64 " %12" PRId64 " %12" PRId64 "\n", "swarm", r.rmse_m,
               r.nees, ta, tr, wa, wr);
  for (const GroupResult& g : r.groups)
    std::fprintf(out, "%-7s %10.4f %9.3f   (group of %zu agent%s)\n", g.name.c_str(), g.rmse_m, g.nees, g.ids.size(),
                 g.ids.size() == 1 ? "" : "s");
  if (nb + nr > 0)  // never silently: the budget and the range limit cost exchanges
    std::fprintf(out, "TWR exchanges not answered: %" PRId64 " over the radio budget (radio_budget_pps), %" PRId64
                      " beyond twr_range_m\n", nb, nr);
  if (r.security) {  // issue 24: what the defences dropped and excluded, never silently
    int64_t forged = 0, replayed = 0, excluded = 0, episodes = 0;
    for (const AgentResult& a : r.per_agent) {
      forged += a.frames_forged_dropped;
      replayed += a.frames_replayed_dropped;
      excluded += a.twr_excluded;
      episodes += static_cast<int64_t>(a.blocked_peers.size());
    }
    std::fprintf(out, "adversary %s, peer_check %s: %" PRId64 " forged and %" PRId64 " replayed frames dropped, %" PRId64
                      " ranges of excluded peers not fused, %" PRId64 " exclusions\n",
                 r.adversary.c_str(), r.peer_check.c_str(), forged, replayed, excluded, episodes);
  }
  if (r.oracle)
    std::fprintf(out, "oracle  %10.4f %9.3f   bound_m %.4f, rmse/bound %.2f, oracle rejected %" PRId64 "\n",
                 r.oracle_rmse_m, r.oracle_nees, r.bound_m, r.rmse_over_bound, r.oracle_rejected);
  if (r.smoother)
    std::fprintf(out, "smoother %9.4f %9.3f   %d Gauss-Newton passes, %s, %" PRId64 " measurements dropped\n",
                 r.smoother_rmse_m, r.smoother_nees, r.smoother_iterations, r.smoother_converged ? "converged" : "NOT converged",
                 r.smoother_dropped);
  std::fprintf(out, "trace_hash %016" PRIx64 "\n", r.trace_hash);
}

}  // namespace uwbsim
