#include "scenelabel/studio/studio_input.h"

#include <cmath>
#include <utility>

namespace scenelabel {

StudioInput::StudioInput(ViewCamera* camera, std::function<StudioController&()> controller,
                         std::function<bool()> controller_ready, AnnotationDocument* document,
                         ViewToggles* toggles)
    : camera_(camera),
      controller_(std::move(controller)),
      controller_ready_(std::move(controller_ready)),
      document_(document),
      toggles_(toggles) {}

StudioInput::StudioInput(ViewCamera* camera, StudioController* controller,
                         AnnotationDocument* document, ViewToggles* toggles)
    : StudioInput(
          camera, [controller]() -> StudioController& { return *controller; }, [] { return true; },
          document, toggles) {}

void StudioInput::SetPixelScale(double scale_x, double scale_y) {
  scale_x_ = scale_x;
  scale_y_ = scale_y;
}

ViewRay StudioInput::Ray(double x, double y) const {
  return camera_->PixelRay(x * scale_x_, y * scale_y_);
}

InputOutcome StudioInput::Handle(const InputEvent& e) {
  switch (e.type) {
    case InputEvent::Type::kKey:
      if (e.gui_wants) return {};
      return HandleKey(e.key, e.mods);
    case InputEvent::Type::kButtonPress:
      return Press(e);
    case InputEvent::Type::kButtonRelease:
      return Release(e);
    case InputEvent::Type::kMove:
      Move(e);
      return {};
    case InputEvent::Type::kScroll:
      if (!e.gui_wants) camera_->Zoom(e.y);
      return {};
  }
  return {};
}

InputOutcome StudioInput::HandleCtrlKey(Key key, const KeyMods& mods) {
  InputOutcome out;
  if ((key == Key::kZ && mods.shift) || key == Key::kY) {
    document_->Redo();
  } else if (key == Key::kZ) {
    document_->Undo();
  } else if (key == Key::kS) {
    out.save = true;
  } else if (key == Key::kD) {
    out.status = controller_().DuplicateSelected();
  } else if (key == Key::kQ) {
    out.request_quit = true;
  }
  return out;
}

// Shift+1 / Shift+2 switch mesh and points; a digit sets the class of the selection.
InputOutcome StudioInput::HandleDigit(int digit, const KeyMods& mods) {
  InputOutcome out;
  if (mods.shift && digit == 1) {
    toggles_->show_points = false;
  } else if (mods.shift && digit == 2) {
    toggles_->show_points = true;
  } else if (!mods.shift && document_->metadata().Find(digit)) {
    out.status = controller_().SetClassOfSelected(digit);
  }
  return out;
}

// F, T, P and F1-F4: what is shown and from where.
InputOutcome StudioInput::HandleViewKey(Key key) {
  InputOutcome out;
  switch (key) {
    case Key::kF: {
      // The selected box fills the view (to see and drag its faces); else the whole scene.
      const Selection s = document_->selection();
      if (s.kind == ItemKind::kBox) {
        camera_->FitTo(document_->annotations().boxes[s.index].box.WorldBounds());
        camera_->distance = std::max(0.3, 1.5 * camera_->distance);
      } else {
        out.fit_view = true;
      }
      break;
    }
    case Key::kT:
      toggles_->show_frusta = !toggles_->show_frusta;
      break;
    case Key::kP:
      toggles_->show_preview = !toggles_->show_preview;
      break;
    case Key::kF1:
      camera_->SetStandardView(StandardView::kTop);
      break;
    case Key::kF2:
      camera_->SetStandardView(StandardView::kFront);
      break;
    case Key::kF3:
      camera_->SetStandardView(StandardView::kSide);
      break;
    case Key::kF4:
      camera_->orthographic = false;
      break;
    default:
      break;
  }
  return out;
}

InputOutcome StudioInput::HandleKey(Key key, const KeyMods& mods) {
  if (mods.ctrl) return HandleCtrlKey(key, mods);
  if (key >= Key::k0 && key <= Key::k9)
    return HandleDigit(static_cast<int>(key) - static_cast<int>(Key::k0), mods);
  if (key == Key::kF || key == Key::kT || key == Key::kP || (key >= Key::kF1 && key <= Key::kF4))
    return HandleViewKey(key);
  InputOutcome out;
  switch (key) {
    case Key::kB:
      controller_().SetTool(Tool::kBox);
      break;
    case Key::kK:
      controller_().SetTool(Tool::kKeypoint);
      break;
    case Key::kR:
      controller_().SetTool(Tool::kRectangle);
      break;
    case Key::kV:
      controller_().SetTool(Tool::kSelect);
      break;
    case Key::kDelete:
    case Key::kBackspace:
      out.status = controller_().DeleteSelected();
      break;
    case Key::kTab: {
      // The next (Shift: previous) proposal, and the view turns to it.
      out.status = controller_().CycleProposal(mods.shift ? -1 : 1);
      const Selection s = document_->selection();
      if (s.kind == ItemKind::kProposal)
        camera_->target = document_->annotations().proposals[s.index].box.box.center;
      break;
    }
    case Key::kEnter:
      // Shift+Enter: every proposal at or above the panel's score, at once.
      out.status = mods.shift ? controller_().AcceptProposalsAbove(toggles_->accept_score)
                              : controller_().AcceptSelectedProposal();
      break;
    case Key::kA:
      document_->SetCurrentClass(AnnotationDocument::kAutoClass);
      out.status = "class for new items: automatic (a fit takes the class whose size fits)";
      break;
    case Key::kEscape:
      document_->Select(Selection());
      out.status = "nothing selected";
      break;
    case Key::kU:
      out.status = controller_().SetUpFromSurface(Ray(last_x_, last_y_));
      camera_->SetUp(controller_().up());
      break;
    case Key::kPageUp:
      out.status = controller_().WalkFit(1);
      break;
    case Key::kPageDown:
      out.status = controller_().WalkFit(-1);
      break;
    default:
      break;
  }
  return out;
}

InputOutcome StudioInput::Press(const InputEvent& e) {
  if (e.gui_wants || button_held_) return {};
  button_held_ = true;
  held_ = e.button;
  held_mods_ = e.mods;
  moved_ = 0;
  last_x_ = e.x;
  last_y_ = e.y;
  // With the select tool, pressing on the selected box grabs it: drag moves it, Ctrl+drag turns
  // it, Alt+drag pushes the grabbed face (resize).
  if (e.button == MouseButton::kLeft && controller_().tool() == Tool::kSelect) {
    const auto mode = e.mods.ctrl  ? StudioController::DragMode::kRotate
                      : e.mods.alt ? StudioController::DragMode::kResize
                                   : StudioController::DragMode::kMove;
    controller_().BeginDrag(Ray(e.x, e.y), mode);
  }
  return {};
}

InputOutcome StudioInput::Release(const InputEvent& e) {
  InputOutcome out;
  if (!button_held_ || e.button != held_) return out;
  button_held_ = false;
  if (Dragging()) {
    controller_().EndDrag();
    return out;
  }
  if (e.button == MouseButton::kLeft && moved_ < kClickSlop)
    out.status = controller_().Click(Ray(e.x, e.y), e.mods.shift);
  return out;
}

// Dragging with a held button: the grabbed box follows, else orbit (left) or pan (middle, or
// Shift+left), once the cursor has moved past the click slop.
void StudioInput::Move(const InputEvent& e) {
  const double dx = e.x - last_x_, dy = e.y - last_y_;
  last_x_ = e.x;
  last_y_ = e.y;
  if (!button_held_) return;
  moved_ += std::abs(dx) + std::abs(dy);
  if (Dragging()) {
    controller_().UpdateDrag(Ray(e.x, e.y));
  } else if (moved_ >= kClickSlop) {
    if (held_ == MouseButton::kMiddle || (held_ == MouseButton::kLeft && held_mods_.shift))
      camera_->Pan(dx * scale_x_, dy * scale_y_);
    else if (held_ == MouseButton::kLeft)
      camera_->Orbit(dx, dy);
  }
}

}  // namespace scenelabel
