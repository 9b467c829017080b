scenelabel_library(geometry
  SOURCES rigid3d.cc pinhole_camera.cc oriented_box.cc mesh.cc plane.cc
  DEPS scenelabel_util Eigen3::Eigen)
scenelabel_test(geometry_test SOURCES geometry_test.cc DEPS scenelabel_geometry)
