vpr_add_library(vpr_io
  SOURCES hdf5.cc hdf5_check.cc caches.cc pickle_unpickler.cc pickle_ndarray.cc pickle_value.cc pickle_writer.cc npy.cc torch_pt.cc sklearn_pca.cc zip.cc inspect.cc global_descriptors.cc image_size.cc
  DEPS vpr_util HDF5::HDF5 ZLIB::ZLIB)
