vpr_add_test(test_io
  SOURCES pickle_test.cc npy_test.cc torch_test.cc sklearn_pca_test.cc conformance_test.cc inspect_test.cc
          hdf5_check_test.cc caches_test.cc
  DEPS vpr_io nlohmann_json::nlohmann_json)
vpr_add_test(test_io_variants SOURCES global_descriptors_test.cc image_size_test.cc DEPS vpr_io vpr_test_main)
