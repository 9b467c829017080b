find_package(Ceres REQUIRED)
scenelabel_library(recon
  SOURCES tsdf_volume.cc registration.cc pose_graph.cc scene_frames.cc mapping.cc integrate.cc
          trajectory_metrics.cc mesh_metrics.cc mesh_clean.cc features.cc
  DEPS scenelabel_render scenelabel_io opencv_core
  PRIVATE_DEPS Open3D::Open3D Ceres::ceres TBB::tbb opencv_imgproc opencv_features2d
               opencv_calib3d)
scenelabel_test(recon_test SOURCES recon_test.cc DEPS scenelabel_recon opencv_imgproc)
