scenelabel_library(render
  SOURCES ray_caster.cc rasterizer.cc
  DEPS scenelabel_geometry
  PRIVATE_DEPS embree TBB::tbb)
scenelabel_test(render_test SOURCES ray_caster_test.cc rasterizer_test.cc DEPS scenelabel_render)
