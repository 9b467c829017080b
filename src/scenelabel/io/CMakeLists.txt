scenelabel_library(io
  SOURCES json_util.cc camera_intrinsics.cc poses.cc annotations.cc image_io.cc ply_io.cc
          video.cc stray_capture.cc scene_layout.cc scene_check.cc label_files.cc reports.cc
          sunrgbd_files.cc
  DEPS scenelabel_geometry nlohmann_json::nlohmann_json opencv_core
  PRIVATE_DEPS opencv_imgcodecs Open3D::Open3D PkgConfig::FFMPEG PNG::PNG)
scenelabel_test(io_test SOURCES io_formats_test.cc io_media_test.cc
  DEPS scenelabel_io opencv_imgcodecs)
