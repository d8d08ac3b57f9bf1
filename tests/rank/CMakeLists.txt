vpr_add_test(test_rank SOURCES rank_test.cc rank_parity_test.cc DEPS vpr_rank vpr_eval vpr_test_fixture)
