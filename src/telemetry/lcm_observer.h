// LCM telemetry: an observer that publishes the run on LCM (SPEC 8 --lcm URL).
// Channels: UWBSIM_RUN_INFO (once, first), UWBSIM_STATE_<id> (the log rows, at the
// chosen rate), UWBSIM_UWB (every measurement an EKF processed), UWBSIM_SUMMARY (once, last).
#pragma once
#include <memory>
#include <string>

#include "uwbsim/params.h"
#include "uwbsim/sim.h"

namespace lcm {
class LCM;
}

namespace uwbsim::telemetry {

struct LcmOptions {
  double hz = 0;           // agent-state rate; 0 = every log row (log_hz). Must divide log_hz.
  std::string params_xml;  // resolved preferences, carried in run_info_t
};

/// Agent-state messages go out every `log_rows_per_message` log rows. Throws InputError
/// (naming --lcm-hz) if `hz` does not divide the log rate.
int log_rows_per_message(double hz, const Params& p);

/// Opens the LCM provider `url` (udpm://, file://…?mode=w, memq://). Throws InputError
/// if LCM cannot open it or the rate is bad.
std::unique_ptr<Observer> make_lcm_observer(const std::string& url, const LcmOptions& o, const Params& p);

/// Publishes through an LCM instance the caller owns (tests: memq://, where publisher and
/// subscriber must share the instance).
std::unique_ptr<Observer> make_lcm_observer(std::shared_ptr<lcm::LCM> lcm, const LcmOptions& o, const Params& p);

constexpr const char* kChannelRunInfo = "UWBSIM_RUN_INFO";
constexpr const char* kChannelStatePrefix = "UWBSIM_STATE_";
constexpr const char* kChannelUwb = "UWBSIM_UWB";
constexpr const char* kChannelSummary = "UWBSIM_SUMMARY";

}  // namespace uwbsim::telemetry
