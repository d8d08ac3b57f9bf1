vpr_add_test(test_experiment SOURCES config_test.cc pipeline_parity_test.cc layouts_e2e_test.cc robustness_test.cc artifacts_test.cc run_file_test.cc variants_e2e_test.cc experiment_dsl_test.cc runner_test.cc shard_test.cc vocab_command_test.cc seal_test.cc artefact_attack_test.cc crash_resume_test.cc DEPS vpr_experiment vpr_synth vpr_test_fixture vpr_test_layouts vpr_test_world)
# The paper experiments on their stand-in worlds (CI's regression gate, results/baselines/); the worlds are
# kept in the build tree and shared by the tests.
vpr_add_test(test_paper_experiments SOURCES experiments_test.cc DEPS vpr_experiment_report vpr_experiment)
target_compile_definitions(test_paper_experiments PRIVATE VPRBENCH_TEST_STANDIN_DIR="${CMAKE_BINARY_DIR}/stand-in-worlds")
# The concurrent-pieces test runs the program itself.
target_compile_definitions(test_experiment PRIVATE VPRBENCH_BIN="$<TARGET_FILE:vprbench>")
add_dependencies(test_experiment vprbench)
