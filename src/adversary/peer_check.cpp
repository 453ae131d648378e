#include "peer_check.h"

#include <algorithm>
#include <cmath>

namespace uwbsim {

// Closed forms for integer k (Abramowitz & Stegun 26.4.4-5): even k a Poisson sum, odd k erfc plus a sum.
double chi2_upper_tail(int k, double x) {
  if (!(x > 0)) return 1.0;
  const double h = 0.5 * x;
  double sum = 0, term = 0;
  if (k % 2 == 0) {
    term = 1;  // h^i / i!
    for (int i = 0; i < k / 2; ++i) {
      sum += term;
      term *= h / (i + 1);
    }
    return std::exp(-h) * sum;
  }
  term = std::sqrt(h) / (0.5 * std::sqrt(3.14159265358979323846));  // h^(1/2) / Gamma(3/2)
  for (int i = 1; i <= (k - 1) / 2; ++i) {
    sum += term;
    term *= h / (i + 0.5);
  }
  return std::erfc(std::sqrt(h)) + std::exp(-h) * sum;
}

double chi2_quantile_upper(int k, double alpha) {
  double lo = 0, hi = 1;
  while (chi2_upper_tail(k, hi) > alpha && hi < 1e6) hi *= 2;
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {  // the tail falls monotonically in x
    const double mid = 0.5 * (lo + hi);
    (chi2_upper_tail(k, mid) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double peer_check_scale(const PeerCheckState& st, int peer) {
  double sum = 0;
  int n = 0;
  for (const PeerCheckState::Window& w : st.peers)
    if (w.peer != peer && !w.blocked) {
      sum += w.sum;
      n += w.count;
    }
  if (n <= 0) return 1.0;
  return std::max(1.0, sum / n);
}

double peer_nis(double d_m, double sigma_twr_m, double self_x_m, double self_y_m, double self_pxx, double self_pxy,
                double self_pyy, double peer_x_m, double peer_y_m, double peer_pxx, double peer_pxy, double peer_pyy) {
  const double dx = self_x_m - peer_x_m, dy = self_y_m - peer_y_m;
  const double r = std::sqrt(dx * dx + dy * dy);
  if (!(r > 1e-9) || !std::isfinite(r)) return -1;
  const double ux = dx / r, uy = dy / r;
  auto along = [ux, uy](double pxx, double pxy, double pyy) { return ux * ux * pxx + 2 * ux * uy * pxy + uy * uy * pyy; };
  const double s = along(self_pxx, self_pxy, self_pyy) + std::max(0.0, along(peer_pxx, peer_pxy, peer_pyy)) +
                   sigma_twr_m * sigma_twr_m;
  const double nu = d_m - r;
  if (!(s > 0) || !std::isfinite(nu)) return -1;
  return nu * nu / s;
}

bool peer_blocked(const PeerCheckState& st, int peer) {
  auto it = std::lower_bound(st.peers.begin(), st.peers.end(), peer,
                             [](const PeerCheckState::Window& w, int p) { return w.peer < p; });
  return it != st.peers.end() && it->peer == peer && it->blocked;
}

bool peer_turn(const PeerCheckSettings& s, PeerCheckState& st, int peer) {
  auto it = std::lower_bound(st.peers.begin(), st.peers.end(), peer,
                             [](const PeerCheckState::Window& w, int p) { return w.peer < p; });
  if (it == st.peers.end() || it->peer != peer || !it->blocked) return true;
  return ++it->turns % s.probe_every == 0;
}

bool peer_check(const PeerCheckSettings& s, PeerCheckState& st, int peer, int64_t tick, int sim_hz, double nis) {
  auto it = std::lower_bound(st.peers.begin(), st.peers.end(), peer,
                             [](const PeerCheckState::Window& w, int p) { return w.peer < p; });
  if (it == st.peers.end() || it->peer != peer) {
    PeerCheckState::Window w;
    w.peer = peer;
    w.nis.assign(static_cast<size_t>(s.window), 0.0);
    it = st.peers.insert(it, std::move(w));
  }
  PeerCheckState::Window& w = *it;
  if (nis < 0) {  // untestable (coinciding estimates): judged by its window as it stands
    if (w.blocked) ++st.excluded;
    return !w.blocked;
  }
  ++st.tested;
  st.max_nis = std::max(st.max_nis, nis);
  // The ring: drop the oldest value once full. The sum is recomputed from the ring (window values)
  // rather than kept incrementally, so rounding never accumulates over a long run.
  w.nis[static_cast<size_t>(w.head)] = nis;
  w.head = (w.head + 1) % s.window;
  w.count = std::min(w.count + 1, s.window);
  double sum = 0;
  for (int k = 0; k < w.count; ++k) sum += w.nis[static_cast<size_t>(k)];
  w.sum = sum;
  const bool fails = s.chi2 ? sum / peer_check_scale(st, peer) > s.bound[static_cast<size_t>(w.count - 1)]
                            : sum > s.window * s.nis_mean;
  const double now_s = static_cast<double>(tick) / sim_hz;
  if (!w.blocked && fails) {
    w.blocked = true;
    w.turns = 0;
    w.block_index = static_cast<int>(st.blocks.size());
    st.blocks.push_back({peer, now_s, -1});
  } else if (w.blocked && w.count == s.window && !fails) {
    w.blocked = false;
    st.blocks[static_cast<size_t>(w.block_index)].until_s = now_s;
    w.block_index = -1;
  }
  if (w.blocked) ++st.excluded;
  return !w.blocked;
}

}  // namespace uwbsim
