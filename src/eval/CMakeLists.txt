# vpr_eval: retrieval metrics (revisitop mAP / mP@k / R@K without junk; the lead adds recall.cc).
vpr_add_library(vpr_eval SOURCES revisitop.cc recall.cc DEPS vpr_util)
