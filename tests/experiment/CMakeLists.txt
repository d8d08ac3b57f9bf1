vpr_add_test(test_experiment SOURCES config_test.cc pipeline_parity_test.cc layouts_e2e_test.cc robustness_test.cc artifacts_test.cc run_file_test.cc shard_test.cc DEPS vpr_experiment vpr_synth vpr_test_fixture vpr_test_layouts)
# The concurrent-pieces test runs the program itself.
target_compile_definitions(test_experiment PRIVATE VPRBENCH_BIN="$<TARGET_FILE:vprbench>")
add_dependencies(test_experiment vprbench)
