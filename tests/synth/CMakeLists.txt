vpr_add_test(test_synth
  SOURCES synth_units_test.cc synth_dataset_test.cc synth_variants_test.cc
  DEPS vpr_synth vpr_io vpr_datasets Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp)
