# All dependencies come from Debian 12 packages (see `make deps`); nothing is vendored or downloaded.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(yaml-cpp REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Qhull CONFIG REQUIRED)          # scipy.spatial.Delaunay is Qhull: same library, same options
find_package(ZLIB REQUIRED)                  # deflated members of zip archives (torch.save, .npz)
set(BLA_VENDOR OpenBLAS)
find_package(BLAS REQUIRED)
find_path(CBLAS_INCLUDE_DIR cblas.h PATHS /usr/include/x86_64-linux-gnu/openblas-pthread /usr/include/x86_64-linux-gnu /usr/include/openblas REQUIRED)
# Pictures (src/viz, synthetic images): imgproc for drawing, imgcodecs for JPEG/PNG (libopencv-dev 4.6).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)   # no CMake config in Debian; the imported target carries hdf5/serial

add_library(vpr_blas INTERFACE)
target_link_libraries(vpr_blas INTERFACE ${BLAS_LIBRARIES})
target_include_directories(vpr_blas INTERFACE ${CBLAS_INCLUDE_DIR})

set(VPRBENCH_HAVE_FAISS OFF)
if(VPRBENCH_WITH_FAISS)
  # Debian's faiss-targets.cmake names OpenMP::OpenMP_CXX without finding it.
  find_package(OpenMP)
  if(OpenMP_CXX_FOUND)
    find_package(faiss CONFIG QUIET)
    if(faiss_FOUND)
      set(VPRBENCH_HAVE_FAISS ON)
    endif()
  endif()
endif()
message(STATUS "vprbench: faiss ${VPRBENCH_HAVE_FAISS}")

find_package(GTest)
