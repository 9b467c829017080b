scenelabel_library(segment
  SOURCES surface_graph.cc support_surfaces.cc ownership.cc
  DEPS scenelabel_geometry
  PRIVATE_DEPS TBB::tbb)
scenelabel_test(segment_test SOURCES segment_test.cc DEPS scenelabel_segment)
