vpr_add_library(vpr_segments
  SOURCES regions.cc adjacency.cc grid.cc grid_nearest.cc patches.cc local.cc iou_filter.cc object.cc region_source.cc query_crop.cc
  DEPS vpr_util vpr_io
  PRIVATE_DEPS Qhull::qhull_r)
