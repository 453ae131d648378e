# Tests mirror the source tree: tests/<folder>/test_<module>.cpp tests src/<folder>/.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB core_tests CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/agents/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/controllers/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/core/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/engine/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/estimator/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/radio/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/radio/channel/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/radio/airtime/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/errors/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/metrics/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sensors/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/trajectory/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/app/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/beacons/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference/smoother/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/replay/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/realflight/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/adversary/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/estimators/test_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/estimators/uwbsim/test_*.cpp)
add_executable(uwbsim_tests ${core_tests})
target_include_directories(uwbsim_tests PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uwbsim_tests PRIVATE uwbsim_app uwbsim_core GTest::gtest_main)
target_compile_definitions(uwbsim_tests PRIVATE
  UWBSIM_BINARY="$<TARGET_FILE:swarmulator>" UWBSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(uwbsim_tests swarmulator)
# Tests run from the repository root, where conf/ and trajectories/ are.
gtest_discover_tests(uwbsim_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60)

# A script's unittest module, run by Debian's python3 (numpy, scipy, pandas, matplotlib from apt) in the
# folder that calls this, with UWBSIM_REPO set. Script logic: nothing for the sanitizers to see.
if(EXISTS /usr/bin/python3)
  set(UWBSIM_TEST_PYTHON /usr/bin/python3)
else()
  find_program(UWBSIM_TEST_PYTHON python3 REQUIRED)
endif()
function(uwbsim_python_test name module timeout_s)
  add_test(NAME ${name} COMMAND ${UWBSIM_TEST_PYTHON} -m unittest -v ${module} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "UWBSIM_REPO=${CMAKE_SOURCE_DIR}" TIMEOUT ${timeout_s}
                       LABELS "no_sanitize")
endfunction()

# Each other test folder with a CMakeLists.txt is its own part (batch/, viz/, telemetry/ ...).
file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${test_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt AND NOT d MATCHES "/firmware$")
    add_subdirectory(${d})
  endif()
endforeach()
