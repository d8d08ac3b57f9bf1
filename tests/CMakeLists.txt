include(GoogleTest)
add_library(vpr_test_main STATIC test_main.cc test_support.cc)
target_link_libraries(vpr_test_main PUBLIC GTest::gtest vpr_util nlohmann_json::nlohmann_json)
target_include_directories(vpr_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(vpr_test_main PUBLIC
  VPRBENCH_TEST_DATA_DIR="${VPRBENCH_TEST_DATA_DIR}" VPRBENCH_SHARED_DIR="${VPRBENCH_SHARED_DIR}")

# The SegVLAD reference fixture, shared by the parity tests of several folders.
add_library(vpr_test_fixture STATIC reference_fixture.cc)
target_link_libraries(vpr_test_fixture PUBLIC vpr_test_main vpr_io)

# The tiny synthetic world and run files on it, shared by the end-to-end tests of several folders.
add_library(vpr_test_world STATIC tiny_world.cc)
target_link_libraries(vpr_test_world PUBLIC vpr_test_main vpr_experiment PRIVATE vpr_synth)

# One test binary per concept folder, mirroring src/.
file(GLOB _test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_d ${_test_dirs})
  if(IS_DIRECTORY ${_d} AND EXISTS ${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
