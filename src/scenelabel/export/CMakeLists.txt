# export: one writer per format behind exporter.h, chosen by name in registry.cc. Reads labels
# through io/ and draws BOP's whole-object masks with render/; never links labels/ or recon/.
scenelabel_library(export
  SOURCES export.cc registry.cc export_files.cc coco_rle.cc coco_exporter.cc yolo_files.cc
          yolo_exporter.cc yolo_seg_exporter.cc yolo_pose_exporter.cc bop_exporter.cc
          semantic_exporter.cc
  DEPS scenelabel_render scenelabel_io opencv_core
  PRIVATE_DEPS opencv_imgproc TBB::tbb)
