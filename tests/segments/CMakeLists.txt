vpr_add_test(test_segments SOURCES adjacency_test.cc grid_test.cc segments_parity_test.cc DEPS vpr_segments vpr_test_fixture)
