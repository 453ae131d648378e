# Tests of the batch runner (src/batch), the sweep scripts (scripts/sweep*),
# the Slurm scripts (scripts/slurm) and the sweep figures (scripts/plots).
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(test_batch test_batch.cpp)
target_link_libraries(test_batch PRIVATE uwbsim_batch GTest::gtest GTest::gtest_main)
target_compile_definitions(test_batch PRIVATE UWBSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(test_batch TEST_PREFIX "batch." WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 30)

# The scripts use Debian's python3 (numpy, pandas, matplotlib from apt).
if(EXISTS /usr/bin/python3)
  set(UWBSIM_PYTHON /usr/bin/python3)
else()
  find_program(UWBSIM_PYTHON python3 REQUIRED)
endif()
set(batch_env "SWARMULATOR_BATCH=$<TARGET_FILE:swarmulator-batch>" "UWBSIM_REPO=${CMAKE_SOURCE_DIR}")

foreach(t gridlib sweep_cli plots)
  add_test(NAME batch.py.${t} COMMAND ${UWBSIM_PYTHON} -m unittest -v test_${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(batch.py.${t} PROPERTIES ENVIRONMENT "${batch_env}" TIMEOUT 300)
endforeach()
# The figures test draws ~16 matplotlib figures (about 60 s of CPU, nearly all in matplotlib's
# drawing): on a loaded machine it needs more than the default 300 s, which is not a failure.
set_tests_properties(batch.py.plots PROPERTIES TIMEOUT 900)
# Script logic: slow under the sanitizers and adds nothing there (test_batch runs the
# threaded runner under ASan/UBSan and TSan).
set_tests_properties(batch.py.plots batch.py.sweep_cli batch.py.gridlib PROPERTIES LABELS "no_sanitize")

# A real single-node Slurm cluster (root only: skipped otherwise).
add_test(NAME batch.slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(batch.slurm PROPERTIES ENVIRONMENT "${batch_env}" SKIP_RETURN_CODE 77 TIMEOUT 300
                     LABELS "slurm;no_sanitize")
