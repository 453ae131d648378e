# Tests of the reality-gap statistics (scripts/realflight/reality_gap.py); the C++ tests of src/realflight
# are in the main test binary (tests/CMakeLists.txt).
if(EXISTS /usr/bin/python3)
  set(UWBSIM_GAP_PYTHON /usr/bin/python3)
else()
  find_program(UWBSIM_GAP_PYTHON python3 REQUIRED)
endif()
add_test(NAME realflight.py.reality_gap COMMAND ${UWBSIM_GAP_PYTHON} -m unittest -v test_reality_gap
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
# Script logic: nothing for the sanitizers to see.
set_tests_properties(realflight.py.reality_gap PROPERTIES ENVIRONMENT "UWBSIM_REPO=${CMAKE_SOURCE_DIR}" TIMEOUT 120
                     LABELS "no_sanitize")
