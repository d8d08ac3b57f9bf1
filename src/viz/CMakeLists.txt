# vpr_viz: qualitative pictures (`vprbench show`), the HTML report page and the image-file check, on OpenCV
# (imgproc for drawing, imgcodecs for reading and writing images). It reads runs through vpr_experiment and
# tables through the report libraries.
vpr_add_library(vpr_viz
  SOURCES draw.cc retrieval.cc show.cc segments_picture.cc html.cc image_check.cc
  DEPS vpr_experiment vpr_experiment_report vpr_report vpr_datasets vpr_segments opencv_core opencv_imgproc
       opencv_imgcodecs nlohmann_json::nlohmann_json)
target_include_directories(vpr_viz SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
