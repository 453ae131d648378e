# Host build of the firmware's portable code. Included by the root CMake with
# add_subdirectory(firmware); the Crazyflie build uses Makefile/Kbuild instead.
# The root project may have declared only CXX; the shared code is C11.
enable_language(C)

# Shared by the simulator and the firmware: scheme math and the peer message.
add_library(uwb_schemes STATIC
  src/schemes/uwb_scheme.c
  src/schemes/uwb_peer_msg.c
  src/schemes/uwb_pairwise.c
  src/security/uwb_auth.c
  src/ranging/uwb_swarm_ranging.c
)
target_include_directories(uwb_schemes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(uwb_schemes PROPERTIES
  C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
  POSITION_INDEPENDENT_CODE ON)
find_library(UWB_LIBM m)
if(UWB_LIBM)
  target_link_libraries(uwb_schemes PUBLIC ${UWB_LIBM})
endif()

# tests/firmware sits next to firmware/ in the repository, wherever the
# top-level CMake project is.
set(UWB_FIRMWARE_TESTS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../tests/firmware"
    CACHE PATH "Host tests of the firmware")
if(BUILD_TESTING AND EXISTS "${UWB_FIRMWARE_TESTS_DIR}/CMakeLists.txt")
  add_subdirectory("${UWB_FIRMWARE_TESTS_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/tests")
endif()
