vpr_add_library(vpr_experiment
  SOURCES config.cc artifacts.cc iou_tables.cc pipeline.cc run_file.cc experiment.cc runner.cc stand_in.cc locks.cc shard.cc seal.cc
  DEPS vpr_util vpr_io vpr_segments vpr_aggregate vpr_describe vpr_search vpr_rank vpr_eval vpr_datasets vpr_synth yaml-cpp nlohmann_json::nlohmann_json)
target_compile_definitions(vpr_experiment PRIVATE VPRBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VPRBENCH_VERSION="${PROJECT_VERSION}")
