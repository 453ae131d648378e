# GoogleTest host tests of firmware/ (added from firmware/CMakeLists.txt).
# The firmware sources are built here exactly as on the Crazyflie (float
# schemes, upstream header names), with fakes/include standing in for the
# crazyflie-firmware, FreeRTOS and libdw1000 headers.
find_package(GTest REQUIRED)
include(GoogleTest)

set(UWB_FW_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../../firmware)
set(UWB_FAKES_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fakes)

# Shared scheme code in the firmware's single-precision flavour.
add_library(uwb_schemes_f32 STATIC
  ${UWB_FW_DIR}/src/schemes/uwb_scheme.c
  ${UWB_FW_DIR}/src/schemes/uwb_peer_msg.c
  ${UWB_FW_DIR}/src/schemes/uwb_pairwise.c
  ${UWB_FW_DIR}/src/security/uwb_auth.c
  ${UWB_FW_DIR}/src/ranging/uwb_swarm_ranging.c)
target_include_directories(uwb_schemes_f32 PUBLIC ${UWB_FW_DIR}/include)
target_compile_definitions(uwb_schemes_f32 PUBLIC UWB_REAL_IS_FLOAT)
set_target_properties(uwb_schemes_f32 PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(UWB_LIBM)
  target_link_libraries(uwb_schemes_f32 PUBLIC ${UWB_LIBM})
endif()

# Platform fakes with upstream's names and signatures.
add_library(uwb_fw_fakes STATIC
  ${UWB_FAKES_DIR}/fake_air.cpp
  ${UWB_FAKES_DIR}/fake_platform.cpp
  ${UWB_FAKES_DIR}/fake_kalman.c)
target_include_directories(uwb_fw_fakes PUBLIC ${UWB_FAKES_DIR}/include ${UWB_FAKES_DIR})
set_target_properties(uwb_fw_fakes PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)

# Firmware protocol code, compiled against the fakes' headers.
add_library(uwb_fw_twr STATIC
  ${UWB_FW_DIR}/src/twr/uwb_dstwr.c
  ${UWB_FW_DIR}/src/twr/uwb_twr_frames.c
  ${UWB_FW_DIR}/src/twr/uwb_schedule.c
  ${UWB_FW_DIR}/src/twr/uwb_range_step.c
  ${UWB_FW_DIR}/src/twr/uwb_pw_link.c
  ${UWB_FW_DIR}/src/twr/uwb_peer_twr.c)
target_include_directories(uwb_fw_twr PUBLIC ${UWB_FW_DIR}/include ${UWB_FAKES_DIR}/include)
target_link_libraries(uwb_fw_twr PUBLIC uwb_schemes_f32)
set_target_properties(uwb_fw_twr PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)

# uwb_fw_test(name [MAIN file.cpp] [SOURCES ...] [LIBS ...] [DEFS ...]): MAIN
# defaults to name.cpp; a variant build (other DEFS) reuses another's MAIN.
function(uwb_fw_test name)
  cmake_parse_arguments(T "" "MAIN" "SOURCES;LIBS;DEFS" ${ARGN})
  if(NOT T_MAIN)
    set(T_MAIN ${name}.cpp)
  endif()
  add_executable(${name} ${T_MAIN} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${T_DEFS})
  set_target_properties(${name} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON C_STANDARD 11)
  gtest_discover_tests(${name} TEST_PREFIX "firmware." DISCOVERY_TIMEOUT 30)
endfunction()

set(UWB_DECK_B_SRC ${UWB_FW_DIR}/src/deck/uwb_deck_b.c)

uwb_fw_test(test_uwb_scheme LIBS uwb_schemes)
uwb_fw_test(test_uwb_peer_msg LIBS uwb_schemes)
uwb_fw_test(test_uwb_auth LIBS uwb_schemes)
uwb_fw_test(test_uwb_swarm_ranging MAIN ranging/test_uwb_swarm_ranging.cpp LIBS uwb_schemes)
uwb_fw_test(test_uwb_scheme_f32 LIBS uwb_schemes_f32)
uwb_fw_test(test_uwb_pairwise LIBS uwb_schemes Eigen3::Eigen)
uwb_fw_test(test_uwb_pairwise_f32 LIBS uwb_schemes_f32 Eigen3::Eigen)
uwb_fw_test(test_uwb_dstwr LIBS uwb_fw_twr)
uwb_fw_test(test_uwb_twr_frames LIBS uwb_fw_twr)
uwb_fw_test(test_uwb_schedule LIBS uwb_fw_twr)
uwb_fw_test(test_uwb_range_step LIBS uwb_fw_twr)
uwb_fw_test(test_uwb_pw_link LIBS uwb_fw_twr)
# The same scheme step on the double-precision scheme code (the simulator's flavour).
add_library(uwb_fw_range_step_f64 STATIC ${UWB_FW_DIR}/src/twr/uwb_range_step.c)
target_include_directories(uwb_fw_range_step_f64 PUBLIC ${UWB_FW_DIR}/include ${UWB_FAKES_DIR}/include)
target_link_libraries(uwb_fw_range_step_f64 PUBLIC uwb_schemes)
set_target_properties(uwb_fw_range_step_f64 PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
add_executable(test_uwb_range_step_f64 test_uwb_range_step.cpp)
target_link_libraries(test_uwb_range_step_f64 PRIVATE uwb_fw_range_step_f64 GTest::gtest GTest::gtest_main)
set_target_properties(test_uwb_range_step_f64 PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
gtest_discover_tests(test_uwb_range_step_f64 TEST_PREFIX "firmware.f64." DISCOVERY_TIMEOUT 30)
uwb_fw_test(test_uwb_peer_twr LIBS uwb_fw_twr uwb_fw_fakes)
uwb_fw_test(test_uwb_swarm_pairwise LIBS uwb_fw_twr uwb_fw_fakes)
uwb_fw_test(test_uwb_peer_twr_attacks LIBS uwb_fw_twr uwb_fw_fakes)
set(UWB_DECK_B_DEFS UWB_DECK_B_HOST_TEST UWB_DECK_B_SOURCE="${UWB_DECK_B_SRC}")
# Default build: the thesis pinout (CS IO4, IRQ IO2/EXTI5), SPI at 21 MHz.
uwb_fw_test(test_uwb_deck_b SOURCES ${UWB_DECK_B_SRC} ${UWB_FAKES_DIR}/fake_kalman_patched.c
            LIBS uwb_fw_twr uwb_fw_fakes DEFS ${UWB_DECK_B_DEFS})
# The other build options: CS IO2 / IRQ IO4 (EXTI12) and upstream's 12 MHz Kconfig choice.
uwb_fw_test(test_uwb_deck_b_io2cs MAIN test_uwb_deck_b.cpp
            SOURCES ${UWB_DECK_B_SRC} ${UWB_FAKES_DIR}/fake_kalman_patched.c LIBS uwb_fw_twr uwb_fw_fakes
            DEFS ${UWB_DECK_B_DEFS} UWB_DECK_B_PINOUT=2 CONFIG_DECK_LOCO_SPI_SPEED_12MHZ=1)
uwb_fw_test(test_uwb_deck_b_unpatched SOURCES ${UWB_DECK_B_SRC} LIBS uwb_fw_twr uwb_fw_fakes DEFS FAKE_ESTIMATOR_UNPATCHED)
# Issue 23: 16 firmware instances on broadcast (the deck-B driver and 15 engines).
uwb_fw_test(test_uwb_swarm_broadcast SOURCES ${UWB_DECK_B_SRC} ${UWB_FAKES_DIR}/fake_kalman_patched.c
            LIBS uwb_fw_twr uwb_fw_fakes DEFS ${UWB_DECK_B_DEFS})
uwb_fw_test(test_uwb_deck_b_pins SOURCES ${UWB_DECK_B_SRC} LIBS uwb_fw_twr uwb_fw_fakes
            DEFS UWB_DECK_B_NO_RESET_PIN)
