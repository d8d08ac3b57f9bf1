# A real single-node Slurm (local_slurm.sh) started by the tests themselves: array jobs and `vprbench submit`.
vpr_add_test(test_slurm SOURCES slurm_test.cc DEPS vpr_util nlohmann_json::nlohmann_json)
target_compile_definitions(test_slurm PRIVATE
  VPRBENCH_LOCAL_SLURM="${CMAKE_CURRENT_SOURCE_DIR}/local_slurm.sh" VPRBENCH_BIN="$<TARGET_FILE:vprbench>"
  VPRBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_slurm vprbench)
