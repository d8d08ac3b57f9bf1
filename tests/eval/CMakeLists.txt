vpr_add_test(test_revisitop SOURCES revisitop_test.cc DEPS vpr_eval vpr_io nlohmann_json::nlohmann_json)
vpr_add_test(test_recall SOURCES recall_test.cc DEPS vpr_eval)
