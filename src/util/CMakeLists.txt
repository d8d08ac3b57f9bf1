vpr_add_library(vpr_util
  SOURCES error.cc natsort.cc thread_pool.cc fs.cc progress.cc log.cc strings.cc blas.cc memory.cc
  DEPS fmt::fmt Threads::Threads vpr_blas)
