vpr_add_library(vpr_segments
  SOURCES regions.cc adjacency.cc grid.cc region_source.cc
  DEPS vpr_util vpr_io
  PRIVATE_DEPS Qhull::qhull_r)
