vpr_add_library(vpr_slurm SOURCES submit.cc DEPS vpr_util vpr_experiment)
