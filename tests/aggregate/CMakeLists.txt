vpr_add_test(test_pca SOURCES pca_test.cc DEPS vpr_aggregate)
vpr_add_test(test_vlad SOURCES vlad_test.cc vlad_parity_test.cc vlad_pca_test.cc DEPS vpr_aggregate vpr_test_fixture)
vpr_add_test(test_aggregate_variants SOURCES pooling_test.cc pooling_parity_test.cc vocab_build_test.cc
  DEPS vpr_aggregate vpr_search vpr_rank vpr_eval vpr_test_fixture)
