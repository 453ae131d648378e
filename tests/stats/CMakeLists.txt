# Tests of the statistics every results table uses (scripts/stats/).
if(EXISTS /usr/bin/python3)
  set(UWBSIM_STATS_PYTHON /usr/bin/python3)
else()
  find_program(UWBSIM_STATS_PYTHON python3 REQUIRED)
endif()
add_test(NAME stats.py.intervals COMMAND ${UWBSIM_STATS_PYTHON} -m unittest -v test_intervals
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
# Script logic: nothing for the sanitizers to see.
set_tests_properties(stats.py.intervals PROPERTIES ENVIRONMENT "UWBSIM_REPO=${CMAKE_SOURCE_DIR}" TIMEOUT 300
                     LABELS "no_sanitize")
