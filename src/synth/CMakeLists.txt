# vpr_synth: seeded synthetic datasets in the original SegVLAD cache layout (`vprbench synth`).
vpr_add_library(vpr_synth
  SOURCES rng.cc options.cc world.cc masks.cc kmeans.cc synth.cc variants.cc images.cc
  DEPS vpr_util vpr_io vpr_aggregate
  PRIVATE_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs)
target_include_directories(vpr_synth SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
