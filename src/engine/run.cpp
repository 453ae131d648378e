#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>

#include "engine.h"

namespace uwbsim {

RunResult run_scenario(const Scenario& s, const RunOptions& opt) {
  const Params& p = s.prefs;
  const auto wall0 = std::chrono::steady_clock::now();
  auto any = [&opt](bool (Observer::*wants)() const) {
    return std::any_of(opt.observers.begin(), opt.observers.end(), [wants](Observer* o) { return (o->*wants)(); });
  };
  // Observers that read the log rows get them every epoch; one that paces the run owns real_time_factor.
  const bool want_samples = any(&Observer::wants_samples), paced_by_observer = any(&Observer::paces);
  std::unique_ptr<World> w = make_world(s, want_samples);
  if (any(&Observer::wants_tape)) w->input.tape = true;  // the flight log: the tape written
  std::vector<Observer*> active = opt.observers;  // until they stop watching (on_epoch returns false)
  auto watching = [&active] { return std::count_if(active.begin(), active.end(), [](Observer* o) { return o->wants_epochs(); }); };
  w->input.record_events = watching() > 0;
  if (!opt.observers.empty()) {
    const std::vector<AgentView> start = agent_views(*w);
    for (Observer* o : opt.observers) o->on_start(start);
  }
  auto between = [&](int64_t k) {
    if (want_samples) {
      const std::vector<SampleView> rows = take_log_rows(*w);
      for (Observer* o : active)
        if (o->wants_samples()) o->on_samples(rows);
    }
    if (w->input.tape) {
      SwarmTape tape;
      for (const AgentSim& a : w->agents) tape.push_back(&a.tape);
      for (Observer* o : active)
        if (o->wants_tape()) o->on_tape(tape);
    }
    if (w->input.record_events) {
      const std::vector<AgentView> views = agent_views(*w);
      const std::vector<MeasurementEvent> events = take_events(*w);
      const int64_t tick = std::min((k + 1) * s.epoch_ticks, s.total_ticks);
      std::erase_if(active, [&](Observer* o) { return o->wants_epochs() && !o->on_epoch(tick, views, events); });
      if (watching() == 0) w->input.record_events = false;
    }
    if (p.real_time_factor > 0 && !paced_by_observer) {  // pacing for watching only: never changes a result
      const double sim_s = static_cast<double>(std::min((k + 1) * s.epoch_ticks, s.total_ticks)) / p.sim_hz;
      const double due_s = sim_s / p.real_time_factor;
      if (opt.pace)
        opt.pace(due_s);
      else
        std::this_thread::sleep_until(wall0 + std::chrono::duration<double>(due_s));
    }
  };
  run_engine(*w, between);
  RunResult r = world_results(*w);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  for (Observer* o : opt.observers) o->on_finish(r);
  return r;
}

}  // namespace uwbsim
