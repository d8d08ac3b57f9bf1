vpr_add_test(test_util SOURCES natsort_test.cc thread_pool_test.cc prefetch_test.cc progress_test.cc fs_test.cc
  memory_test.cc
  DEPS vpr_util)
