# Tests of the channel fit (scripts/channel/fit_channel.py, conf/channel/util.xml, docs/channel/).
if(EXISTS /usr/bin/python3)
  set(UWBSIM_CHANNEL_PYTHON /usr/bin/python3)
else()
  find_program(UWBSIM_CHANNEL_PYTHON python3 REQUIRED)
endif()
add_test(NAME channel.py.fit COMMAND ${UWBSIM_CHANNEL_PYTHON} -m unittest -v test_channel_fit
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
# The refit takes about a minute and is script logic: not repeated under the sanitizers.
set_tests_properties(channel.py.fit PROPERTIES ENVIRONMENT "UWBSIM_REPO=${CMAKE_SOURCE_DIR}" TIMEOUT 600
                     LABELS "no_sanitize")
# Issue 20: the committed leave-one-placement-out table and predict.py (a few seconds).
add_test(NAME channel.py.persistent COMMAND ${UWBSIM_CHANNEL_PYTHON} -m unittest -v test_persistent_fit
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(channel.py.persistent PROPERTIES ENVIRONMENT "UWBSIM_REPO=${CMAKE_SOURCE_DIR}" TIMEOUT 300
                     LABELS "no_sanitize")
