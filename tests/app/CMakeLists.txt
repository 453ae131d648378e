# tests/app/test_*.cpp are part of uwbsim_tests (tests/CMakeLists.txt); the build-flag
# checks are a script (they run make and cmake in the source tree).
add_test(NAME app.build_flags COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_build_flags.sh)
set_tests_properties(app.build_flags PROPERTIES ENVIRONMENT "UWBSIM_REPO=${CMAKE_SOURCE_DIR}" TIMEOUT 120 LABELS "no_sanitize")
# Adding a plug-in is adding a folder: a copy of the tree gets a new scheme folder and is built (slow:
# one -O0 build of the core, ~1-2 min on 2 cores).
add_test(NAME app.new_plugin COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_new_plugin.sh)
set_tests_properties(app.new_plugin PROPERTIES ENVIRONMENT "UWBSIM_REPO=${CMAKE_SOURCE_DIR}" TIMEOUT 900 LABELS "no_sanitize;slow")
# firmware/README.md's tdoa_d_m sign against a simulated flight log and the truth (issue 22).
add_test(NAME app.flight_log_doc COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_flight_log_doc.sh)
set_tests_properties(app.flight_log_doc PROPERTIES
  ENVIRONMENT "UWBSIM_REPO=${CMAKE_SOURCE_DIR};SWARMULATOR_BIN=$<TARGET_FILE:swarmulator>" TIMEOUT 120)
