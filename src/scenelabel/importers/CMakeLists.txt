scenelabel_library(importers
  SOURCES importer.cc scene_writer.cc frame_pairs.cc stray_importer.cc tum_importer.cc
          folder_importers.cc sunrgbd_importer.cc
  DEPS scenelabel_io
  PRIVATE_DEPS TBB::tbb opencv_imgproc)
