#include "engine.h"

#include <algorithm>
#include <thread>

#include "pool.h"
#include "step.h"

namespace uwbsim {
namespace {

// Agents per pool task: enough that claiming a task costs little next to stepping it.
int pool_agents_per_task(int n, int workers) { return std::max(1, n / (8 * std::max(1, workers))); }

void run_parallel(World& w, int helpers, bool own_task, int per_task, const BetweenEpochs& between) {
  const int n = w.S.n_agents();
  const int tasks = (n + per_task - 1) / per_task;
  EpochPool pool(helpers, own_task, tasks);
  int64_t k = 0;
  const std::function<void(int)> step = [&](int t) { step_epoch(w, k, t * per_task, std::min(n, (t + 1) * per_task)); };
  for (; k < w.epochs(); ++k) {
    pool.run(tasks, step);
    between_epochs(w, k);
    between(k);
  }
}

}  // namespace

void run_serial(World& w, const BetweenEpochs& between) {
  const int n = w.S.n_agents(), per_task = agents_per_task(w, 1);
  for (int64_t k = 0; k < w.epochs(); ++k) {
    for (int i = 0; i < n; i += per_task) {
      // The next agents' state, two steps ahead for their structs and one for what they point to.
      if (per_task == 1 && i + 2 < n) agent_prefetch(w.agents[static_cast<size_t>(i + 2)], false);
      if (per_task == 1 && i + 1 < n) agent_prefetch(w.agents[static_cast<size_t>(i + 1)], true);
      step_epoch(w, k, i, std::min(n, i + per_task));
    }
    between_epochs(w, k);
    between(k);
  }
}

void run_pool(World& w, int workers, const BetweenEpochs& between) {
  const int n = w.S.n_agents();
  workers = std::clamp(workers, 1, n);
  if (workers == 1 || w.joint) return run_serial(w, between);  // a joint filter: one task, the same bits
  run_parallel(w, workers - 1, false, pool_agents_per_task(n, workers), between);
}

void run_threads(World& w, const BetweenEpochs& between) {
  if (w.joint) return run_serial(w, between);
  run_parallel(w, w.S.n_agents() - 1, true, 1, between);
}

void run_engine(World& w, const BetweenEpochs& between) {
  switch (w.S.engine) {
    case EngineKind::kSerial: return run_serial(w, between);
    case EngineKind::kThreads: return run_threads(w, between);
    case EngineKind::kPool: {
      const int k = w.S.threads > 0 ? w.S.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      return run_pool(w, k, between);
    }
  }
}

}  // namespace uwbsim
