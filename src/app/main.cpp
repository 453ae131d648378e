#include "cli.h"

int main(int argc, char** argv) { return uwbsim::cli_main(argc, argv); }
