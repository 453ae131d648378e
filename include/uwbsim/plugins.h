// Compile-time plug-in registry. Each folder under src/agents/, src/controllers/,
// src/beacons/ and src/estimators/ defines `void uwbsim_register_<kind>_<folder>(PluginRegistry&)`;
// CMake globs the folders and generates the calls, so adding a plug-in is
// adding a folder (scripts/new_plugin.sh makes one). The core never names a
// plug-in: each one declares what it needs (SchemePlugin below).
#pragma once
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "uwbsim/controller.h"
#include "uwbsim/vehicle.h"

namespace uwbsim {

struct Params;
struct Scenario;
class AgentEstimator;   // src/estimators/estimator.h: what an estimator implementation provides
struct EstimatorStart;

/// Turns a received peer range into the (z, R) of the EKF's TWR update (SPEC 5).
/// Returns false when the update must be skipped (degenerate input).
struct RangeInput {
  double range_m, sigma_twr_m;
  double self_x_m, self_y_m, self_pxx, self_pxy, self_pyy;
  double peer_x_m, peer_y_m, peer_pxx, peer_pxy, peer_pyy;
};
using SchemeFn = std::function<bool(const RangeInput&, double& z_m, double& r_m2)>;

/// An inter-agent ranging scheme (a beacon plug-in under src/beacons/<name>/) and what it needs.
struct SchemePlugin {
  std::string name;
  std::string what;               // one line for --list-plugins
  bool peer_covariance = false;   // the peer's message carries its 2x2 position covariance
  bool cross_covariance = false;  // tracks cross-covariance factors: two-way exchange, both ends update (SPEC 5.2)
  SchemeFn range_update;          // range + both estimates -> (z, R) for the receiver's scalar update
  bool joint = false;             // one filter over every agent (central): the swarm steps as one task
  bool covariance_intersection = false;  // (z, R) fused as the filter's intersection with the range (ci, mm_twr_ci)
};

/// An estimator implementation (a folder under src/estimators/<name>/, `--set estimator=<name>`).
using EstimatorFactory = std::function<std::unique_ptr<AgentEstimator>(const Scenario&, int agent, const EstimatorStart&)>;
struct EstimatorPlugin {
  std::string name;
  std::string what;       // one line for --list-plugins
  EstimatorFactory make;  // agent `agent`'s estimator, from its initial estimate
};

using VehicleFactory = std::function<std::unique_ptr<Vehicle>(const Params&)>;
using ControllerFactory = std::function<std::unique_ptr<Controller>(const Params&)>;

struct PluginRegistry {
  std::map<std::string, VehicleFactory> vehicles;
  std::map<std::string, ControllerFactory> controllers;
  std::map<std::string, SchemePlugin> schemes;  // beacon plug-ins: inter-agent ranging schemes
  std::map<std::string, EstimatorPlugin> estimators;  // estimator implementations (src/estimators/)
};

/// The registry with every compiled-in plug-in.
const PluginRegistry& plugins();

/// "a|b|c": the names of one kind of plug-in, for messages and --list-params.
std::string plugin_names(const std::string& kind);

}  // namespace uwbsim
