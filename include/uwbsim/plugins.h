// Compile-time plug-in registry. Each folder under src/agents/, src/controllers/
// and src/beacons/ defines `void uwbsim_register_<kind>_<folder>(PluginRegistry&)`;
// CMake globs the folders and generates the calls, so adding a plug-in is
// adding a folder.
#pragma once
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "uwbsim/controller.h"
#include "uwbsim/vehicle.h"

namespace uwbsim {

struct Params;

/// Turns a received peer range into the (z, R) of the EKF's TWR update (SPEC 5).
/// Returns false when the update must be skipped (degenerate input).
struct RangeInput {
  double range_m, sigma_twr_m;
  double self_x_m, self_y_m, self_pxx, self_pxy, self_pyy;
  double peer_x_m, peer_y_m, peer_pxx, peer_pxy, peer_pyy;
};
using SchemeFn = std::function<bool(const RangeInput&, double& z_m, double& r_m2)>;

struct PluginRegistry {
  std::map<std::string, std::function<std::unique_ptr<Vehicle>(const Params&)>> vehicles;
  std::map<std::string, std::function<std::unique_ptr<Controller>(const Params&)>> controllers;
  std::map<std::string, SchemeFn> schemes;  // beacon plug-ins: inter-agent ranging schemes
  std::map<std::string, std::string> beacons;  // every beacon plug-in, name -> what it does
};

/// The registry with every compiled-in plug-in.
const PluginRegistry& plugins();

}  // namespace uwbsim
