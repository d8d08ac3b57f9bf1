vpr_add_test(test_report SOURCES table_test.cc results_test.cc plot_test.cc paper_test.cc DEPS vpr_report)
# The paper reference files live in results/paper of the checkout.
target_compile_definitions(test_report PRIVATE VPRBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
