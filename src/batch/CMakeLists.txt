# swarmulator-batch: runs a job table (one row per run) on J worker threads,
# one serial-engine run per worker, appending a results row per finished run.
add_library(uwbsim_batch STATIC csv.cpp batch.cpp)
target_include_directories(uwbsim_batch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uwbsim_batch PUBLIC uwbsim_core)

add_executable(swarmulator-batch batch_main.cpp)
target_link_libraries(swarmulator-batch PRIVATE uwbsim_batch)
# Beside ./swarmulator, where scripts/sweep.sh looks for it.
set_target_properties(swarmulator-batch PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
