# studio: the annotation logic (document, undo, camera, picking, fitting, tools), no OpenGL.
scenelabel_library(studio
  SOURCES document.cc view_camera.cc box_tools.cc scene_fit.cc controller.cc studio_input.cc
  DEPS scenelabel_labels scenelabel_render scenelabel_io
  PRIVATE_DEPS opencv_imgproc)
scenelabel_test(studio_test SOURCES studio_test.cc DEPS scenelabel_studio scenelabel_synth scenelabel_recon)

# studio_app: the window (GLFW, OpenGL 3.3 core, Dear ImGui from Debian's libimgui-dev, which
# needs libstb). Never include Open3D headers here: they pull in GLEW.
find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED)
find_library(IMGUI_LIBRARY imgui REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)
find_path(IMGUI_INCLUDE_DIR imgui.h PATH_SUFFIXES imgui REQUIRED)
scenelabel_library(studio_app
  SOURCES app/studio_app.cc
  DEPS scenelabel_studio
  PRIVATE_DEPS glfw OpenGL::GL ${IMGUI_LIBRARY} ${STB_LIBRARY} opencv_imgproc)
target_include_directories(scenelabel_studio_app PRIVATE ${IMGUI_INCLUDE_DIR} ${IMGUI_INCLUDE_DIR}/backends)
