#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>

#include "../io/flight_log.h"
#include "../io/log_csv.h"
#include "../io/outputs.h"
#include "engine.h"

namespace uwbsim {

RunResult run_scenario(const Scenario& s, const RunOptions& opt) {
  const Params& p = s.prefs;
  const auto wall0 = std::chrono::steady_clock::now();
  // Observers that re-publish the log get its rows every epoch; one that paces the run owns real_time_factor.
  const bool want_samples = std::any_of(opt.observers.begin(), opt.observers.end(), [](Observer* o) { return o->wants_samples(); });
  const bool paced_by_observer = std::any_of(opt.observers.begin(), opt.observers.end(), [](Observer* o) { return o->paces(); });
  std::unique_ptr<World> w = make_world(s, !opt.log_path.empty() || want_samples);
  w->input.record_events = !opt.observers.empty();
  std::vector<Observer*> watching = opt.observers;
  // The run's files: in the caller's transaction (committed with its summary), else in one of its own.
  std::unique_ptr<OutputTransaction> own_outputs;
  OutputTransaction* outputs = opt.outputs;
  if (!outputs && (!opt.log_path.empty() || !opt.flight_log_path.empty())) {
    own_outputs = std::make_unique<OutputTransaction>();
    outputs = own_outputs.get();
  }
  std::unique_ptr<CsvLog> log;
  if (!opt.log_path.empty()) log = std::make_unique<CsvLog>(outputs->file(opt.log_path), p);
  std::unique_ptr<FlightLog> flight;  // --flight-log: every agent's EKF steps (off: nothing recorded)
  if (!opt.flight_log_path.empty()) {
    std::vector<Ekf> initial;
    for (const AgentSim& a : w->agents) initial.push_back(a.ekf);
    flight = std::make_unique<FlightLog>(outputs->file(opt.flight_log_path), s, initial);
    w->input.flight_log = true;
  }
  const int64_t flush_every = std::max<int64_t>(1, p.sim_hz / s.epoch_ticks);  // about once per simulated second
  auto between = [&](int64_t k) {
    const bool flush = (k + 1) % flush_every == 0 || k + 1 == w->epochs();
    std::vector<SampleView> rows;
    if (want_samples || (log && flush)) rows = take_log_rows(*w);
    if (log && !rows.empty()) log->write(rows, p.sim_hz);
    if (flight) {
      std::vector<const std::vector<FlightStep>*> steps;
      for (const AgentSim& a : w->agents) steps.push_back(&a.flight);
      flight->write(steps);  // in (tick, id) order, as the ground tool sorts its rows
      for (AgentSim& a : w->agents) a.flight.clear();
    }
    if (want_samples && !watching.empty())
      for (Observer* o : watching)
        if (o->wants_samples()) o->on_samples(rows);
    if (!watching.empty()) {
      const std::vector<AgentView> views = agent_views(*w);
      const std::vector<MeasurementEvent> events = take_events(*w);
      std::erase_if(watching, [&](Observer* o) { return !o->on_epoch(std::min((k + 1) * s.epoch_ticks, s.total_ticks), views, events); });
      if (watching.empty()) w->input.record_events = false;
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
  if (log) outputs->text(CsvLog::params_path(opt.log_path), resolved_params_xml(p));
  if (own_outputs) own_outputs->commit();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  for (Observer* o : opt.observers) o->on_finish(r);
  return r;
}

}  // namespace uwbsim
