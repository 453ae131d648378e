# estimator=crazyflie (issue 21): the host-built upstream filter against a standalone C run of the
# same upstream sources, the lifting, the pairwise hand-off against Luft's update.
if(NOT TARGET crazyflie_kalman)
  return()
endif()
# The standalone run: upstream's sources compiled again into their own objects (-O0), driven by a
# plain C loop written from estimator_kalman.c, reading a tape of sensor pushes and measurements.
get_property(cf_standalone_srcs GLOBAL PROPERTY UWBSIM_CF_SOURCES)
set_source_files_properties(${cf_standalone_srcs} PROPERTIES GENERATED TRUE)
add_executable(cf_standalone_run standalone_run.c ${cf_standalone_srcs})
add_dependencies(cf_standalone_run crazyflie_upstream_tree)
get_target_property(cf_standalone_inc crazyflie_kalman INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(cf_standalone_run PRIVATE ${cf_standalone_inc})
target_compile_definitions(cf_standalone_run PRIVATE UNIT_TEST_MODE)
target_compile_options(cf_standalone_run PRIVATE -O0 -w)
set_target_properties(cf_standalone_run PROPERTIES C_STANDARD 11 C_EXTENSIONS ON)
target_link_libraries(cf_standalone_run PRIVATE m)

add_executable(test_crazyflie_estimator test_cf_filter.cpp test_lift.cpp test_handoff.cpp test_cf_engines.cpp test_cf_ci.cpp)
target_include_directories(test_crazyflie_estimator PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(test_crazyflie_estimator PRIVATE uwbsim_crazyflie uwbsim_core GTest::gtest_main)
target_compile_definitions(test_crazyflie_estimator PRIVATE CF_STANDALONE_RUN="$<TARGET_FILE:cf_standalone_run>"
  UWBSIM_BINARY="$<TARGET_FILE:swarmulator>" UWBSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_crazyflie_estimator cf_standalone_run swarmulator)
# Tests run from the repository root, where conf/ is.
gtest_discover_tests(test_crazyflie_estimator TEST_PREFIX "estimators.crazyflie." WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  DISCOVERY_TIMEOUT 60)
