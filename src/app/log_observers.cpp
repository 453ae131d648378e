#include "log_observers.h"

#include "../io/flight_log.h"
#include "../io/log_csv.h"
#include "uwbsim/params.h"

namespace uwbsim {
namespace {

class CsvLogObserver final : public Observer {
 public:
  CsvLogObserver(CheckedFile& f, const Params& p) : log_(f, p), sim_hz_(p.sim_hz) {}
  bool wants_epochs() const override { return false; }
  bool on_epoch(int64_t, const std::vector<AgentView>&, const std::vector<MeasurementEvent>&) override { return true; }
  bool wants_samples() const override { return true; }
  void on_samples(const std::vector<SampleView>& rows) override { log_.write(rows, sim_hz_); }

 private:
  CsvLog log_;
  double sim_hz_;
};

class FlightLogObserver final : public Observer {
 public:
  FlightLogObserver(CheckedFile& f, const Scenario& s) : log_(f, s) {}
  void on_start(const std::vector<AgentView>& agents) override { log_.start(agents); }
  bool wants_epochs() const override { return false; }
  bool on_epoch(int64_t, const std::vector<AgentView>&, const std::vector<MeasurementEvent>&) override { return true; }
  bool wants_tape() const override { return true; }
  // In (tick, id) order, as the ground tool sorts its rows.
  void on_tape(const std::vector<const std::vector<TapeStep>*>& tape) override { log_.write(tape); }

 private:
  FlightLog log_;
};

}  // namespace

std::vector<std::unique_ptr<Observer>> make_log_observers(const Scenario& s, const RunFiles& f, OutputTransaction& files) {
  std::vector<std::unique_ptr<Observer>> v;
  if (!f.log.empty()) {
    v.push_back(std::make_unique<CsvLogObserver>(files.file(f.log), s.prefs));
    files.text(CsvLog::params_path(f.log), resolved_params_xml(s.prefs));
  }
  if (!f.flight_log.empty()) v.push_back(std::make_unique<FlightLogObserver>(files.file(f.flight_log), s));
  return v;
}

RunResult run_with_files(const Scenario& s, const RunFiles& f, OutputTransaction& files, RunOptions opt) {
  const std::vector<std::unique_ptr<Observer>> logs = make_log_observers(s, f, files);
  for (const auto& o : logs) opt.observers.push_back(o.get());
  return run_scenario(s, opt);
}

RunResult run_with_files(const Scenario& s, const RunFiles& f, RunOptions opt) {
  OutputTransaction files;
  RunResult r = run_with_files(s, f, files, std::move(opt));
  files.commit();
  return r;
}

}  // namespace uwbsim
