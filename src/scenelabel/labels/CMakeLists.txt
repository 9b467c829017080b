scenelabel_library(labels
  SOURCES frame_labeler.cc
  DEPS scenelabel_render scenelabel_io opencv_core
  PRIVATE_DEPS TBB::tbb)
scenelabel_test(labels_test SOURCES labels_test.cc DEPS scenelabel_labels)
