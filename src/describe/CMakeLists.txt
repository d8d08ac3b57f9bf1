vpr_add_library(vpr_describe
  SOURCES describer.cc pca_sample.cc
  DEPS vpr_util vpr_io vpr_segments vpr_aggregate)
