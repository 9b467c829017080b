#include "scenelabel/studio/controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "scenelabel/io/scene_layout.h"
#include "scenelabel/studio/scene_fit.h"

namespace scenelabel {
namespace {

std::string TwoDecimals(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", x);
  return text;
}

}  // namespace

const char* ToolName(Tool tool) {
  switch (tool) {
    case Tool::kSelect:
      return "select (V)";
    case Tool::kBox:
      return "box (B)";
    case Tool::kKeypoint:
      return "keypoint (K)";
    case Tool::kRectangle:
      return "rectangle (R)";
  }
  return "?";
}

StudioController::StudioController(AnnotationDocument* document, const ScenePicker* picker,
                                   const Eigen::Vector3d& up, bool gravity_aligned)
    : document_(document),
      picker_(picker),
      up_(up.normalized()),
      gravity_aligned_(gravity_aligned) {}

void StudioController::SetTool(Tool tool) {
  tool_ = tool;
  rectangle_points_.clear();
}

std::string StudioController::SelectAt(const ViewRay& ray) {
  const Annotations& a = document_->annotations();
  Selection best;
  double best_t = 1e18;
  // The object clicked: the smallest box around the surface point under the cursor (in clutter
  // the boxes overlap, and another's may be nearer along the ray); else the nearest box the ray
  // meets.
  const std::optional<SurfaceHit> hit = picker_->Pick(ray);
  double smallest = 1e18;
  for (size_t i = 0; hit && i < a.boxes.size(); ++i) {
    const double volume = a.boxes[i].box.Volume();
    if (a.boxes[i].box.Contains(hit->point, 0.01) && volume < smallest) {
      smallest = volume;
      best = {ItemKind::kBox, static_cast<int>(i)};
      best_t = (hit->point - ray.origin).norm();
    }
  }
  for (size_t i = 0; best.kind == ItemKind::kNone && i < a.boxes.size(); ++i) {
    const auto t = RayBoxDistance(ray, a.boxes[i].box);
    if (t && *t < best_t) {
      best_t = *t;
      best = {ItemKind::kBox, static_cast<int>(i)};
    }
  }
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    const Eigen::Vector3d d = a.keypoints[i].position - ray.origin;
    const double t = d.dot(ray.direction);
    if (t > 0 && (d - t * ray.direction).norm() < 0.02 && t < best_t) {
      best_t = t;
      best = {ItemKind::kKeypoint, static_cast<int>(i)};
    }
  }
  document_->Select(best);
  if (best.kind == ItemKind::kNone) return "nothing selected";
  return std::string(best.kind == ItemKind::kBox ? "box " : "keypoint ") +
         std::to_string(best.index) + " selected";
}

std::string StudioController::Click(const ViewRay& ray, bool shift) {
  if (tool_ == Tool::kSelect) return SelectAt(ray);
  const std::optional<SurfaceHit> hit = picker_->Pick(ray);
  if (!hit) return "no surface under the cursor";
  Annotations a = document_->annotations();
  const int class_id = document_->ClassForNewItems();
  switch (tool_) {
    case Tool::kBox: {
      BoxAnnotation box;
      box.class_id = class_id;
      std::string what = "add box";
      if (shift) {
        const std::optional<SegmentFit> fit = FitNewBox(*hit, &box.class_id);
        if (!fit) return "that is the supporting surface: click the object";
        box.box = fit->box;
        what = "add fitted box";
        StartWalk(static_cast<int>(a.boxes.size()), hit->triangle, *fit);
      } else {
        box.box = PlaceBoxOnSurface(*hit, up_, gravity_aligned_, document_->ClassSize(class_id),
                                    ray.direction);
      }
      a.boxes.push_back(box);
      document_->Edit(what, a, {ItemKind::kBox, static_cast<int>(a.boxes.size()) - 1});
      return what + " (" + document_->ClassName(box.class_id) + ")";
    }
    case Tool::kKeypoint: {
      KeypointAnnotation k;
      k.class_id = class_id;
      k.position = hit->point;
      a.keypoints.push_back(k);
      document_->Edit("add keypoint", a,
                      {ItemKind::kKeypoint, static_cast<int>(a.keypoints.size()) - 1});
      return "add keypoint (" + document_->ClassName(class_id) + ")";
    }
    case Tool::kRectangle: {
      rectangle_points_.push_back(*hit);
      if (rectangle_points_.size() < 3) {
        return rectangle_points_.size() == 1 ? "rectangle: click the other end of the first edge"
                                             : "rectangle: click to set its extent";
      }
      // Edge p0 -> p1 gives the x axis, p2 the extent.
      const Eigen::Vector3d p0 = rectangle_points_[0].point, p1 = rectangle_points_[1].point;
      const Eigen::Vector3d p2 = rectangle_points_[2].point;
      // The plane through the three clicks (the surface normal at p0 when they are collinear).
      Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
      n = n.norm() > 1e-6 ? n.normalized() : rectangle_points_[0].normal;
      if (n.dot(ray.direction) > 0) n = -n;
      Eigen::Vector3d x = p1 - p0;
      x -= x.dot(n) * n;
      rectangle_points_.clear();
      if (x.norm() < 1e-3) return "rectangle: the first edge is too short";
      const double width = x.norm();
      x.normalize();
      Eigen::Vector3d y = n.cross(x);
      double height = (p2 - p0).dot(y);
      if (height < 0) {
        y = -y;
        n = -n;
        height = -height;
      }
      if (height < 1e-3) return "rectangle: the extent is too small";
      RectangleAnnotation r;
      r.class_id = class_id;
      Eigen::Matrix3d m;
      m.col(0) = x;
      m.col(1) = y;
      m.col(2) = x.cross(y);
      r.rotation = Eigen::Quaterniond(m).normalized();
      r.size = {width, height};
      r.center = p0 + x * (width / 2) + y * (height / 2);
      a.rectangles.push_back(r);
      document_->Edit("add rectangle", a,
                      {ItemKind::kRectangle, static_cast<int>(a.rectangles.size()) - 1});
      return "add rectangle";
    }
    case Tool::kSelect:
      break;
  }
  return "";
}

std::optional<SegmentFit> StudioController::FitAt(const SurfaceHit& hit, int class_id) const {
  const ClassInfo* info = document_->metadata().Find(class_id);
  return FitObjectAtHit(*picker_, hit, up_, info ? &info->size : nullptr);
}

namespace {

bool SameBox(const OrientedBox& a, const OrientedBox& b) {
  return (a.center - b.center).norm() < 1e-9 && (a.dimensions - b.dimensions).norm() < 1e-9 &&
         a.rotation.angularDistance(b.rotation) < 1e-9;
}

}  // namespace

std::optional<SegmentFit> StudioController::FitNewBox(const SurfaceHit& hit, int* class_id) const {
  *class_id = document_->ClassForNewItems();
  if (document_->current_class() != AnnotationDocument::kAutoClass) return FitAt(hit, *class_id);
  return FitObjectAnyClassAtHit(*picker_, hit, up_, document_->metadata().classes, class_id);
}

bool StudioController::RefitWithClass(int index, int class_id) {
  const Annotations& now = document_->annotations();
  if (index != walk_.box || walk_.shown.size() != 1 ||
      index >= static_cast<int>(now.boxes.size()) ||
      !SameBox(walk_.shown.front().second, now.boxes[index].box))
    return false;
  SurfaceHit hit;
  hit.triangle = walk_.triangle;
  const std::optional<SegmentFit> fit = FitAt(hit, class_id);
  if (!fit) return false;
  Annotations a = now;
  a.boxes[index].box = fit->box;
  a.boxes[index].class_id = class_id;
  document_->Edit("set class and fit", a, {ItemKind::kBox, index});
  StartWalk(index, walk_.triangle, *fit);
  return true;
}

std::string StudioController::FitSelected(const ViewRay& ray_to_box) {
  const Selection s = document_->selection();
  if (s.kind != ItemKind::kBox) return "select a box first";
  Annotations a = document_->annotations();
  const OrientedBox old = a.boxes[s.index].box;
  // Click point: the surface hit along the ray inside the box, else the box's centre ray.
  std::optional<SurfaceHit> hit = picker_->Pick(ray_to_box);
  if (!hit || !old.Contains(hit->point, 0.02)) {
    ViewRay down;
    down.origin = old.center + up_ * old.dimensions.maxCoeff();
    down.direction = -up_;
    hit = picker_->Pick(down);
  }
  if (!hit) return "no surface in the box";
  const std::optional<SegmentFit> fit = FitAt(*hit, a.boxes[s.index].class_id);
  if (!fit) return "could not fit: the box holds only the supporting surface";
  a.boxes[s.index].box = fit->box;
  document_->Edit("fit box", a, s);
  StartWalk(s.index, hit->triangle, *fit);
  return "fitted box " + std::to_string(s.index);
}

std::string StudioController::SetUpFromSurface(const ViewRay& ray) {
  const std::optional<SurfaceHit> hit = picker_->Pick(ray);
  if (!hit) return "no surface under the cursor: point at a surface that is horizontal";
  const SceneLayout layout(document_->scene());
  bool gravity = false;
  SceneUp(layout, &gravity);
  if (gravity) return "this capture has gravity: up stays +y";
  Eigen::Vector3d up = hit->normal.normalized();
  if (up.dot(up_) < 0) up = -up;
  StoreUserUp(layout, up, hit->point);
  const double turn = std::acos(std::clamp(up.dot(up_.normalized()), -1.0, 1.0)) * 180 / M_PI;
  up_ = up;
  gravity_aligned_ = true;  // boxes stand upright along it from now on
  char line[160];
  std::snprintf(line, sizeof(line), "up set from this surface (%.1f deg from before), saved", turn);
  return line;
}

void StudioController::StartWalk(int box, int triangle, const SegmentFit& fit) {
  walk_.box = box;
  walk_.triangle = triangle;
  walk_.shown = {{fit.node, fit.box}};
}

std::string StudioController::WalkFit(int step) {
  const Selection s = document_->selection();
  const Annotations& now = document_->annotations();
  const char* hint =
      "Shift+click an object first, then PgUp / PgDn pick a larger / smaller segment";
  if (s.kind != ItemKind::kBox || s.index != walk_.box ||
      s.index >= static_cast<int>(now.boxes.size()))
    return hint;
  const OrientedBox& box = now.boxes[s.index].box;
  const auto at = std::find_if(walk_.shown.begin(), walk_.shown.end(),
                               [&](const auto& seen) { return SameBox(seen.second, box); });
  if (at == walk_.shown.end()) return hint;
  const std::optional<SegmentFit> next = WalkSegments(picker_->Graph(), picker_->Segments(),
                                                      walk_.triangle, at->first, step, up_, box);
  if (!next) return step > 0 ? "no larger segment here" : "no smaller segment here";
  Annotations a = now;
  a.boxes[s.index].box = next->box;
  walk_.shown.emplace_back(next->node, next->box);
  document_->Edit(step > 0 ? "larger segment" : "smaller segment", a, s);
  char line[160];
  std::snprintf(line, sizeof(line), "%s segment: %.0f x %.0f x %.0f cm (%zu triangles)",
                step > 0 ? "larger" : "smaller", 100 * next->box.dimensions.x(),
                100 * next->box.dimensions.z(), 100 * next->box.dimensions.y(), next->triangles);
  return line;
}

std::string StudioController::DeleteSelected() {
  const Selection s = document_->selection();
  Annotations a = document_->annotations();
  if (s.kind == ItemKind::kBox)
    a.boxes.erase(a.boxes.begin() + s.index);
  else if (s.kind == ItemKind::kKeypoint)
    a.keypoints.erase(a.keypoints.begin() + s.index);
  else if (s.kind == ItemKind::kRectangle)
    a.rectangles.erase(a.rectangles.begin() + s.index);
  else if (s.kind == ItemKind::kProposal)
    a.proposals.erase(a.proposals.begin() + s.index);
  else
    return "nothing selected";
  if (s.kind == ItemKind::kProposal) {
    // The next proposal stays selected, so Del after Del walks the list.
    const int left = static_cast<int>(a.proposals.size());
    const Selection next =
        left > 0 ? Selection{ItemKind::kProposal, std::min(s.index, left - 1)} : Selection();
    document_->Edit("reject proposal", a, next);
    return "rejected proposal (" + std::to_string(left) + " left)";
  }
  document_->Edit("delete", a, Selection());
  return "deleted";
}

std::string StudioController::DuplicateSelected() {
  const Selection s = document_->selection();
  if (s.kind != ItemKind::kBox) return "select a box to duplicate";
  Annotations a = document_->annotations();
  BoxAnnotation copy = a.boxes[s.index];
  // Offset sideways by the box's width so the copy is visible.
  copy.box.center += copy.box.rotation * Eigen::Vector3d(copy.box.dimensions.x() * 1.2, 0, 0);
  a.boxes.push_back(copy);
  document_->Edit("duplicate box", a, {ItemKind::kBox, static_cast<int>(a.boxes.size()) - 1});
  return "duplicated box " + std::to_string(s.index);
}

std::string StudioController::SetClassOfSelected(int class_id) {
  const Selection s = document_->selection();
  Annotations a = document_->annotations();
  if (s.kind == ItemKind::kProposal) return AcceptSelectedProposal(class_id);
  if (s.kind == ItemKind::kBox && RefitWithClass(s.index, class_id))
    return "class " + document_->ClassName(class_id) + ", fitted to its size";
  if (s.kind == ItemKind::kBox)
    a.boxes[s.index].class_id = class_id;
  else if (s.kind == ItemKind::kKeypoint)
    a.keypoints[s.index].class_id = class_id;
  else if (s.kind == ItemKind::kRectangle)
    a.rectangles[s.index].class_id = class_id;
  else {
    document_->SetCurrentClass(class_id);
    return "class " + document_->ClassName(class_id) + " for new items";
  }
  document_->Edit("set class", a, s);
  return "class " + document_->ClassName(class_id);
}

std::string StudioController::CycleProposal(int step) {
  const int n = static_cast<int>(document_->annotations().proposals.size());
  if (n == 0) return "no proposals (run `scenelabel propose`)";
  const Selection s = document_->selection();
  int index = 0;
  if (s.kind == ItemKind::kProposal) {
    index = ((s.index + step) % n + n) % n;
  } else if (proposal_cursor_ >= 0) {
    // After an accept: the proposal that followed the accepted one (it took its place), or the
    // one before it.
    index = ((proposal_cursor_ + (step > 0 ? 0 : -1)) % n + n) % n;
  } else {
    index = step > 0 ? 0 : n - 1;
  }
  proposal_cursor_ = -1;
  document_->Select({ItemKind::kProposal, index});
  const ProposalAnnotation& p = document_->annotations().proposals[index];
  return "proposal " + std::to_string(index + 1) + " of " + std::to_string(n) + ": " +
         document_->ClassName(p.box.class_id) + ", score " + TwoDecimals(p.score);
}

std::string StudioController::AcceptSelectedProposal(std::optional<int> class_id) {
  const Selection s = document_->selection();
  if (s.kind != ItemKind::kProposal) return "select a proposal first (Tab)";
  Annotations a = document_->annotations();
  BoxAnnotation box = a.proposals[s.index].box;
  if (class_id) box.class_id = *class_id;
  a.proposals.erase(a.proposals.begin() + s.index);
  a.boxes.push_back(box);
  proposal_cursor_ = s.index;
  document_->Edit("accept proposal", a, {ItemKind::kBox, static_cast<int>(a.boxes.size()) - 1});
  return "accepted proposal as " + document_->ClassName(box.class_id);
}

std::string StudioController::AcceptProposalsAbove(double score) {
  Annotations a = document_->annotations();
  std::vector<ProposalAnnotation> rest;
  int accepted = 0;
  for (const ProposalAnnotation& p : a.proposals) {
    if (p.score >= score) {
      a.boxes.push_back(p.box);
      ++accepted;
    } else {
      rest.push_back(p);
    }
  }
  if (accepted == 0) return "no proposal scores " + TwoDecimals(score) + " or more";
  a.proposals = std::move(rest);
  document_->Edit("accept proposals", a, Selection());
  return "accepted " + std::to_string(accepted) + " proposals";
}

void StudioController::SetBox(int index, const OrientedBox& box, const std::string& what) {
  Annotations a = document_->annotations();
  if (index < 0 || index >= static_cast<int>(a.boxes.size())) return;
  a.boxes[index].box = box;
  document_->Edit(what, a, {ItemKind::kBox, index});
}

namespace {

// Where the ray meets the plane through `point` with normal `normal`.
std::optional<Eigen::Vector3d> OnPlane(const ViewRay& ray, const Eigen::Vector3d& point,
                                       const Eigen::Vector3d& normal) {
  const double d = ray.direction.dot(normal);
  if (std::abs(d) < 1e-6) return std::nullopt;
  const double t = (point - ray.origin).dot(normal) / d;
  if (t <= 0) return std::nullopt;
  return ray.origin + t * ray.direction;
}

}  // namespace

bool StudioController::BeginDrag(const ViewRay& ray, DragMode mode) {
  const Selection s = document_->selection();
  if (s.kind != ItemKind::kBox) return false;
  const OrientedBox& box = document_->annotations().boxes[s.index].box;
  const std::optional<double> t = RayBoxDistance(ray, box);
  if (!t) return false;
  drag_index_ = s.index;
  drag_mode_ = mode;
  drag_start_ = drag_box_ = box;
  drag_grab_ = ray.origin + *t * ray.direction;
  // The grabbed face: the box axis along which the grab point is furthest out, relative to size.
  const Eigen::Vector3d local = box.rotation.conjugate() * (drag_grab_ - box.center);
  drag_axis_ = 0;
  double best = -1;
  for (int a = 0; a < 3; ++a) {
    const double r = std::abs(local[a]) / std::max(1e-9, box.dimensions[a] / 2);
    if (r > best) {
      best = r;
      drag_axis_ = a;
    }
  }
  drag_sign_ = local[drag_axis_] >= 0 ? 1.0 : -1.0;
  return true;
}

void StudioController::UpdateDrag(const ViewRay& ray) {
  if (drag_index_ < 0) return;
  drag_box_ = drag_start_;
  if (drag_mode_ == DragMode::kResize) {
    // The face moves along its normal: the closest point of the ray to the line through the grab.
    const Eigen::Vector3d n = drag_start_.rotation * Eigen::Vector3d::Unit(drag_axis_) * drag_sign_;
    const Eigen::Vector3d w = ray.origin - drag_grab_;
    const double b = n.dot(ray.direction), d = n.dot(w), e = ray.direction.dot(w);
    const double denom = 1 - b * b;
    if (denom < 1e-6) return;
    const double along = (d - b * e) / denom;  // signed travel of the face
    const double size = std::max(0.01, drag_start_.dimensions[drag_axis_] + along);
    const double grown = size - drag_start_.dimensions[drag_axis_];
    drag_box_.dimensions[drag_axis_] = size;
    drag_box_.center = drag_start_.center + n * (grown / 2);  // the opposite face stays
    return;
  }
  const std::optional<Eigen::Vector3d> p = OnPlane(ray, drag_grab_, up_);
  if (!p) return;
  if (drag_mode_ == DragMode::kMove) {
    Eigen::Vector3d delta = *p - drag_grab_;
    delta -= delta.dot(up_) * up_;
    drag_box_.center = drag_start_.center + delta;
  } else {
    Eigen::Vector3d a = drag_grab_ - drag_start_.center, b = *p - drag_start_.center;
    a -= a.dot(up_) * up_;
    b -= b.dot(up_) * up_;
    if (a.norm() < 1e-6 || b.norm() < 1e-6) return;
    const double angle = std::atan2(a.cross(b).dot(up_), a.dot(b));
    drag_box_.rotation =
        (Eigen::Quaterniond(Eigen::AngleAxisd(angle, up_)) * drag_start_.rotation).normalized();
  }
}

void StudioController::EndDrag() {
  if (drag_index_ < 0) return;
  const int index = drag_index_;
  drag_index_ = -1;
  const bool changed = !drag_box_.center.isApprox(drag_start_.center) ||
                       !drag_box_.dimensions.isApprox(drag_start_.dimensions) ||
                       drag_box_.rotation.angularDistance(drag_start_.rotation) > 1e-9;
  if (!changed) return;
  const char* what = drag_mode_ == DragMode::kMove     ? "move box"
                     : drag_mode_ == DragMode::kRotate ? "rotate box"
                                                       : "resize box";
  SetBox(index, drag_box_, what);
}

}  // namespace scenelabel
