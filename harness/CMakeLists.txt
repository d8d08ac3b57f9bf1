# The vprbench program. Each subcommand's file may need more libraries; list them once here.
add_executable(vprbench main.cc cmd_inspect.cc cmd_synth.cc cmd_run.cc cmd_datasets.cc cmd_report.cc cmd_vocab.cc
  cmd_plan.cc cmd_check.cc cmd_submit.cc cmd_show.cc)
target_link_libraries(vprbench PRIVATE vpr_util vpr_io vpr_experiment vpr_synth CLI11::CLI11 vpr_report
  vpr_experiment_report vpr_datasets vpr_aggregate vpr_slurm vpr_viz)
target_compile_definitions(vprbench PRIVATE VPRBENCH_VERSION="${PROJECT_VERSION}")
