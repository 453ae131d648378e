#include "peer_check.h"

#include <algorithm>
#include <cmath>

namespace uwbsim {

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
  const double bound = s.window * s.nis_mean;
  const double now_s = static_cast<double>(tick) / sim_hz;
  if (!w.blocked && sum > bound) {
    w.blocked = true;
    w.turns = 0;
    w.block_index = static_cast<int>(st.blocks.size());
    st.blocks.push_back({peer, now_s, -1});
  } else if (w.blocked && w.count == s.window && sum <= bound) {
    w.blocked = false;
    st.blocks[static_cast<size_t>(w.block_index)].until_s = now_s;
    w.block_index = -1;
  }
  if (w.blocked) ++st.excluded;
  return !w.blocked;
}

}  // namespace uwbsim
