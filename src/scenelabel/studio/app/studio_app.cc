#include "scenelabel/studio/app/studio_app.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/frame_labeler.h"
#include "scenelabel/labels/object_geometry.h"
#include "scenelabel/labels/preview.h"
#include "scenelabel/segment/scene_segments.h"
#include "scenelabel/studio/controller.h"
#include "scenelabel/studio/scene_fit.h"
#include "scenelabel/studio/studio_input.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

// The studio's keys (studio_input.h) from GLFW's.
Key KeyFromGlfw(int key) {
  if (key >= GLFW_KEY_0 && key <= GLFW_KEY_9)
    return static_cast<Key>(static_cast<int>(Key::k0) + (key - GLFW_KEY_0));
  switch (key) {
    case GLFW_KEY_B:
      return Key::kB;
    case GLFW_KEY_K:
      return Key::kK;
    case GLFW_KEY_R:
      return Key::kR;
    case GLFW_KEY_V:
      return Key::kV;
    case GLFW_KEY_F:
      return Key::kF;
    case GLFW_KEY_T:
      return Key::kT;
    case GLFW_KEY_P:
      return Key::kP;
    case GLFW_KEY_Z:
      return Key::kZ;
    case GLFW_KEY_Y:
      return Key::kY;
    case GLFW_KEY_S:
      return Key::kS;
    case GLFW_KEY_D:
      return Key::kD;
    case GLFW_KEY_Q:
      return Key::kQ;
    case GLFW_KEY_DELETE:
      return Key::kDelete;
    case GLFW_KEY_BACKSPACE:
      return Key::kBackspace;
    case GLFW_KEY_TAB:
      return Key::kTab;
    case GLFW_KEY_ENTER:
    case GLFW_KEY_KP_ENTER:
      return Key::kEnter;
    case GLFW_KEY_U:
      return Key::kU;
    case GLFW_KEY_A:
      return Key::kA;
    case GLFW_KEY_ESCAPE:
      return Key::kEscape;
    case GLFW_KEY_PAGE_UP:
      return Key::kPageUp;
    case GLFW_KEY_PAGE_DOWN:
      return Key::kPageDown;
    case GLFW_KEY_F1:
      return Key::kF1;
    case GLFW_KEY_F2:
      return Key::kF2;
    case GLFW_KEY_F3:
      return Key::kF3;
    case GLFW_KEY_F4:
      return Key::kF4;
    default:
      return Key::kOther;
  }
}

KeyMods ModsFromGlfw(int mods) {
  KeyMods m;
  m.ctrl = (mods & GLFW_MOD_CONTROL) != 0;
  m.shift = (mods & GLFW_MOD_SHIFT) != 0;
  m.alt = (mods & GLFW_MOD_ALT) != 0;
  return m;
}

// OpenGL takes a byte offset into the bound buffer as a pointer.
const void* BufferOffset(size_t bytes) {
  return reinterpret_cast<const void*>(bytes);  // NOLINT(performance-no-int-to-ptr)
}

GLuint CompileProgram(const char* vertex, const char* fragment) {
  auto stage = [](GLenum type, const char* source) {
    const GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &source, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[1024];
      glGetShaderInfoLog(s, sizeof(log), nullptr, log);
      throw InternalError(std::string("shader: ") + log);
    }
    return s;
  };
  const GLuint p = glCreateProgram();
  glAttachShader(p, stage(GL_VERTEX_SHADER, vertex));
  glAttachShader(p, stage(GL_FRAGMENT_SHADER, fragment));
  glLinkProgram(p);
  return p;
}

constexpr const char* kMeshVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 color;
uniform mat4 mvp;
uniform vec3 eye;
uniform float point_size;
out vec3 v_color;
void main() {
  gl_Position = mvp * vec4(position, 1.0);
  gl_PointSize = point_size;
  float light = abs(dot(normalize(normal), normalize(eye - position)));
  v_color = color * (0.35 + 0.65 * light);
})";
constexpr const char* kMeshFragment = R"(#version 330 core
in vec3 v_color;
out vec4 out_color;
void main() { out_color = vec4(v_color, 1.0); })";
constexpr const char* kLineVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 color;
uniform mat4 mvp;
out vec3 v_color;
void main() { gl_Position = mvp * vec4(position, 1.0); gl_PointSize = 8.0; v_color = color; })";

struct LineBatch {
  std::vector<float> data;  // x y z r g b per vertex
  void Add(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3f& c) {
    for (const Eigen::Vector3d& p : {a, b})
      data.insert(data.end(), {float(p.x()), float(p.y()), float(p.z()), c.x(), c.y(), c.z()});
  }
  // A box's twelve edges.
  void AddBox(const std::array<Eigen::Vector3d, 8>& corners, const Eigen::Vector3f& c) {
    for (int p = 0; p < 8; ++p)
      for (int bit = 0; bit < 3; ++bit)
        if (!(p & (1 << bit))) Add(corners[p], corners[p | (1 << bit)], c);
  }
};

Eigen::Vector3f ClassRgb(int class_id) {
  const cv::Scalar bgr = ClassColor(class_id);
  return Eigen::Vector3f(float(bgr[2] / 255), float(bgr[1] / 255), float(bgr[0] / 255));
}

class StudioWindow {
 public:
  StudioWindow(const fs::path& scene, const StudioOptions& options)
      : scene_(scene), options_(options), layout_(scene) {
    const auto start = std::chrono::steady_clock::now();
    if (!fs::exists(layout_.IntegratedMesh()))
      throw InputError(layout_.IntegratedMesh().string(), "",
                       "expected an integrated scene: run `scenelabel integrate` first");
    Mesh mesh = ReadMesh(layout_.IntegratedMesh());
    if (!mesh.HasNormals()) mesh.ComputeVertexNormals();
    if (!mesh.HasColors())
      mesh.colors.assign(mesh.vertices.size(), Eigen::Vector3f(0.7f, 0.7f, 0.7f));
    document_ = std::make_unique<AnnotationDocument>(scene);
    input_ = std::make_unique<StudioInput>(
        &camera_, [this]() -> StudioController& { return Controller(); },
        [this] { return ControllerReady(); }, document_.get(), &view_);
    up_ = SceneUp(layout_, &gravity_aligned_);
    up_from_ = UpSource();
    if (fs::exists(layout_.TrajectoryLog())) poses_ = ReadTrajectoryLog(layout_.TrajectoryLog());
    if (fs::exists(layout_.FramesCsv())) records_ = ReadFramesCsv(layout_.FramesCsv());
    if (fs::exists(layout_.Intrinsics())) intrinsics_ = ReadCameraIntrinsics(layout_.Intrinsics());
    bounds_.setEmpty();
    for (const Eigen::Vector3f& v : mesh.vertices) bounds_.extend(v.cast<double>());
    mesh_vertices_ = mesh.vertices.size();
    mesh_triangles_ = mesh.triangles.size();
    scene_mesh_ = std::move(mesh);
    // The picking index (Embree BVH, adjacency) and the scene segmentation (the fit's, and the
    // support planes up is estimated from) are built while the window opens and draws.
    picker_future_ = std::async(std::launch::async, [copy = scene_mesh_]() mutable {
      auto picker = std::make_unique<ScenePicker>(std::move(copy));
      picker->Segments();
      return picker;
    });
    camera_.SetUp(up_);
    camera_.FitToScene(bounds_, poses_);
    if (options.look_at) {
      camera_.target = *options.look_at;
      if (options.distance > 0) camera_.distance = options.distance;
    }
    restore_prompt_ = document_->HasNewerAutosave();
    view_.show_preview = options.show_preview;
    load_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  int Run() {
    OpenWindow();
    InstallCallbacks();
    const auto upload_start = std::chrono::steady_clock::now();
    Upload();
    DrawFrame();
    glfwSwapBuffers(window_);
    char line[256];
    std::snprintf(
        line, sizeof(line),
        "studio: opened %s, %zu triangles: %.2f s to read and index, %.2f s to the first frame",
        scene_.string().c_str(), mesh_triangles_, load_seconds_,
        load_seconds_ +
            std::chrono::duration<double>(std::chrono::steady_clock::now() - upload_start).count());
    LogInfo(line);
    int frame = 1;
    auto last = std::chrono::steady_clock::now();
    while (!quit_) {
      glfwPollEvents();
      if (glfwWindowShouldClose(window_)) {
        glfwSetWindowShouldClose(window_, GLFW_FALSE);
        RequestQuit();
      }
      DrawFrame();
      glfwSwapBuffers(window_);
      if (options_.log_status && status_ != logged_status_) {
        logged_status_ = status_;
        LogInfo("studio: " + status_);
      }
      ++frame;
      const auto now = std::chrono::steady_clock::now();
      CountFrameTime(frame, std::chrono::duration<double, std::milli>(now - last).count());
      last = now;
      if (!options_.screenshot.empty() && frame >= options_.screenshot_frames) {
        SaveScreenshot(options_.screenshot);
        quit_ = true;
      }
      try {
        document_->MaybeAutosave(glfwGetTime());
      } catch (const InputError& e) {
        error_ = e.what();
      }
    }
    CloseWindow();
    return 0;
  }

 private:
  // An OpenGL 3.3 core window with Dear ImGui on it.
  void OpenWindow() {
    glfwSetErrorCallback(
        [](int, const char* message) { LogWarning(std::string("GLFW: ") + message); });
    if (!glfwInit())
      throw InputError("DISPLAY", "", "cannot open a window (is there a display? try xvfb-run)");
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GL_TRUE);
    window_ =
        glfwCreateWindow(options_.width, options_.height, "scenelabel studio", nullptr, nullptr);
    if (!window_) {
      glfwTerminate();
      throw InputError("DISPLAY", "", "cannot create an OpenGL 3.3 core window");
    }
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(options_.report_frames > 0 ? 0 : 1);
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(window_, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
  }

  void CloseWindow() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window_);
    glfwTerminate();
  }

  // Our callbacks replace the backend's and call them first. ImGui 1.86 keeps only the current
  // state of keys and buttons, so a press and release within one frame (fast typing, xdotool)
  // would be lost: we queue the events ourselves, as typed InputEvents.
  void InstallCallbacks() {
    glfwSetWindowUserPointer(window_, this);
    glfwSetKeyCallback(window_, [](GLFWwindow* w, int key, int scancode, int action, int mods) {
      ImGui_ImplGlfw_KeyCallback(w, key, scancode, action, mods);
      if (action == GLFW_RELEASE) return;
      InputEvent e;
      e.type = InputEvent::Type::kKey;
      e.key = KeyFromGlfw(key);
      e.mods = ModsFromGlfw(mods);
      static_cast<StudioWindow*>(glfwGetWindowUserPointer(w))->events_.push_back(e);
    });
    glfwSetMouseButtonCallback(window_, [](GLFWwindow* w, int button, int action, int mods) {
      ImGui_ImplGlfw_MouseButtonCallback(w, button, action, mods);
      InputEvent e;
      e.type =
          action == GLFW_PRESS ? InputEvent::Type::kButtonPress : InputEvent::Type::kButtonRelease;
      e.button = button == GLFW_MOUSE_BUTTON_MIDDLE  ? MouseButton::kMiddle
                 : button == GLFW_MOUSE_BUTTON_RIGHT ? MouseButton::kRight
                                                     : MouseButton::kLeft;
      e.mods = ModsFromGlfw(mods);
      glfwGetCursorPos(w, &e.x, &e.y);
      static_cast<StudioWindow*>(glfwGetWindowUserPointer(w))->events_.push_back(e);
    });
    glfwSetScrollCallback(window_, [](GLFWwindow* w, double dx, double dy) {
      ImGui_ImplGlfw_ScrollCallback(w, dx, dy);
      InputEvent e;
      e.type = InputEvent::Type::kScroll;
      e.y = dy;
      static_cast<StudioWindow*>(glfwGetWindowUserPointer(w))->events_.push_back(e);
    });
  }

  // --report-frames: the mean frame time over that many frames (after 5 to warm up), then quit.
  void CountFrameTime(int frame, double ms) {
    if (options_.report_frames <= 0 || frame <= 5) return;
    frame_ms_sum_ += ms;
    if (++frame_ms_count_ == options_.report_frames) {
      std::fprintf(stderr, "studio: %zu triangles, %.1f ms per frame over %d frames\n",
                   mesh_triangles_, frame_ms_sum_ / frame_ms_count_, frame_ms_count_);
      quit_ = true;
    }
  }

  // The controller, once the picking index is ready (waits for it the first time).
  bool ControllerReady() {
    return controller_ ||
           picker_future_.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
  }
  StudioController& Controller() {
    if (!controller_) {
      picker_ = picker_future_.get();
      // Without gravity, up comes from the support planes (stored in scene/up.json); boxes then
      // stand upright along it.
      if (!gravity_aligned_) {
        up_ = EstimateSceneUp(layout_, picker_->Graph(), picker_->Segments());
        camera_.SetUp(up_);
      }
      const bool upright = gravity_aligned_ || fs::exists(layout_.Up());
      controller_ =
          std::make_unique<StudioController>(document_.get(), picker_.get(), up_, upright);
    }
    return *controller_;
  }

  void Upload() {
    mesh_program_ = CompileProgram(kMeshVertex, kMeshFragment);
    line_program_ = CompileProgram(kLineVertex, kMeshFragment);
    std::vector<float> v;
    v.reserve(scene_mesh_.vertices.size() * 9);
    for (size_t i = 0; i < scene_mesh_.vertices.size(); ++i) {
      const auto& p = scene_mesh_.vertices[i];
      const auto& n = scene_mesh_.normals[i];
      const auto& c = scene_mesh_.colors[i];
      v.insert(v.end(), {p.x(), p.y(), p.z(), n.x(), n.y(), n.z(), c.x(), c.y(), c.z()});
    }
    glGenVertexArrays(1, &mesh_vao_);
    glBindVertexArray(mesh_vao_);
    GLuint vbo = 0, ebo = 0;
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(),
                 GL_STATIC_DRAW);
    for (int a = 0; a < 3; ++a) {
      glEnableVertexAttribArray(a);
      glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, 9 * sizeof(float),
                            BufferOffset(static_cast<size_t>(a) * 3 * sizeof(float)));
    }
    glGenBuffers(1, &ebo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(scene_mesh_.triangles.size() * sizeof(Eigen::Vector3i)),
                 scene_mesh_.triangles.data(), GL_STATIC_DRAW);
    glGenVertexArrays(1, &line_vao_);
    glBindVertexArray(line_vao_);
    glGenBuffers(1, &line_vbo_);
    glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          BufferOffset(3 * sizeof(float)));
    glBindVertexArray(0);
    glEnable(GL_PROGRAM_POINT_SIZE);
  }

  // Proposals: grey, the selected one white, until accepted or rejected.
  static void AddProposalLines(const Annotations& a, const Selection& sel, LineBatch* lines) {
    for (size_t i = 0; i < a.proposals.size(); ++i) {
      const bool selected = sel.kind == ItemKind::kProposal && sel.index == static_cast<int>(i);
      lines->AddBox(a.proposals[i].box.box.Corners(),
                    selected ? Eigen::Vector3f(1, 1, 1) : Eigen::Vector3f(0.55f, 0.55f, 0.6f));
    }
  }

  void DrawScene() {
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    camera_.width = std::max(1, fw);
    camera_.height = std::max(1, fh);
    glViewport(0, 0, fw, fh);
    glClearColor(0.12f, 0.13f, 0.15f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    const double extent = std::max(1.0, bounds_.diagonal().norm());
    const Eigen::Matrix4f mvp = camera_.ProjectionMatrix(0.01 * std::min(1.0, camera_.distance),
                                                         10 * extent + camera_.distance) *
                                camera_.ViewMatrix();
    glUseProgram(mesh_program_);
    glUniformMatrix4fv(glGetUniformLocation(mesh_program_, "mvp"), 1, GL_FALSE, mvp.data());
    const Eigen::Vector3f eye = camera_.Eye().cast<float>();
    glUniform3f(glGetUniformLocation(mesh_program_, "eye"), eye.x(), eye.y(), eye.z());
    glUniform1f(glGetUniformLocation(mesh_program_, "point_size"), 2.0f);
    glBindVertexArray(mesh_vao_);
    if (view_.show_points) {
      glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(mesh_vertices_));
    } else {
      glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * mesh_triangles_), GL_UNSIGNED_INT,
                     nullptr);
    }
    // Boxes, keypoints, rectangles, frusta as lines (and points), drawn over the mesh.
    LineBatch lines, points;
    const Annotations& a = document_->annotations();
    const Selection sel = document_->selection();
    for (size_t i = 0; i < a.boxes.size(); ++i) {
      const bool selected = sel.kind == ItemKind::kBox && sel.index == static_cast<int>(i);
      const Eigen::Vector3f c =
          selected ? Eigen::Vector3f(1, 1, 0.2f) : ClassRgb(a.boxes[i].class_id);
      const bool dragged = controller_ && controller_->dragging() &&
                           controller_->dragged_index() == static_cast<int>(i);
      lines.AddBox(dragged ? controller_->dragged_box().Corners() : a.boxes[i].box.Corners(), c);
    }
    AddProposalLines(a, sel, &lines);
    for (size_t i = 0; i < a.rectangles.size(); ++i) {
      const RectangleAnnotation& r = a.rectangles[i];
      Eigen::Vector3d q[4];
      const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
      for (int k = 0; k < 4; ++k)
        q[k] = r.center +
               r.rotation * Eigen::Vector3d(sx[k] * r.size.x() / 2, sy[k] * r.size.y() / 2, 0);
      for (int k = 0; k < 4; ++k) lines.Add(q[k], q[(k + 1) % 4], ClassRgb(r.class_id));
    }
    for (const KeypointAnnotation& k : a.keypoints)
      points.Add(k.position, k.position, ClassRgb(k.class_id));
    if (view_.show_frusta) {
      for (size_t i = 0; i < poses_.size(); i += 10) {
        const Rigid3d& p = poses_[i];
        const double s = 0.05;
        const Eigen::Vector3d o = p.translation;
        Eigen::Vector3d c[4];
        const double cx[4] = {-1, 1, 1, -1}, cy[4] = {-0.75, -0.75, 0.75, 0.75};
        for (int k = 0; k < 4; ++k) c[k] = p * Eigen::Vector3d(cx[k] * s, cy[k] * s, 1.5 * s);
        for (int k = 0; k < 4; ++k) {
          lines.Add(o, c[k], {0.3f, 0.7f, 1.0f});
          lines.Add(c[k], c[(k + 1) % 4], {0.3f, 0.7f, 1.0f});
        }
      }
    }
    glUseProgram(line_program_);
    glUniformMatrix4fv(glGetUniformLocation(line_program_, "mvp"), 1, GL_FALSE, mvp.data());
    glBindVertexArray(line_vao_);
    glDisable(GL_DEPTH_TEST);
    for (LineBatch* batch : {&lines, &points}) {
      if (batch->data.empty()) continue;
      glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(batch->data.size() * sizeof(float)),
                   batch->data.data(), GL_STREAM_DRAW);
      glDrawArrays(batch == &lines ? GL_LINES : GL_POINTS, 0,
                   static_cast<GLsizei>(batch->data.size() / 6));
    }
    glBindVertexArray(0);
  }

  // This frame's input, in order: the cursor's position (drags), then the queued events, each
  // through StudioInput (studio/studio_input.h, where every key and gesture is mapped).
  void HandleInput() {
    const ImGuiIO& io = ImGui::GetIO();
    int ww = 1, wh = 1;
    glfwGetWindowSize(window_, &ww, &wh);
    input_->SetPixelScale(static_cast<double>(camera_.width) / std::max(1, ww),
                          static_cast<double>(camera_.height) / std::max(1, wh));
    InputEvent move;
    move.type = InputEvent::Type::kMove;
    glfwGetCursorPos(window_, &move.x, &move.y);
    std::vector<InputEvent> events = {move};
    events.insert(events.end(), events_.begin(), events_.end());
    events_.clear();
    for (InputEvent& e : events) {
      e.gui_wants = e.type == InputEvent::Type::kKey ? io.WantCaptureKeyboard : io.WantCaptureMouse;
      RunAction([&] {
        const InputOutcome out = input_->Handle(e);
        if (!out.status.empty()) status_ = out.status;
        if (out.save) Save();
        if (out.request_quit) RequestQuit();
        if (out.fit_view) camera_.FitToScene(bounds_, poses_);
      });
    }
  }

  // Runs a user action; an error shows a dialog and leaves the document as it was.
  template <typename F>
  void RunAction(F action) {
    try {
      action();
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }

  void Save() {
    try {
      document_->Save();
      status_ = "saved " + document_->path().string();
    } catch (const InputError& e) {
      error_ = e.what();  // the document stays open and unsaved
    }
  }

  void RequestQuit() {
    if (document_->dirty())
      confirm_quit_ = true;
    else
      quit_ = true;
  }

  void Panels() {
    const Annotations& a = document_->annotations();
    ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize(ImVec2(300, 0), ImGuiCond_FirstUseEver);
    ImGui::Begin("scenelabel studio");
    // Tab is the studio's (the next proposal): ImGui must not take it to focus the panel's
    // sliders and fields, which would then swallow every key (found by the efficiency script).
    ImGui::PushAllowKeyboardFocus(false);
    ImGui::Text("%s%s", scene_.filename().string().c_str(),
                document_->dirty() ? "  (unsaved)" : "");
    ImGui::Text("%zu triangles, %zu boxes", mesh_triangles_, a.boxes.size());
    UpLine();
    ToolsAndClasses();
    AnnotationList();
    ProposalList();
    if (document_->selection().kind == ItemKind::kBox) SelectedBoxEditor();
    ImGui::Separator();
    if (ImGui::Button("Undo") && document_->CanUndo()) document_->Undo();
    ImGui::SameLine();
    if (ImGui::Button("Redo") && document_->CanRedo()) document_->Redo();
    ImGui::SameLine();
    if (ImGui::Button("Save")) Save();
    ImGui::Checkbox("frame preview", &view_.show_preview);
    ImGui::TextWrapped("%s", status_.c_str());
    ImGui::PopAllowKeyboardFocus();
    ImGui::End();
    if (view_.show_preview) PreviewPanel();
    Dialogs();
  }

  // The scene's up and where it came from; U over a horizontal surface sets it (no gravity only).
  void UpLine() {
    // Where up came from changes only with up itself: the file is looked at then, not per frame.
    if (ControllerReady() && Controller().up() != up_) {
      up_ = Controller().up();
      up_from_ = UpSource();
    }
    ImGui::TextDisabled("up %.2f %.2f %.2f (%s)", up_.x(), up_.y(), up_.z(), up_from_);
    if (!gravity_aligned_) ImGui::TextDisabled("U over a horizontal surface: set up");
  }

  const char* UpSource() const {
    return gravity_aligned_ ? "gravity" : fs::exists(layout_.Up()) ? "up.json" : "camera";
  }

  // The tool buttons and the class list (with each class's box count).
  void ToolsAndClasses() {
    const Annotations& a = document_->annotations();
    ImGui::Separator();
    const Tool tools[] = {Tool::kSelect, Tool::kBox, Tool::kKeypoint, Tool::kRectangle};
    if (ControllerReady()) {
      for (Tool t : tools) {
        if (ImGui::RadioButton(ToolName(t), Controller().tool() == t)) Controller().SetTool(t);
      }
    } else {
      ImGui::TextDisabled("indexing the mesh for picking...");
    }
    ImGui::TextDisabled("Shift+click with the box tool: fit");
    ImGui::TextDisabled("then PgUp / PgDn: larger / smaller");
    ImGui::Separator();
    ImGui::Text("Classes (0-9; A: automatic)");
    if (document_->metadata().classes.size() >= 2 &&
        ImGui::Selectable("   automatic: the size that fits",
                          document_->current_class() == AnnotationDocument::kAutoClass))
      document_->SetCurrentClass(AnnotationDocument::kAutoClass);
    for (const ClassInfo& c : document_->metadata().classes) {
      int count = 0;
      for (const BoxAnnotation& b : a.boxes) count += b.class_id == c.class_id;
      const Eigen::Vector3f rgb = ClassRgb(c.class_id);
      ImGui::ColorButton(("##c" + std::to_string(c.class_id)).c_str(),
                         ImVec4(rgb.x(), rgb.y(), rgb.z(), 1), 0, ImVec2(12, 12));
      ImGui::SameLine();
      const std::string label =
          std::to_string(c.class_id) + " " + c.name + " (" + std::to_string(count) + ")";
      if (ImGui::Selectable(label.c_str(), document_->current_class() == c.class_id))
        status_ = Controller().SetClassOfSelected(c.class_id);
    }
  }

  // Every box, keypoint and rectangle, selectable.
  void AnnotationList() {
    const Annotations& a = document_->annotations();
    ImGui::Separator();
    ImGui::Text("Annotations");
    for (size_t i = 0; i < a.boxes.size(); ++i) {
      const std::string label =
          "box " + std::to_string(i) + ": " + document_->ClassName(a.boxes[i].class_id);
      if (ImGui::Selectable(label.c_str(), document_->selection() ==
                                               Selection{ItemKind::kBox, static_cast<int>(i)}))
        document_->Select({ItemKind::kBox, static_cast<int>(i)});
    }
    for (size_t i = 0; i < a.keypoints.size(); ++i) {
      const std::string label =
          "keypoint " + std::to_string(i) + ": " + document_->ClassName(a.keypoints[i].class_id);
      if (ImGui::Selectable(label.c_str(), document_->selection() ==
                                               Selection{ItemKind::kKeypoint, static_cast<int>(i)}))
        document_->Select({ItemKind::kKeypoint, static_cast<int>(i)});
    }
    for (size_t i = 0; i < a.rectangles.size(); ++i) {
      const std::string label = "rectangle " + std::to_string(i);
      if (ImGui::Selectable(
              label.c_str(),
              document_->selection() == Selection{ItemKind::kRectangle, static_cast<int>(i)}))
        document_->Select({ItemKind::kRectangle, static_cast<int>(i)});
    }
  }

  // The proposals of `scenelabel propose`: select one (Tab), accept all above a score.
  void ProposalList() {
    const Annotations& a = document_->annotations();
    if (a.proposals.empty()) return;
    ImGui::Separator();
    ImGui::Text("Proposals (Tab, Enter, digit, Del; Shift+Enter: all above)");
    ImGui::SliderFloat("score", &view_.accept_score, 0.0f, 1.0f, "%.2f");
    if (ImGui::Button("Accept all above score"))
      status_ = Controller().AcceptProposalsAbove(view_.accept_score);
    for (size_t i = 0; i < a.proposals.size(); ++i) {
      const ProposalAnnotation& p = a.proposals[i];
      char score[16];
      std::snprintf(score, sizeof score, "%.2f", p.score);
      const std::string label = "proposal " + std::to_string(i) + ": " +
                                document_->ClassName(p.box.class_id) + " " + score;
      const Selection item{ItemKind::kProposal, static_cast<int>(i)};
      if (ImGui::Selectable(label.c_str(), document_->selection() == item)) {
        document_->Select(item);
        camera_.target = p.box.box.center;
      }
    }
  }

  // Position, yaw and size of the selected box (one undo step per drag), and its buttons.
  void SelectedBoxEditor() {
    const Selection sel = document_->selection();
    ImGui::Separator();
    const Annotations& a = document_->annotations();
    OrientedBox box = a.boxes[sel.index].box;
    float pos[3] = {float(box.center.x()), float(box.center.y()), float(box.center.z())};
    float dims[3] = {float(box.dimensions.x()), float(box.dimensions.y()),
                     float(box.dimensions.z())};
    const Eigen::Vector3d fwd = box.rotation * Eigen::Vector3d::UnitX();
    float yaw = float(std::atan2(-fwd.z(), fwd.x()) * 180 / M_PI);
    bool changed = ImGui::DragFloat3("position", pos, 0.005f);
    changed |= ImGui::DragFloat("yaw (deg)", &yaw, 0.5f);
    changed |= ImGui::DragFloat3("size", dims, 0.005f, 0.005f, 10.0f);
    if (changed && ImGui::IsItemActive() == false) {
      box.center = {pos[0], pos[1], pos[2]};
      box.dimensions = Eigen::Vector3d(dims[0], dims[1], dims[2]).cwiseMax(0.005);
      box.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw * M_PI / 180, up_)) *
                     Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitY(), up_);
      Controller().SetBox(sel.index, box, "edit box");
    } else if (changed) {
      pending_box_ = box;
      pending_box_->center = {pos[0], pos[1], pos[2]};
      pending_box_->dimensions = Eigen::Vector3d(dims[0], dims[1], dims[2]).cwiseMax(0.005);
      pending_box_->rotation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw * M_PI / 180, up_)) *
                               Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitY(), up_);
    }
    if (pending_box_ && !ImGui::IsAnyItemActive()) {
      Controller().SetBox(sel.index, *pending_box_, "edit box");
      pending_box_.reset();
    }
    if (ImGui::Button("Fit")) {
      ViewRay ray;
      ray.origin = camera_.Eye();
      ray.direction = (box.center - ray.origin).normalized();
      status_ = Controller().FitSelected(ray);
    }
    ImGui::SameLine();
    if (ImGui::Button("Duplicate")) status_ = Controller().DuplicateSelected();
    ImGui::SameLine();
    if (ImGui::Button("Delete")) status_ = Controller().DeleteSelected();
  }

  // The labels `scenelabel label` would write for one frame (surface ownership with support
  // surfaces, as its default; the command also re-fuses each box finer), drawn over the frame.
  void PreviewPanel() {
    ImGui::SetNextWindowPos(ImVec2(float(camera_.width) - 500, 8), ImGuiCond_FirstUseEver);
    ImGui::Begin("frame preview", &view_.show_preview);
    if (poses_.empty() || records_.empty() || poses_.size() != records_.size()) {
      ImGui::Text("no trajectory: run `scenelabel integrate`");
      ImGui::End();
      return;
    }
    bool changed =
        ImGui::SliderInt("frame", &preview_frame_, 0, static_cast<int>(records_.size()) - 1);
    const Annotations& a = document_->annotations();
    if (document_->generation() != preview_generation_) {
      const SupportSurfaceOptions support;
      if (!preview_graph_) {
        preview_graph_ = std::make_unique<SurfaceGraph>(BuildSurfaceGraph(scene_mesh_));
        preview_segments_ = std::make_unique<SceneSegments>(SegmentScene(*preview_graph_));
      }
      LabelMesh mesh = SurfaceLabelMesh(scene_mesh_, *preview_graph_, preview_segments_.get(), a,
                                        &support, OwnershipOptions());
      labeler_ = mesh.mesh.triangles.empty() ? nullptr
                                             : std::make_unique<FrameLabeler>(std::move(mesh), a);
      if (labeler_) labeler_->SetClipToBox(false);
      preview_generation_ = document_->generation();
      changed = true;
    }
    if (changed || !preview_texture_) PreviewTexture();
    if (preview_texture_) {
      const float w = std::min(480.0f, preview_size_.x);
      // ImGui's texture id is the GL texture name as a pointer.
      // NOLINTNEXTLINE(performance-no-int-to-ptr)
      ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(preview_texture_)),
                   ImVec2(w, w * preview_size_.y / preview_size_.x));
      PreviewClick();
    } else {
      ImGui::Text("annotate a box to see its labels");
    }
    ImGui::End();
  }

  // The preview frame with the labels `label` would write, as a texture.
  void PreviewTexture() {
    const int reduction = intrinsics_.color.width >= 1280 ? 4 : 1;
    const PinholeCamera cam = intrinsics_.color.Scaled(intrinsics_.color.width / reduction,
                                                       intrinsics_.color.height / reduction);
    preview_camera_ = cam;
    // Without boxes yet, the bare frame (a click on it fits or places the first one).
    const FrameLabels labels =
        labeler_ ? labeler_->Label(cam, poses_[preview_frame_]) : FrameLabels();
    PreviewFrame f;
    const fs::path color = layout_.ColorPath(FrameStem(records_[preview_frame_].frame));
    f.bgr = fs::exists(color) ? ReadColorImageReduced(color, reduction)
                              : cv::Mat(cv::Mat::zeros(cam.height, cam.width, CV_8UC3));
    if (f.bgr.size() != cv::Size(cam.width, cam.height))
      cv::resize(f.bgr, f.bgr, cv::Size(cam.width, cam.height));
    f.instance = labels.instance.empty() ? cv::Mat(cv::Mat::zeros(cam.height, cam.width, CV_16UC1))
                                         : labels.instance;
    for (const BoxLabel& b : labels.boxes) {
      Bbox2dRow r;
      r.instance = b.instance;
      r.class_id = b.class_id;
      r.visible = b.visible_box;
      r.visible_fraction = b.visible_fraction;
      f.boxes.push_back(r);
      Bbox3dRow r3;
      r3.instance = b.instance;
      r3.class_id = b.class_id;
      r3.corners = b.corners;
      f.boxes_3d.push_back(r3);
    }
    std::map<int, std::string> names;
    for (const ClassInfo& c : document_->metadata().classes) names[c.class_id] = c.name;
    DrawLabels(names, &f);
    cv::Mat rgba;
    cv::cvtColor(f.bgr, rgba, cv::COLOR_BGR2RGBA);
    if (!preview_texture_) glGenTextures(1, &preview_texture_);
    glBindTexture(GL_TEXTURE_2D, preview_texture_);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, rgba.cols, rgba.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 rgba.data);
    preview_size_ = ImVec2(float(rgba.cols), float(rgba.rows));
  }

  // A click on the preview frame does what a click in the 3D view does, through the frame's
  // camera (Shift: fit).
  void PreviewClick() {
    if (!ImGui::IsItemClicked(ImGuiMouseButton_Left) || !ControllerReady()) return;
    const ImVec2 at = ImGui::GetMousePos(), lo = ImGui::GetItemRectMin(),
                 size = ImGui::GetItemRectSize();
    const double u = (at.x - lo.x) / size.x * preview_camera_.width - 0.5;
    const double v = (at.y - lo.y) / size.y * preview_camera_.height - 0.5;
    const bool shift = ImGui::GetIO().KeyShift;
    RunAction([&] {
      status_ = Controller().Click(FrameRay(preview_camera_, poses_[preview_frame_], u, v), shift);
    });
  }

  void Dialogs() {
    if (restore_prompt_) {
      ImGui::OpenPopup("Restore autosave?");
      restore_prompt_ = false;
    }
    if (ImGui::BeginPopupModal("Restore autosave?", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      ImGui::Text("%s is newer than annotations.json\n(the studio did not close cleanly).",
                  document_->AutosavePath().filename().string().c_str());
      if (ImGui::Button("Restore")) {
        try {
          document_->RestoreAutosave();
        } catch (const InputError& e) {
          error_ = e.what();
        }
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Discard")) {
        document_->DiscardAutosave();
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
    if (confirm_quit_) {
      ImGui::OpenPopup("Unsaved changes");
      confirm_quit_ = false;
    }
    if (ImGui::BeginPopupModal("Unsaved changes", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      ImGui::Text("Save the annotations before quitting?");
      if (ImGui::Button("Save and quit")) {
        Save();
        quit_ = error_.empty();
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Quit without saving")) {
        quit_ = true;
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Cancel")) ImGui::CloseCurrentPopup();
      ImGui::EndPopup();
    }
    if (!error_.empty()) ImGui::OpenPopup("Error");
    if (ImGui::BeginPopupModal("Error", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      ImGui::TextWrapped("%s", error_.c_str());
      ImGui::Text("The annotations are still open; nothing was lost.");
      if (ImGui::Button("OK")) {
        error_.clear();
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
  }

  void DrawFrame() {
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    HandleInput();
    DrawScene();
    Panels();
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    const std::string title = std::string("scenelabel studio - ") + scene_.filename().string() +
                              (document_->dirty() ? " *" : "");
    if (title != title_) {
      glfwSetWindowTitle(window_, title.c_str());
      title_ = title;
    }
  }

  void SaveScreenshot(const fs::path& path) {
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    cv::Mat rgba(fh, fw, CV_8UC4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, fw, fh, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
    cv::Mat bgr;
    cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
    cv::flip(bgr, bgr, 0);
    WritePng(path, bgr);
  }

  fs::path scene_;
  StudioOptions options_;
  SceneLayout layout_;
  std::unique_ptr<AnnotationDocument> document_;
  std::future<std::unique_ptr<ScenePicker>> picker_future_;
  std::unique_ptr<ScenePicker> picker_;
  std::unique_ptr<StudioController> controller_;
  Mesh scene_mesh_;
  size_t mesh_vertices_ = 0, mesh_triangles_ = 0;
  double load_seconds_ = 0;
  double frame_ms_sum_ = 0;  // --report-frames
  int frame_ms_count_ = 0;
  Eigen::AlignedBox3d bounds_;
  bool gravity_aligned_ = false;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitY();
  const char* up_from_ = "camera";  // where up_ came from (UpSource), redone when up_ changes
  std::vector<Rigid3d> poses_;
  std::vector<FrameRecord> records_;
  CameraIntrinsics intrinsics_;
  ViewCamera camera_;
  GLFWwindow* window_ = nullptr;
  GLuint mesh_program_ = 0, line_program_ = 0, mesh_vao_ = 0, line_vao_ = 0, line_vbo_ = 0;
  GLuint preview_texture_ = 0;
  ImVec2 preview_size_;
  ViewToggles view_;
  bool quit_ = false, confirm_quit_ = false, restore_prompt_ = false;
  std::vector<InputEvent> events_;
  std::unique_ptr<StudioInput> input_;
  std::string logged_status_;
  std::string status_ =
      "B: box tool. Click an object to place a box on it, Shift+click to fit one.";
  std::string error_, title_;
  long long preview_generation_ = -1;
  int preview_frame_ = 0;
  PinholeCamera preview_camera_;  // the frame preview's camera (colour, reduced)
  std::unique_ptr<FrameLabeler> labeler_;
  std::unique_ptr<SurfaceGraph> preview_graph_;      // the scene mesh's, built on first preview
  std::unique_ptr<SceneSegments> preview_segments_;  // and its segmentation
  std::optional<OrientedBox> pending_box_;
};

}  // namespace

int RunStudio(const fs::path& scene, const StudioOptions& options) {
  StudioWindow window(scene, options);
  return window.Run();
}

}  // namespace scenelabel
