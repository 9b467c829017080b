// `scenelabel studio <scene>`: the annotation window (GLFW + OpenGL 3.3 core + Dear ImGui). A thin
// client: every edit goes through StudioController / AnnotationDocument (studio/), the frame
// preview through FrameLabeler (labels/). No Open3D header may be included here (it pulls in
// GLEW, which breaks GL headers).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>

namespace scenelabel {

struct StudioOptions {
  int width = 1280, height = 800;
  // Render this many frames, save the window to a PNG and exit (screenshots, tests).
  std::filesystem::path screenshot;
  int screenshot_frames = 3;
  // Start looking at this point from this distance (scripts and tests); default: fit the scene.
  std::optional<Eigen::Vector3d> look_at;
  double distance = 0.0;
  bool show_preview = false;  // open the frame preview panel
  // Print the time of each frame to stderr after this many frames (benchmarks); 0 = off.
  int report_frames = 0;
  bool log_status = false;  // print every new status line to stderr (scripts, bug reports)
};

// Runs the window until it is closed; returns the exit status. Throws InputError when the scene
// cannot be opened (not integrated, unreadable mesh) or no window can be created.
int RunStudio(const std::filesystem::path& scene, const StudioOptions& options);

}  // namespace scenelabel
