vpr_add_test(test_search SOURCES search_test.cc parity_test.cc approx_test.cc ivf_test.cc DEPS vpr_search vpr_io)
# The naive reference distance in search_test.cc must round like the library's (no fused multiply-add).
set_source_files_properties(search_test.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
