vpr_add_library(vpr_rank SOURCES rank.cc DEPS vpr_util)
