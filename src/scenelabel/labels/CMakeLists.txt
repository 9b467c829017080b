scenelabel_library(labels
  SOURCES frame_labeler.cc label_files.cc object_geometry.cc label_scene.cc label_eval.cc
          preview.cc colour_snap.cc mask_islands.cc
  DEPS scenelabel_render scenelabel_recon scenelabel_segment scenelabel_io opencv_core
  PRIVATE_DEPS opencv_imgcodecs opencv_imgproc
               TBB::tbb)
scenelabel_test(labels_test SOURCES labels_test.cc DEPS scenelabel_labels opencv_imgcodecs opencv_imgproc)
