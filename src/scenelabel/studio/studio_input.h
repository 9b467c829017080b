// What the studio's keys and mouse do, without a window: the window translates each GLFW event
// into an InputEvent and hands it here; StudioInput turns it into camera moves, StudioController
// calls and document edits, and says what the window must do itself (save, quit, redraw state).
// Every key of the README's table is mapped here, and studio_test exercises them all.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <string>

#include "scenelabel/studio/controller.h"
#include "scenelabel/studio/document.h"
#include "scenelabel/studio/view_camera.h"

namespace scenelabel {

enum class Key {
  kOther,
  kB,
  kK,
  kR,
  kV,
  kF,
  kT,
  kP,  // tools and views
  kU,  // the surface under the cursor is horizontal
  kA,  // the class for new items: automatic
  kEscape,
  kZ,
  kY,
  kS,
  kD,
  kQ,  // with Ctrl
  kDelete,
  kBackspace,
  kTab,
  kEnter,
  kPageUp,
  kPageDown,
  kF1,
  kF2,
  kF3,
  kF4,
  k0,
  k1,
  k2,
  k3,
  k4,
  k5,
  k6,
  k7,
  k8,
  k9,
};

enum class MouseButton { kLeft, kMiddle, kRight };

struct KeyMods {
  bool ctrl = false, shift = false, alt = false;
};

struct InputEvent {
  enum class Type { kKey, kButtonPress, kButtonRelease, kMove, kScroll };
  Type type = Type::kKey;
  Key key = Key::kOther;                    // kKey
  MouseButton button = MouseButton::kLeft;  // kButtonPress / kButtonRelease
  KeyMods mods;
  double x = 0, y = 0;  // cursor, window pixels (kButton*, kMove); scroll steps in y (kScroll)
  // Whether the GUI (a panel, a text field) takes this event instead of the 3D view.
  bool gui_wants = false;
};

// The window's own state that keys toggle.
struct ViewToggles {
  bool show_points = false;
  bool show_frusta = true;
  bool show_preview = false;
  float accept_score = 0.5f;  // Shift+Enter and the proposals panel: accept all at or above it
};

// What the window must do after an event (all false when the event was fully handled here).
struct InputOutcome {
  bool save = false;          // Ctrl+S: save, reporting errors in a dialog
  bool request_quit = false;  // Ctrl+Q: quit, asking first when there are unsaved changes
  bool fit_view = false;      // F with no box selected: fit the camera to the scene's bounds
  std::string status;         // a new status line, when not empty
};

class StudioInput {
 public:
  // `controller` returns the controller, waiting for it when it is still being built (the
  // window builds its picking index in the background); `controller_ready` says whether that
  // would wait. Camera moves never wait.
  StudioInput(ViewCamera* camera, std::function<StudioController&()> controller,
              std::function<bool()> controller_ready, AnnotationDocument* document,
              ViewToggles* toggles);
  // For tests and callers that have the controller already.
  StudioInput(ViewCamera* camera, StudioController* controller, AnnotationDocument* document,
              ViewToggles* toggles);

  // Camera pixels per window pixel (camera width / window width, and the same for heights).

  void SetPixelScale(double scale_x, double scale_y);

  // Throws what the controller throws (the window shows it in a dialog).
  InputOutcome Handle(const InputEvent& event);

  // A click is a press and release with less than this much movement (window pixels).
  static constexpr double kClickSlop = 3.0;

 private:
  InputOutcome HandleKey(Key key, const KeyMods& mods);
  InputOutcome HandleCtrlKey(Key key, const KeyMods& mods);
  InputOutcome HandleDigit(int digit, const KeyMods& mods);
  InputOutcome HandleViewKey(Key key);
  InputOutcome Press(const InputEvent& e);
  InputOutcome Release(const InputEvent& e);
  void Move(const InputEvent& e);
  ViewRay Ray(double x, double y) const;

  bool Dragging() const { return controller_ready_() && controller_().dragging(); }

  ViewCamera* camera_;
  std::function<StudioController&()> controller_;
  std::function<bool()> controller_ready_;
  AnnotationDocument* document_;
  ViewToggles* toggles_;
  double scale_x_ = 1.0, scale_y_ = 1.0;
  bool button_held_ = false;
  MouseButton held_ = MouseButton::kLeft;
  KeyMods held_mods_;
  double moved_ = 0, last_x_ = 0, last_y_ = 0;
};

}  // namespace scenelabel
