// The swarmulator command line (SPEC 8).
#pragma once

namespace uwbsim {
/// Parses the options, runs, prints the table; returns the exit status (2 for bad input).
int cli_main(int argc, char** argv);
}  // namespace uwbsim
