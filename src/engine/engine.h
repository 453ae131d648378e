// The two engines: the same step functions, on one thread or on one thread
// per agent, static anchor and dynamic anchor, in lockstep epochs.
#pragma once
#include <functional>

#include "world.h"

namespace uwbsim {

/// Called once between epochs (after epoch k), on one thread, while no step runs.
using BetweenEpochs = std::function<void(int64_t k)>;

void run_serial(World& w, const BetweenEpochs& between);
void run_threads(World& w, const BetweenEpochs& between);

}  // namespace uwbsim
