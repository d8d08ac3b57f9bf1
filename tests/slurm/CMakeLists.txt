# A real single-node Slurm (local_slurm.sh) started by the tests themselves.
vpr_add_test(test_slurm SOURCES slurm_test.cc DEPS vpr_util)
target_compile_definitions(test_slurm PRIVATE VPRBENCH_LOCAL_SLURM="${CMAKE_CURRENT_SOURCE_DIR}/local_slurm.sh")
