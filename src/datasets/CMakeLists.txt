# vpr_datasets: dataset descriptors (datasets/*.yaml) and their ground-truth adapters (SPEC section 3).
vpr_add_library(vpr_datasets
  SOURCES dataset.cc image_lists.cc ground_truth_rules.cc csv.cc matfile.cc matfile_check.cc py_values.cc positives.cc camera.cc
          ooi.cc check.cc adapters_generic.cc adapter_baidu.cc adapter_pitts.cc adapter_msls.cc adapter_places.cc
          adapter_revisitop.cc adapter_ooi.cc
  DEPS vpr_util vpr_io vpr_eval yaml-cpp nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::MATIO)
# Descriptors are looked up by name in the source tree's datasets/ folder unless told otherwise.
target_compile_definitions(vpr_datasets PRIVATE VPRBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
