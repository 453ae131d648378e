# estimator=crazyflie (issue 21, SPEC 4.1): upstream crazyflie-firmware's Kalman filter built for
# the host from the fixture that `make firmware-image` links (../shared/fixtures), with the image's
# patches (firmware/patches) applied, extracted at build time into the build folder. Nothing of
# upstream is in this tree: two stand-ins (host/autoconf.h, host/assert_fail.c) suffice.
set(UWBSIM_CF_FIXTURE "${CMAKE_SOURCE_DIR}/../shared/fixtures/crazyflie-firmware-2a18fc29-min.tar.gz"
    CACHE FILEPATH "crazyflie-firmware fixture for the host build of upstream's Kalman filter")

set(cf_out ${CMAKE_BINARY_DIR}/crazyflie-upstream)
set(cf ${cf_out}/cf)
set(cf_stamp ${CMAKE_BINARY_DIR}/crazyflie-upstream.stamp)
# The filter, the measurement models the drone uses here (TDoA, distance, flow, ToF), the TDoA
# outlier filter, the IMU sub-sampler and the state supervisor, and the CMSIS-DSP routines they call.
set(cf_rel
  src/modules/src/kalman_core/kalman_core.c
  src/modules/src/kalman_core/mm_tdoa.c
  src/modules/src/kalman_core/mm_distance.c
  src/modules/src/kalman_core/mm_flow.c
  src/modules/src/kalman_core/mm_tof.c
  src/modules/src/outlierfilter/outlierFilterTdoa.c
  src/modules/src/axis3fSubSampler.c
  src/modules/src/kalman_supervisor.c
  vendor/CMSIS/CMSIS/DSP/Source/MatrixFunctions/arm_mat_mult_f32.c
  vendor/CMSIS/CMSIS/DSP/Source/MatrixFunctions/arm_mat_trans_f32.c
  vendor/CMSIS/CMSIS/DSP/Source/MatrixFunctions/arm_mat_scale_f32.c
  vendor/CMSIS/CMSIS/DSP/Source/FastMathFunctions/arm_sin_f32.c
  vendor/CMSIS/CMSIS/DSP/Source/FastMathFunctions/arm_cos_f32.c
  vendor/CMSIS/CMSIS/DSP/Source/CommonTables/arm_common_tables.c)
list(TRANSFORM cf_rel PREPEND ${cf}/ OUTPUT_VARIABLE cf_srcs)
file(GLOB cf_patches CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/firmware/patches/*.patch)
list(SORT cf_patches)

if(EXISTS ${UWBSIM_CF_FIXTURE})
  add_custom_command(OUTPUT ${cf_stamp} ${cf_srcs}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/host/prepare_upstream.sh ${UWBSIM_CF_FIXTURE} ${cf_out} ${cf_stamp} ${cf_patches}
    DEPENDS ${UWBSIM_CF_FIXTURE} ${cf_patches} ${CMAKE_CURRENT_SOURCE_DIR}/host/prepare_upstream.sh
    COMMENT "crazyflie-upstream: extracting the fixture and applying firmware/patches"
    VERBATIM)
  add_custom_target(crazyflie_upstream_tree DEPENDS ${cf_stamp})

  add_library(crazyflie_kalman STATIC ${cf_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/host/assert_fail.c)
  set_property(GLOBAL PROPERTY UWBSIM_CF_SOURCES ${cf_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/host/assert_fail.c)
  add_dependencies(crazyflie_kalman crazyflie_upstream_tree)
  set(cf_includes
    ${CMAKE_CURRENT_SOURCE_DIR}/host
    ${cf}/src/modules/interface ${cf}/src/modules/interface/kalman_core ${cf}/src/modules/interface/outlierfilter
    ${cf}/src/modules/interface/estimator ${cf}/src/modules/interface/lighthouse ${cf}/src/utils/interface
    ${cf}/src/utils/interface/lighthouse ${cf}/src/config ${cf}/src/platform/interface ${cf}/src/hal/interface
    ${cf}/src/drivers/interface ${cf}/vendor/CMSIS/CMSIS/DSP/Include ${cf}/vendor/CMSIS/CMSIS/Core/Include)
  # Upstream's own host-test mode (param/log tables without the firmware's linker sections).
  target_compile_definitions(crazyflie_kalman PUBLIC UNIT_TEST_MODE)
  target_include_directories(crazyflie_kalman SYSTEM PUBLIC ${cf_includes})
  # Upstream's code as it is: its warnings are not ours to fix (ours stay -Werror).
  target_compile_options(crazyflie_kalman PRIVATE -w -O3)
  set_target_properties(crazyflie_kalman PROPERTIES C_STANDARD 11 C_EXTENSIONS ON POSITION_INDEPENDENT_CODE ON)
  find_library(CF_LIBM m)
  if(CF_LIBM)
    target_link_libraries(crazyflie_kalman PUBLIC ${CF_LIBM})
  endif()

  # The firmware's scheme step and hand-off (firmware/src/twr/uwb_range_step.c) and the drone's side
  # of the pairwise scheme (uwb_pw_link.c: factors, clock, prior, hand-off into the estimator's queue),
  # the files the image builds, against upstream's real headers; the scheme maths is the host's
  # uwb_schemes (double). The drone's largest pairwise swarm (UWB_PW_MAX_AGENTS <= 16) sizes the link.
  add_library(crazyflie_fw_step STATIC ${CMAKE_SOURCE_DIR}/firmware/src/twr/uwb_range_step.c
    ${CMAKE_SOURCE_DIR}/firmware/src/twr/uwb_pw_link.c)
  target_compile_definitions(crazyflie_fw_step PUBLIC UWB_PW_MAX_AGENTS=16u)
  add_dependencies(crazyflie_fw_step crazyflie_upstream_tree)
  target_link_libraries(crazyflie_fw_step PUBLIC crazyflie_kalman uwb_schemes)
  set_target_properties(crazyflie_fw_step PROPERTIES C_STANDARD 11 C_EXTENSIONS ON POSITION_INDEPENDENT_CODE ON)

  # Our side: one agent's filter with the estimator task's loop (cf_core.c: upstream's headers are C
  # only), the lifting, the estimator behind the seam and its registration (crazyflie.cpp), and a
  # recorded real flight's replay (recorded.cpp, for --real-flight).
  add_library(uwbsim_crazyflie STATIC cf_core.c cf_filter.cpp lift.cpp crazyflie_estimator.cpp crazyflie.cpp recorded.cpp)
  target_compile_definitions(uwbsim_crazyflie PUBLIC UWBSIM_HAVE_CRAZYFLIE)
  target_include_directories(uwbsim_crazyflie PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  # uwbsim_core links this part (the registry calls uwbsim_register_estimator_crazyflie) and this part
  # uses the core's sensors and scenario: a cycle of static libraries, which CMake links as one.
  target_link_libraries(uwbsim_crazyflie PUBLIC crazyflie_fw_step crazyflie_kalman uwbsim_core Threads::Threads)
  set_target_properties(uwbsim_crazyflie PROPERTIES C_STANDARD 11 C_EXTENSIONS ON)
else()
  # Without the fixture the plug-in (and the recorded flight's replay) is still there and refuses to run,
  # naming the fixture.
  message(WARNING "estimator=crazyflie is not built: no fixture at ${UWBSIM_CF_FIXTURE} (set UWBSIM_CF_FIXTURE)")
  add_library(uwbsim_crazyflie STATIC crazyflie.cpp recorded.cpp)
  target_link_libraries(uwbsim_crazyflie PUBLIC uwbsim_core)
endif()
target_include_directories(uwbsim_crazyflie PRIVATE ${CMAKE_SOURCE_DIR}/src)
# The seam's registration of a part (root CMakeLists.txt, "Plug-ins").
set_property(GLOBAL APPEND PROPERTY UWBSIM_PART_PLUGINS "estimator|crazyflie|uwbsim_crazyflie")
