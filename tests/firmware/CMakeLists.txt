# GoogleTest host tests of firmware/ (added from firmware/CMakeLists.txt).
find_package(GTest REQUIRED)
include(GoogleTest)

function(uwb_fw_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  set_target_properties(${name} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  gtest_discover_tests(${name} TEST_PREFIX "firmware." DISCOVERY_TIMEOUT 30)
endfunction()

uwb_fw_test(test_uwb_scheme uwb_schemes)
uwb_fw_test(test_uwb_peer_msg uwb_schemes)
