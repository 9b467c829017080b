// What the studio's mouse and keys do, as edits of the document: the tools (V select, B box,
// K keypoint, R rectangle), one-click fit (Shift+click with the box tool, or Fit on a selected
// box), delete, duplicate, class changes, numeric edits. The window only turns events into these
// calls; everything here is tested without OpenGL.
#pragma once

#include <string>

#include "scenelabel/studio/box_tools.h"
#include "scenelabel/studio/document.h"

namespace scenelabel {

enum class Tool { kSelect, kBox, kKeypoint, kRectangle };
const char* ToolName(Tool tool);

class StudioController {
 public:
  // `up`: the scene's up; `gravity_aligned`: boxes stand upright (phone captures).
  StudioController(AnnotationDocument* document, const ScenePicker* picker,
                   const Eigen::Vector3d& up, bool gravity_aligned);

  Tool tool() const { return tool_; }
  void SetTool(Tool tool);

  // A left click along `ray` (shift held or not); returns a status line for the window.
  std::string Click(const ViewRay& ray, bool shift);

  // Box operations on the selection; they return a status line. SetClassOfSelected with nothing
  // selected sets the class for new items; on a box just fitted (Shift+click, no walk or edit
  // since) it fits the box again with that class's size.
  std::string FitSelected(const ViewRay& ray_to_box);
  std::string DeleteSelected();
  std::string DuplicateSelected();
  std::string SetClassOfSelected(int class_id);
  // Proposals (`scenelabel propose`): Tab / Shift+Tab select the next / previous one (step +1 or
  // -1); Enter accepts the selected one into the boxes (with `class_id`, or its guessed class),
  // a digit accepts it with that class (SetClassOfSelected), Del rejects it (DeleteSelected).
  // After an accept, Tab goes on with the proposal that followed the accepted one (Shift+Tab the
  // one before it), so Tab, Enter, Tab, Enter walks the list once.
  // Every accept and reject is one undoable edit; so is accepting all above a score.
  std::string CycleProposal(int step);
  std::string AcceptSelectedProposal(std::optional<int> class_id = std::nullopt);
  std::string AcceptProposalsAbove(double score);

  // After a fit (Shift+click, Fit): PgUp (step +1) fits the next larger segment at the same click
  // (the object with what it stands in or touches), PgDn (step -1) the next smaller one
  // (segment_fit.h WalkSegments); one undoable edit each, the box itself the live preview. Undo
  // and redo keep the walk; selecting another box or editing this one otherwise ends it.
  std::string WalkFit(int step);

  // U over a surface: "this surface is horizontal". Its normal, turned to the side of the present
  // up, becomes the scene's up (StoreUserUp: scene/up.json) for new boxes, fits and the walk;
  // boxes drawn already keep theirs. Refused (a status line) for captures with gravity.
  std::string SetUpFromSurface(const ViewRay& ray);
  const Eigen::Vector3d& up() const { return up_; }

  // Replaces box `index` (numeric fields, handles).
  void SetBox(int index, const OrientedBox& box, const std::string& what);

  // Dragging the selected box with the mouse (select tool): move it over the horizontal plane
  // through the grabbed point, turn it about up around its centre, or push the grabbed face out
  // or in (resize). BeginDrag returns false when the ray misses the selected box; UpdateDrag
  // changes only the preview (dragged_box); EndDrag makes it one undoable edit.
  enum class DragMode { kMove, kRotate, kResize };
  bool BeginDrag(const ViewRay& ray, DragMode mode);
  void UpdateDrag(const ViewRay& ray);
  void EndDrag();
  bool dragging() const { return drag_index_ >= 0; }
  const OrientedBox& dragged_box() const { return drag_box_; }
  int dragged_index() const { return drag_index_; }

  // Points clicked so far by the rectangle tool (0, 1 or 2).
  int pending_rectangle_points() const { return static_cast<int>(rectangle_points_.size()); }

 private:
  std::string SelectAt(const ViewRay& ray);
  // The fit under a hit, with the class's metadata size (if any) as the prior.
  std::optional<SegmentFit> FitAt(const SurfaceHit& hit, int class_id) const;
  // The Shift+click fit with the class for new items; *class_id: the box's class (the best
  // fitting one when the class for new items is automatic).
  std::optional<SegmentFit> FitNewBox(const SurfaceHit& hit, int* class_id) const;
  // A digit right after a fit (the box still as fitted): the box fitted again with that class's
  // size as the prior, with the class, as one edit. False when the box is not such a fit.
  bool RefitWithClass(int index, int class_id);
  void StartWalk(int box, int triangle, const SegmentFit& fit);
  // The boxes a walk has shown, with their segments; the walk goes on from the one box `box_`
  // of the document equals.
  struct FitWalk {
    int box = -1;
    int triangle = -1;
    std::vector<std::pair<int, OrientedBox>> shown;
  };
  FitWalk walk_;
  AnnotationDocument* document_;
  const ScenePicker* picker_;
  Eigen::Vector3d up_;
  bool gravity_aligned_;
  Tool tool_ = Tool::kBox;
  std::vector<SurfaceHit> rectangle_points_;
  int proposal_cursor_ = -1;  // where the last accepted proposal was in the list, or -1
  int drag_index_ = -1;
  DragMode drag_mode_ = DragMode::kMove;
  OrientedBox drag_start_, drag_box_;
  Eigen::Vector3d drag_grab_ = Eigen::Vector3d::Zero();
  int drag_axis_ = 0;       // resize: the box axis of the grabbed face
  double drag_sign_ = 1.0;  // and its side
};

}  // namespace scenelabel
