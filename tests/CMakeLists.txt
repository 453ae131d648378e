# Tests mirror the source tree: tests/<folder>/test_<module>.cpp.
find_package(GTest REQUIRED)
include(GoogleTest)

# Each test folder with a CMakeLists.txt is its own part (batch/, viz/, telemetry/ ...).
file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${test_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt AND NOT d MATCHES "/firmware$")
    add_subdirectory(${d})
  endif()
endforeach()
