scenelabel_library(labels
  SOURCES frame_labeler.cc label_files.cc
  DEPS scenelabel_render scenelabel_io opencv_core
  PRIVATE_DEPS TBB::tbb)
scenelabel_test(labels_test SOURCES labels_test.cc DEPS scenelabel_labels opencv_imgcodecs)
