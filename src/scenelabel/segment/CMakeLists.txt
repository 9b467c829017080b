scenelabel_library(segment
  SOURCES surface_graph.cc support_surfaces.cc ownership.cc scene_segments.cc segment_fit.cc proposals.cc scene_up.cc
  DEPS scenelabel_geometry
  PRIVATE_DEPS TBB::tbb opencv_imgproc)
scenelabel_test(segment_test SOURCES segment_test.cc DEPS scenelabel_segment)
