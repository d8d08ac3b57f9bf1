vpr_add_test(test_viz SOURCES draw_test.cc show_test.cc html_chromium_test.cc viz_world.cc
  DEPS vpr_viz vpr_synth vpr_experiment vpr_experiment_report vpr_report)
