vpr_add_library(vpr_report
  SOURCES table.cc paper.cc results.cc plot.cc
  DEPS vpr_util nlohmann_json::nlohmann_json yaml-cpp)
# Experiment reports (paper layout, plots) and the regression gate: they read experiments, so they sit above
# vpr_experiment in their own library.
vpr_add_library(vpr_experiment_report
  SOURCES experiment_report.cc gate.cc
  DEPS vpr_report vpr_experiment nlohmann_json::nlohmann_json)
