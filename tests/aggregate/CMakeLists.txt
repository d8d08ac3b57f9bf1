vpr_add_test(test_pca SOURCES pca_test.cc DEPS vpr_aggregate)
vpr_add_test(test_vlad SOURCES vlad_test.cc vlad_parity_test.cc DEPS vpr_aggregate vpr_test_fixture)
