// The run's log files as observers (issue 21): the CSV log (--log) reads the log rows, the flight log
// (--flight-log) reads the tape (src/estimators/tape.h). Both write into the caller's output
// transaction (src/io/outputs.h), which commits them with the summary, or removes them all on failure.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "../io/outputs.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"

namespace uwbsim {

/// The files a simulated run writes beside its summary.
struct RunFiles {
  std::string log;         // --log: the CSV log and its preferences copy; empty = none
  std::string flight_log;  // --flight-log; empty = none
};

/// The observers that write `f` into `files` (the preferences copy of the log is added at once).
std::vector<std::unique_ptr<Observer>> make_log_observers(const Scenario& s, const RunFiles& f, OutputTransaction& files);

/// run_scenario with the log observers beside `opt`'s: their files join `files` (the caller commits).
RunResult run_with_files(const Scenario& s, const RunFiles& f, OutputTransaction& files, RunOptions opt = {});

/// The same, committing its own transaction at the end of the run (tests, scripts).
RunResult run_with_files(const Scenario& s, const RunFiles& f, RunOptions opt = {});

}  // namespace uwbsim
