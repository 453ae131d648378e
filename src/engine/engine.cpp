#include "engine.h"

#include <barrier>
#include <thread>
#include <vector>

namespace uwbsim {

void run_serial(World& w, const BetweenEpochs& between) {
  const int n = w.P.agents, m = static_cast<int>(w.P.anchors.size());
  for (int64_t k = 0; k < w.epochs(); ++k) {
    for (int j = 0; j < m; ++j) static_anchor_step(w, j, k);
    if (w.ranging)
      for (int j = 0; j < n; ++j) dynamic_anchor_step(w, j, k);
    for (int i = 0; i < n; ++i) agent_step(w, i, k);
    end_of_epoch(w, k);
    between(k);
  }
}

void run_threads(World& w, const BetweenEpochs& between) {
  const int n = w.P.agents, m = static_cast<int>(w.P.anchors.size());
  const int64_t epochs = w.epochs();
  const int threads = n + m + (w.ranging ? n : 0);
  // The barrier's completion runs on exactly one thread when all have finished epoch k;
  // the epoch counter it advances is read by every thread only after the barrier.
  int64_t k_done = 0;
  auto on_epoch_end = [&]() noexcept {
    end_of_epoch(w, k_done);
    between(k_done);
    ++k_done;
  };
  std::barrier sync(threads, on_epoch_end);
  auto loop = [&](auto step) {
    return [&, step]() {
      for (int64_t k = 0; k < epochs; ++k) {
        step(k);
        sync.arrive_and_wait();
      }
    };
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(threads));
  for (int j = 0; j < m; ++j) pool.emplace_back(loop([&w, j](int64_t k) { static_anchor_step(w, j, k); }));
  if (w.ranging)
    for (int j = 0; j < n; ++j) pool.emplace_back(loop([&w, j](int64_t k) { dynamic_anchor_step(w, j, k); }));
  for (int i = 0; i < n; ++i) pool.emplace_back(loop([&w, i](int64_t k) { agent_step(w, i, k); }));
  for (auto& t : pool) t.join();
}

}  // namespace uwbsim
