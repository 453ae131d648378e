# UWB Swarmulator. Use the root Makefile (make CONTROLLER=... AGENT=... BEACON=...),
# which configures one out-of-source build directory per flag set.
cmake_minimum_required(VERSION 3.18)
project(uwb_swarmulator LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2")
set(CMAKE_C_FLAGS_RELEASE "-O2")

set(CONTROLLER "UWBSIM_controller" CACHE STRING "default controller plug-in (folder under src/controllers)")
set(AGENT "quadrotor" CACHE STRING "default vehicle plug-in (folder under src/agents)")
set(BEACON "cicu" CACHE STRING "default inter-agent scheme plug-in (simple|cu|cicu, folder under src/beacons)")
option(ANIMATION "build the GLFW animation window" OFF)
option(LOG "log every run into logs/ unless --log is given" OFF)
set(SANITIZE "" CACHE STRING "empty, 'address' (ASan+UBSan) or 'thread' (TSan)")

foreach(kind_flag "agents;AGENT" "controllers;CONTROLLER" "beacons;BEACON")
  list(GET kind_flag 0 kind)
  list(GET kind_flag 1 flag)
  if(NOT IS_DIRECTORY "${CMAKE_SOURCE_DIR}/src/${kind}/${${flag}}")
    message(FATAL_ERROR "${flag}=${${flag}}: no folder src/${kind}/${${flag}}")
  endif()
endforeach()

add_compile_options(-Wall -Wextra -Werror)
if(SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
elseif(SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT SANITIZE STREQUAL "")
  message(FATAL_ERROR "SANITIZE must be empty, address or thread")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_library(PUGIXML_LIB pugixml REQUIRED)
find_path(PUGIXML_INCLUDE pugixml.hpp REQUIRED)

include(CTest)
add_subdirectory(firmware)  # shared C scheme code (uwb_schemes) and the firmware's host tests

# Plug-ins: every folder under src/agents, src/controllers, src/beacons and src/estimators is
# compiled in and registered; the make flags (and the preference `estimator`) choose the defaults.
# A folder with its own CMakeLists.txt builds itself (a part, added below) and registers by
#   set_property(GLOBAL APPEND PROPERTY UWBSIM_PART_PLUGINS "<kind>|<name>|<library target>")
# (kind: agent, controller, beacon or estimator), its library defining uwbsim_register_<kind>_<name>.
set(PLUGIN_SOURCES "")
set(PLUGIN_DECLS "")
set(PLUGIN_CALLS "")
foreach(kind agents controllers beacons estimators)
  string(REGEX REPLACE "s$" "" kind1 ${kind})
  file(GLOB dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/${kind}/*")
  list(SORT dirs)
  foreach(d ${dirs})
    if(IS_DIRECTORY ${d} AND NOT EXISTS ${d}/CMakeLists.txt)
      get_filename_component(name ${d} NAME)
      file(GLOB srcs CONFIGURE_DEPENDS "${d}/*.cpp")
      list(APPEND PLUGIN_SOURCES ${srcs})
      string(APPEND PLUGIN_DECLS "void uwbsim_register_${kind1}_${name}(PluginRegistry&);\n")
      string(APPEND PLUGIN_CALLS "    uwbsim_register_${kind1}_${name}(r);\n")
    endif()
  endforeach()
endforeach()

# The simulator core: preferences -> scenario, agents, sensors, radio, estimator, metrics, engines,
# outputs. It never links the observers (live view, telemetry): the app wires those (uwbsim_app).
add_library(uwbsim_core STATIC
  src/core/params.cpp
  src/core/obstacles_text.cpp
  src/core/plugins.cpp
  src/core/scenario.cpp
  src/agent/agent.cpp
  src/sensors/accelerometer.cpp
  src/radio/tdoa_anchor.cpp
  src/radio/tdoa_measurement.cpp
  src/radio/twr_measurement.cpp
  src/radio/peer_link.cpp
  src/radio/airtime/airtime.cpp
  src/radio/airtime/air_medium.cpp
  src/radio/airtime/overlap_sweep.cpp
  src/radio/airtime/broadcast_node.cpp
  src/metrics/metrics.cpp
  src/engine/pool.cpp
  src/trajectory/trajectory.cpp
  src/estimator/ekf.cpp
  src/estimator/mm_tdoa.cpp
  src/estimator/mm_twr.cpp
  src/estimator/robust.cpp
  src/radio/channel/error_law.cpp
  src/radio/channel/channel.cpp
  src/radio/channel/obstacles.cpp
  src/radio/channel/clock_drift.cpp
  src/errors/persistent_errors.cpp
  src/estimator/central_ekf.cpp
  src/estimator/pcrb.cpp
  src/reference/reference.cpp
  src/reference/smoother/smoother.cpp
  src/reference/smoother/smoother_reference.cpp
  src/estimator/mm_flow.cpp
  src/sensors/flow.cpp
  src/engine/world.cpp
  src/engine/engine.cpp
  src/engine/step.cpp
  src/engine/run.cpp
  src/io/log_csv.cpp
  src/io/summary.cpp
  src/io/outputs.cpp
  src/io/paths.cpp
  src/io/flight_log.cpp
  src/io/xml_file.cpp
  src/io/params_file.cpp
  src/replay/replay.cpp
  src/realflight/flight.cpp
  src/realflight/attitude.cpp
  src/realflight/inputs.cpp
  src/realflight/twin.cpp
  src/realflight/estimate.cpp
  src/realflight/crazyflie_replay.cpp
  src/adversary/adversary.cpp
  src/adversary/peer_check.cpp
  src/adversary/bystander.cpp
  ${PLUGIN_SOURCES}
  ${CMAKE_BINARY_DIR}/generated/plugins_generated.cpp)
target_include_directories(uwbsim_core PUBLIC include ${PUGIXML_INCLUDE} PRIVATE src)
target_link_libraries(uwbsim_core PUBLIC Eigen3::Eigen Threads::Threads ${PUGIXML_LIB} uwb_schemes)
target_compile_definitions(uwbsim_core PRIVATE
  UWBSIM_DEFAULT_AGENT="${AGENT}" UWBSIM_DEFAULT_CONTROLLER="${CONTROLLER}" UWBSIM_DEFAULT_SCHEME="${BEACON}"
  $<$<BOOL:${LOG}>:UWBSIM_LOG_ON>)

# The command-line app: options, observers (animation window, screenshots, LCM telemetry), outputs.
add_library(uwbsim_app STATIC src/app/cli.cpp src/app/observers.cpp src/app/real_flight_cli.cpp src/app/log_observers.cpp)
target_include_directories(uwbsim_app PRIVATE src)
target_link_libraries(uwbsim_app PUBLIC uwbsim_core)
target_compile_definitions(uwbsim_app PRIVATE $<$<BOOL:${LOG}>:UWBSIM_LOG_ON>)

add_executable(swarmulator src/app/main.cpp)
target_link_libraries(swarmulator PRIVATE uwbsim_app)

# Unity batches: the core's files compiled 8 to a translation unit, so Eigen and the standard
# headers are parsed and instantiated once per batch instead of once per file (a fresh build of
# swarmulator: about half the CPU time; same bits, tested by the trace hashes). The root Makefile
# turns it on (fresh clones, `make run`); off by default for an edit-compile loop, where one
# changed file would recompile its whole batch.
option(UWBSIM_UNITY "compile uwbsim_core and uwbsim_app as unity batches (faster fresh builds)" OFF)
if(UWBSIM_UNITY)
  set_target_properties(uwbsim_core uwbsim_app PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
endif()

# Optional parts, each in its own folder with its own CMakeLists.txt.
foreach(part src/estimators/crazyflie src/batch src/viz src/telemetry)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
# The plug-ins the parts registered (see "Plug-ins" above), then the registry.
get_property(part_plugins GLOBAL PROPERTY UWBSIM_PART_PLUGINS)
foreach(pp ${part_plugins})
  string(REPLACE "|" ";" f "${pp}")
  list(GET f 0 kind1)
  list(GET f 1 name)
  list(GET f 2 lib)
  string(APPEND PLUGIN_DECLS "void uwbsim_register_${kind1}_${name}(PluginRegistry&);\n")
  string(APPEND PLUGIN_CALLS "    uwbsim_register_${kind1}_${name}(r);\n")
  target_link_libraries(uwbsim_core PUBLIC ${lib})
endforeach()
configure_file(src/core/plugins_generated.cpp.in ${CMAKE_BINARY_DIR}/generated/plugins_generated.cpp @ONLY)

option(UWBSIM_FUZZ "build the libFuzzer targets of fuzz/ (clang only; see scripts/fuzz.sh)" OFF)
if(UWBSIM_FUZZ)
  add_subdirectory(fuzz)
endif()

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
