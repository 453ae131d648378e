// The one loop of every engine (issue 21): per tick, sense all -> estimate -> act all (in the spirit
// of MuJoCo's mj_step1 / mj_step2). The estimate stage is each agent's own estimator, or, when the
// scheme's joint filter steers (scheme central), that filter on every agent's input of the tick.
// Agents are independent within an epoch, so the engines may give each task a range of agents; a
// joint filter makes the swarm one task. Between epochs (serial): the oracle reads the tape, the
// radio answers, the responders' estimators take their pairwise halves, the radio delivers.
#pragma once
#include <cstdint>

#include "world.h"

namespace uwbsim {

/// Epoch k of agents [i0, i1): the whole swarm when w.joint steers.
void step_epoch(World& w, int64_t k, int i0, int i1);

/// The serial part after every agent finished epoch k.
void between_epochs(World& w, int64_t k);

/// Agents per task of epoch k's step: every agent when a joint filter steers, else `per_task`.
inline int agents_per_task(const World& w, int per_task) { return w.joint ? w.S.n_agents() : per_task; }

}  // namespace uwbsim
