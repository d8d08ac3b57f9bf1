# vpr_add_library(NAME SOURCES ... DEPS ...): one small static library per concept folder.
function(vpr_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# vpr_add_test(NAME SOURCES ... DEPS ...): a GoogleTest binary registered with ctest.
function(vpr_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} vpr_test_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "VPRBENCH_TEST_DATA=${VPRBENCH_TEST_DATA_DIR};VPRBENCH_SHARED=${VPRBENCH_SHARED_DIR}")
endfunction()
