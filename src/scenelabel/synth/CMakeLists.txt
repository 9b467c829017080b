scenelabel_library(synth
  SOURCES shapes.cc synth_scene.cc categories.cc clutter_scene.cc synth_trajectory.cc
          synth_render.cc synth.cc
  DEPS scenelabel_render scenelabel_io
  PRIVATE_DEPS TBB::tbb opencv_imgproc)
scenelabel_test(synth_test SOURCES synth_test.cc DEPS scenelabel_synth opencv_imgproc)
