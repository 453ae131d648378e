// The digital twin of a recorded flight (issue 19, SPEC 10; docs/real_flights.md "The twin"): the truth
// path as the trajectory (a C2 spline through the Vicon body positions every kTwinKnot_s, the simulator's
// Trajectory), the surveyed 3-D anchors, obstacles.csv as the channel's obstacles, and the flight's own
// sensor schedule (every IMU, TDOA, ToF and flow timestamp, the same anchor pairs): each measurement is
// simulated from the path with the preferences' sensor and channel errors (accelerometer noise, bias and
// walk; sigma_tdoa_m or the fitted channel; the ToF's noise; flow counts noise), then the same input
// builder rules and the same estimator as the real replay. The twin's vehicle follows the truth path
// exactly: the gap it measures is the sensors' and the estimator's, not the controller's.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "inputs.h"
#include "uwbsim/scenario.h"
#include "uwbsim/trajectory.h"

namespace uwbsim::realflight {

/// Spacing of the twin trajectory's way-points along the truth path.
inline constexpr double kTwinKnot_s = 0.1;

/// The truth path as way-points (t, x, y) of the body every kTwinKnot_s (the truth sample nearest each knot
/// time, interpolated), and the height as (t, z, 0).
std::vector<Waypoint> truth_waypoints(const Flight& f, bool height);

/// The twin's inputs for seed p.seed.
Inputs twin_inputs(const Scenario& s, const Flight& f, const BuildSettings& b, const std::string& where);

/// The obstacles of obstacles.csv in the text form of the `obstacles` preference (materials of the
/// channel file: wood_shelf -> wooden_shelf, plastic_box -> plastic, metal_cabinet -> metal). Empty if none.
std::string obstacles_preference(const Flight& f, const std::string& where);

}  // namespace uwbsim::realflight
