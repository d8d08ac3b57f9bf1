vpr_add_library(vpr_report
  SOURCES table.cc paper.cc results.cc plot.cc
  DEPS vpr_util nlohmann_json::nlohmann_json yaml-cpp)
