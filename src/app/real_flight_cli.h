// --real-flight DIR and --twin DIR (issue 19, docs/real_flights.md): the command-line side, kept apart
// from cli.cpp's run path. Loads the flight, compiles the preferences (the flight's obstacles as the
// channel's when it has obstacles.csv), builds the inputs (recorded or simulated), runs the EKF and writes
// --summary / --log all or nothing.
#pragma once
#include <string>

#include "uwbsim/params.h"

namespace uwbsim {

struct RealFlightOptions {
  bool twin = false;
  std::string dir, conf, summary, log;
  bool quiet = false;
};

/// Returns the exit status; throws InputError / OutputError / RunDiverged like a run.
int real_flight_main(Params prefs, const RealFlightOptions& o);

}  // namespace uwbsim
