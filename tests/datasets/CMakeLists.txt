# Synthetic layouts of every dataset (reusable: link vpr_test_layouts, include "layouts.h").
add_library(vpr_test_layouts STATIC layouts.cc)
target_link_libraries(vpr_test_layouts PUBLIC vpr_datasets vpr_io)
target_include_directories(vpr_test_layouts PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)

vpr_add_test(test_datasets
  SOURCES rules_test.cc formats_test.cc dataset_test.cc adapters_test.cc check_test.cc reference_data_test.cc
          matfile_check_test.cc
  DEPS vpr_datasets vpr_test_layouts nlohmann_json::nlohmann_json PkgConfig::MATIO)
