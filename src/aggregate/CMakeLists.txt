vpr_add_library(vpr_aggregate SOURCES pca.cc vocabulary.cc vlad.cc pooling.cc soft_vlad.cc sap_mask.cc kmeans.cc vocab_build.cc aggregator.cc DEPS vpr_util vpr_io vpr_segments vpr_blas Eigen3::Eigen)
