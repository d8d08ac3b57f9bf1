vpr_add_test(test_viz SOURCES draw_test.cc show_test.cc html_chromium_test.cc commands_test.cc viz_world.cc
  DEPS vpr_viz vpr_synth vpr_experiment vpr_test_world vpr_experiment_report vpr_report)
# The command-line test runs the program itself.
target_compile_definitions(test_viz PRIVATE VPRBENCH_BIN="$<TARGET_FILE:vprbench>")
add_dependencies(test_viz vprbench)
