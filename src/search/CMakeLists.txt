# vpr_search: exact flat L2 search (blocked sgemm + partial top-k), our IVF index (ivf-gemm) and the optional
# FLANN / faiss indexes.
set(_search_sources index.cc topk.cc flat_index.cc ivf_index.cc)
set(_search_deps vpr_util vpr_blas)
set(_search_defs "")

# FLANN: Debian ships a CMake config in /usr/lib/cmake/flann (its pkg-config file drags in the MPI build of
# HDF5). We use the C library (flann::flann), see flann_index.h.
find_package(flann CONFIG QUIET)
if(TARGET flann::flann)
  list(APPEND _search_sources flann_index.cc)
  list(APPEND _search_deps flann::flann)
  list(APPEND _search_defs VPRBENCH_HAVE_FLANN=1)
endif()
message(STATUS "vprbench: FLANN index ${flann_FOUND}")

if(VPRBENCH_HAVE_FAISS)
  list(APPEND _search_sources faiss_index.cc)
  list(APPEND _search_deps faiss vpr_aggregate)  # seeded k-means of the IVF centroids
  list(APPEND _search_defs VPRBENCH_HAVE_FAISS=1)
endif()

vpr_add_library(vpr_search SOURCES ${_search_sources} DEPS ${_search_deps})
target_compile_definitions(vpr_search PUBLIC ${_search_defs})
# The distance expression must round exactly like faiss's (no fused multiply-add), whatever -march is used.
set_source_files_properties(flat_index.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
