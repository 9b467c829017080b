# studio: the annotation logic (document, undo, camera, picking, fitting, tools), no OpenGL.
scenelabel_library(studio
  SOURCES document.cc view_camera.cc box_tools.cc controller.cc
  DEPS scenelabel_labels scenelabel_render scenelabel_io
  PRIVATE_DEPS opencv_imgproc)
scenelabel_test(studio_test SOURCES studio_test.cc DEPS scenelabel_studio scenelabel_synth scenelabel_recon)
