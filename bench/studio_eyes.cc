// The efficiency benchmark's user (issue 12, acceptance 3; bench/studio_efficiency.sh drives the
// real window with what this prints). It plays the annotator's eyes: it knows the scene's true
// boxes and decides, action by action, what a user who can see the objects would do in the
// studio: Tab through the proposals of `scenelabel propose` and accept the good ones (Enter, or a
// digit when the guessed class is wrong), or accept all above the panel's score at once
// (Shift+Enter) and delete the wrong ones; then Shift+click each object still without a box (the
// window pixel whose fit is best, PgUp/PgDn when a larger or smaller segment is better), a digit
// when the box's class is wrong; Ctrl+S, Ctrl+Q. It runs the studio's own core (StudioInput,
// StudioController, ViewCamera, ScenePicker) on exactly the events the window will get, so it
// knows the view after every Tab and what every click fits. Whether a box is good enough is judged
// as `label` will: the surfaces it owns (SurfaceLabelMesh) against those the true boxes own.
//
// Usage: studio_eyes <scene> <actions file> <expected annotations file> [--width W]
//                    [--good IOU] [--fix K,K,...]
// With --fix (a later round: the true boxes K whose labels came out off), it selects each such
// object's box and pushes its faces (Alt+drag) towards the object instead.
// The actions file has one user action per line: `key <xdotool key>`, `click X Y`,
// `shiftclick X Y`, `drag X0 Y0 X1 Y1`, `altdrag X0 Y0 X1 Y1` (window pixels). The expected file
// holds the boxes the session must save.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/object_geometry.h"
#include "scenelabel/segment/segment_fit.h"
#include "scenelabel/studio/box_tools.h"
#include "scenelabel/studio/controller.h"
#include "scenelabel/studio/document.h"
#include "scenelabel/studio/scene_fit.h"
#include "scenelabel/studio/studio_input.h"
#include "scenelabel/studio/view_camera.h"
#include "scenelabel/util/text.h"

using namespace scenelabel;
namespace fs = std::filesystem;

namespace {

// The main panel (top left, 300 pixels wide) takes clicks there; the eyes click right of it.
constexpr double kPanelRight = 330;

// What stays the same through a session: the scene, its truth, and how label would own it.
struct World {
  fs::path scene;
  std::unique_ptr<ScenePicker> picker;
  Annotations truth;
  std::vector<double> area;         // per triangle
  std::vector<int32_t> true_owner;  // per triangle, as label owns it with the true boxes
  Eigen::AlignedBox3d bounds;
  std::vector<Rigid3d> cameras;  // trajectory.log, as the studio reads it
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  bool gravity = false;
  int width = 1280, height = 800;
  double good = 0.9;  // owned-surface IoU a box must reach
};

std::vector<int32_t> Owners(const World& w, const Annotations& a) {
  static const SupportSurfaceOptions support;
  return SurfaceLabelMesh(w.picker->mesh(), w.picker->Graph(), &w.picker->Segments(), a, &support,
                          OwnershipOptions())
      .owner;
}

// Per true object, the owned-surface IoU of the box (of `owner`) that overlaps it most.
std::vector<double> OwnedIou(const World& w, const std::vector<int32_t>& owner, int boxes) {
  const int n = static_cast<int>(w.truth.boxes.size());
  std::vector<std::vector<double>> inter(n, std::vector<double>(boxes, 0.0));
  std::vector<double> true_area(n, 0.0), box_area(boxes, 0.0);
  for (size_t t = 0; t < owner.size(); ++t) {
    const int k = w.true_owner[t], j = owner[t];
    if (k >= 0) true_area[k] += w.area[t];
    if (j >= 0) box_area[j] += w.area[t];
    if (k >= 0 && j >= 0) inter[k][j] += w.area[t];
  }
  std::vector<double> iou(n, 0.0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < boxes; ++j) {
      const double u = true_area[k] + box_area[j] - inter[k][j];
      if (u > 0) iou[k] = std::max(iou[k], inter[k][j] / u);
    }
  return iou;
}

// The studio as the user sees it: document, controller, camera, input, and the actions so far.
struct Session {
  const World* world;
  std::unique_ptr<AnnotationDocument> doc;
  std::unique_ptr<StudioController> ctrl;
  ViewCamera camera;
  ViewToggles toggles;
  std::unique_ptr<StudioInput> input;
  std::vector<std::string> actions;
  std::unique_ptr<AnnotationDocument> scratch;  // for trying fits

  explicit Session(const World& w) : world(&w) {
    doc = std::make_unique<AnnotationDocument>(w.scene);
    scratch = std::make_unique<AnnotationDocument>(w.scene);
    ctrl = std::make_unique<StudioController>(doc.get(), w.picker.get(), w.up, w.gravity);
    camera.width = w.width;
    camera.height = w.height;
    camera.SetUp(w.up);
    camera.FitToScene(w.bounds, w.cameras);
    input = std::make_unique<StudioInput>(&camera, ctrl.get(), doc.get(), &toggles);
  }

  void Send(const InputEvent& e) {
    if (input->Handle(e).fit_view) camera.FitToScene(world->bounds, world->cameras);
  }
  void Press(Key key, const std::string& xdo, KeyMods mods = {}) {
    InputEvent e;
    e.key = key;
    e.mods = mods;
    Send(e);
    actions.push_back("key " + xdo);
  }
  void Digit(int d) { Press(static_cast<Key>(static_cast<int>(Key::k0) + d), std::to_string(d)); }
  // A left drag from one window pixel to another with `mods` held, as the window gets it.
  void Gesture(const Eigen::Vector2d& from, const Eigen::Vector2d& to, KeyMods mods) {
    InputEvent e;
    e.type = InputEvent::Type::kMove;
    e.x = from.x();
    e.y = from.y();
    Send(e);
    e.mods = mods;
    e.type = InputEvent::Type::kButtonPress;
    Send(e);
    e.type = InputEvent::Type::kMove;
    e.x = to.x();
    e.y = to.y();
    Send(e);
    e.type = InputEvent::Type::kButtonRelease;
    Send(e);
  }
  void Record(const char* what, const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
    char line[96];
    std::snprintf(line, sizeof(line), "%s %.0f %.0f %.0f %.0f", what, from.x(), from.y(), to.x(),
                  to.y());
    actions.push_back(line);
  }
  // A left drag with the box tool: orbits the view.
  void Drag(double x0, double y0, double x1, double y1) {
    Gesture({x0, y0}, {x1, y1}, {});
    Record("drag", {x0, y0}, {x1, y1});
  }
  // An Alt+drag (Ctrl+drag with `turn`) with the select tool on the selected box: pushes the
  // grabbed face (turns the box about up).
  void AltDrag(const Eigen::Vector2d& from, const Eigen::Vector2d& to, bool turn = false) {
    KeyMods mods;
    mods.alt = !turn;
    mods.ctrl = turn;
    Gesture(from, to, mods);
    Record(turn ? "ctrldrag" : "altdrag", from, to);
  }
  void Click(double x, double y, bool shift) {
    InputEvent e;
    e.type = InputEvent::Type::kMove;
    e.x = x;
    e.y = y;
    Send(e);
    e.mods.shift = shift;
    e.type = InputEvent::Type::kButtonPress;
    Send(e);
    e.type = InputEvent::Type::kButtonRelease;
    Send(e);
    char line[64];
    std::snprintf(line, sizeof(line), "%s %.0f %.0f", shift ? "shiftclick" : "click", x, y);
    actions.push_back(line);
  }
};

bool InWindow(const World& w, const Eigen::Vector2d& p) {
  return p.x() >= kPanelRight && p.x() < w.width - 4 && p.y() >= 4 && p.y() < w.height - 4;
}

// Window pixels (whole numbers) over the projection of a box, nearest its centre first.
std::vector<Eigen::Vector2d> PixelsOver(const World& w, const ViewCamera& camera,
                                        const OrientedBox& box, int max_pixels) {
  Eigen::AlignedBox2d bb;
  for (const Eigen::Vector3d& c : box.Corners()) {
    Eigen::Vector2d p;
    if (!camera.ProjectToWindow(c, &p)) return {};
    bb.extend(p);
  }
  Eigen::Vector2d centre;
  if (!camera.ProjectToWindow(box.center, &centre)) return {};
  const double step = std::max(2.0, std::sqrt(bb.sizes().prod() / std::max(1, max_pixels)));
  std::vector<Eigen::Vector2d> out;
  for (double y = std::floor(bb.min().y()); y <= bb.max().y(); y += step)
    for (double x = std::floor(bb.min().x()); x <= bb.max().x(); x += step) {
      const Eigen::Vector2d p(std::round(x), std::round(y));
      if (InWindow(w, p)) out.push_back(p);
    }
  std::sort(out.begin(), out.end(), [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - centre).squaredNorm() < (b - centre).squaredNorm();
  });
  return out;
}

// Whether a surface point is on object k: in its true box and in no smaller true box.
bool OnObject(const World& w, int k, const Eigen::Vector3d& p) {
  const OrientedBox& t = w.truth.boxes[k].box;
  if (!t.Contains(p, 0.01)) return false;
  for (size_t o = 0; o < w.truth.boxes.size(); ++o)
    if (static_cast<int>(o) != k && w.truth.boxes[o].box.Volume() < t.Volume() &&
        w.truth.boxes[o].box.Contains(p))
      return false;
  return true;
}

// The boxes the user will have at the end: those placed, and the true boxes of the objects not
// done yet (what their fits should come close to), for judging one box among the others.
Annotations WithStandIns(const World& w, const Annotations& placed, const std::set<int>& todo) {
  Annotations a = placed;
  for (int k : todo) a.boxes.push_back(w.truth.boxes[k]);
  return a;
}

// A fit the user can make from the current view: the pixel, the walk steps after it (PgUp +1,
// PgDn -1 each), and how good the box is.
struct FitPlan {
  Eigen::Vector2d pixel;
  std::vector<int> walk;
  bool digit = false;  // the class digit after the Shift+click
  OrientedBox box;
  double iou = -1;  // owned-surface IoU
  size_t Actions() const { return 1 + digit + walk.size(); }
};

// Replays a fit on a scratch copy of the session's document: the Shift+click, the class digit when
// the box's class is not `class_id` (*digit; it fits the box again with that class's size), the
// walk. The box it gives.
std::optional<OrientedBox> TryFit(const Session& s, const ViewRay& ray, int class_id,
                                  const std::vector<int>& walk, bool* digit = nullptr) {
  AnnotationDocument& scratch = *s.scratch;
  scratch.Edit("sync", s.doc->annotations(), Selection());
  scratch.SetCurrentClass(s.doc->current_class());
  StudioController c(&scratch, s.world->picker.get(), s.ctrl->up(), s.world->gravity);
  c.SetTool(Tool::kBox);
  const size_t before = scratch.annotations().boxes.size();
  c.Click(ray, true);
  if (scratch.annotations().boxes.size() == before) return std::nullopt;
  const bool wrong = scratch.annotations().boxes.back().class_id != class_id;
  if (wrong) c.SetClassOfSelected(class_id);
  if (digit) *digit = wrong;
  for (int step : walk) c.WalkFit(step);
  return scratch.annotations().boxes.back().box;
}

std::optional<FitPlan> PlanFit(const Session& s, int k, const std::set<int>& todo) {
  const World& w = *s.world;
  const OrientedBox& truth = w.truth.boxes[k].box;
  struct Candidate {
    Eigen::Vector2d pixel;
    double iou3d;
  };
  std::vector<Candidate> candidates;
  std::set<std::pair<long, long>> seen_boxes;
  int pixels = 0, hits = 0, on = 0;
  for (const Eigen::Vector2d& p : PixelsOver(w, s.camera, truth, 160)) {
    ++pixels;
    const ViewRay ray = s.camera.PixelRay(p.x(), p.y());
    const auto hit = w.picker->Pick(ray);
    hits += hit.has_value();
    if (!hit || !OnObject(w, k, hit->point)) continue;
    ++on;
    const auto box = TryFit(s, ray, w.truth.boxes[k].class_id, {});
    if (!box) continue;
    // One candidate per distinct box.
    const auto key =
        std::make_pair(std::lround(box->center.x() * 1e4), std::lround(box->Volume() * 1e7));
    if (!seen_boxes.insert(key).second) continue;
    candidates.push_back({p, BoxIou3d(*box, truth)});
  }
  if (candidates.empty()) {
    std::fprintf(stderr,
                 "  object %d: no pixel of the view fits it (%d pixels, %d hits, %d on it)\n", k,
                 pixels, hits, on);
    return std::nullopt;
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.iou3d > b.iou3d; });
  candidates.resize(std::min<size_t>(candidates.size(), 4));
  std::set<int> others = todo;
  others.erase(k);
  const Annotations rest = WithStandIns(w, s.doc->annotations(), others);
  std::optional<FitPlan> best;
  const std::vector<std::vector<int>> walks = {{}, {1}, {-1}, {1, 1}, {-1, -1}};
  for (const Candidate& c : candidates) {
    const ViewRay ray = s.camera.PixelRay(c.pixel.x(), c.pixel.y());
    std::set<std::pair<long, long>> tried;
    for (const std::vector<int>& walk : walks) {
      bool digit = false;
      const auto box = TryFit(s, ray, w.truth.boxes[k].class_id, walk, &digit);
      if (!box) continue;
      const auto key =
          std::make_pair(std::lround(box->center.x() * 1e4), std::lround(box->Volume() * 1e7));
      if (!tried.insert(key).second) continue;
      Annotations a = rest;
      BoxAnnotation b;
      b.box = *box;
      a.boxes.push_back(b);
      const double iou = OwnedIou(w, Owners(w, a), static_cast<int>(a.boxes.size()))[k];
      FitPlan plan{c.pixel, walk, digit, *box, iou};
      const bool good = iou >= w.good, best_good = best && best->iou >= w.good;
      if (!best || (good && !best_good) ||
          (good == best_good && (good ? plan.Actions() < best->Actions() ||
                                            (plan.Actions() == best->Actions() && iou > best->iou)
                                      : iou > best->iou)))
        best = plan;
    }
  }
  return best;
}

// The fit from the current view, else from the first of a few orbits (one drag each) that sees
// the object. *orbit: the drag's pixels (zero when none is needed).
std::optional<FitPlan> PlanFitFromSomeView(Session* s, int k, const std::set<int>& todo,
                                           Eigen::Vector4d* orbit) {
  orbit->setZero();
  if (auto plan = PlanFit(*s, k, todo)) return plan;
  const ViewCamera start = s->camera;
  const double x0 = 0.5 * (kPanelRight + s->world->width), y0 = 0.5 * s->world->height;
  for (double dy : {0.0, 100.0})
    for (double dx : {200.0, -200.0, 400.0, -400.0}) {
      s->camera = start;
      s->camera.Orbit(dx, dy);
      auto plan = PlanFit(*s, k, todo);
      s->camera = start;
      if (!plan) continue;
      *orbit = Eigen::Vector4d(x0, y0, x0 + dx, y0 + dy);
      return plan;
    }
  return std::nullopt;
}

constexpr double kLooksLikeItsBox = 0.5;

// Proposal i's true object (3D IoU >= 0.25, the best), or -1.
int ProposalObject(const World& w, const ProposalAnnotation& p) {
  int best = -1;
  double best_iou = 0.25;
  for (size_t k = 0; k < w.truth.boxes.size(); ++k) {
    const double iou = BoxIou3d(p.box.box, w.truth.boxes[k].box);
    if (iou > best_iou) {
      best_iou = iou;
      best = static_cast<int>(k);
    }
  }
  return best;
}

// Which proposals the user wants: per true object the best-matching proposal, kept when it looks
// like the object's box (3D IoU at least kLooksLikeItsBox: a box around two objects does not,
// whatever the surfaces it would own) and the surfaces it would own (among the other wanted
// proposals and the true boxes of the rest) are good. Returns, per proposal, its object or -1; the
// best proposals that are not good enough go into *weak.
struct WeakProposal {
  int object, proposal;
  double iou;
};
std::vector<int> WantedProposals(const World& w, const Annotations& start,
                                 std::vector<WeakProposal>* weak) {
  const auto& props = start.proposals;
  std::vector<int> object(props.size(), -1);
  std::vector<double> best(w.truth.boxes.size(), 0.0);
  std::vector<int> best_p(w.truth.boxes.size(), -1);
  for (size_t i = 0; i < props.size(); ++i) {
    const int k = ProposalObject(w, props[i]);
    if (k < 0) continue;
    const double iou = BoxIou3d(props[i].box.box, w.truth.boxes[k].box);
    if (iou > best[k]) {
      best[k] = iou;
      best_p[k] = static_cast<int>(i);
    }
  }
  Annotations a = start;
  a.boxes.clear();
  std::vector<int> box_object;
  for (size_t k = 0; k < w.truth.boxes.size(); ++k) {
    BoxAnnotation b = best_p[k] >= 0 ? props[best_p[k]].box : w.truth.boxes[k];
    a.boxes.push_back(b);
  }
  const std::vector<int32_t> owner = Owners(w, a);
  const std::vector<double> iou = OwnedIou(w, owner, static_cast<int>(a.boxes.size()));
  for (size_t k = 0; k < w.truth.boxes.size(); ++k) {
    if (best_p[k] < 0) continue;
    std::fprintf(stderr, "  object %zu (class %d): proposal %d, 3D IoU %.2f, owned IoU %.3f\n", k,
                 w.truth.boxes[k].class_id, best_p[k], best[k], iou[k]);
    if (iou[k] >= w.good && best[k] >= kLooksLikeItsBox)
      object[best_p[k]] = static_cast<int>(k);
    else if (weak && best[k] >= kLooksLikeItsBox)
      weak->push_back({static_cast<int>(k), best_p[k], iou[k]});
  }
  return object;
}

// Tab through the proposals (forward), accepting the wanted ones: Enter, or the object's class
// digit when the guess is wrong. Returns the objects done.
std::set<int> TabThrough(Session* s, const std::vector<int>& wanted) {
  std::set<int> done;
  int remaining =
      static_cast<int>(std::count_if(wanted.begin(), wanted.end(), [](int k) { return k >= 0; }));
  // The proposals shift down as they are accepted; track them by their boxes.
  std::vector<OrientedBox> wanted_boxes;
  std::vector<int> wanted_object;
  const auto& props = s->doc->annotations().proposals;
  for (size_t i = 0; i < props.size(); ++i)
    if (wanted[i] >= 0) {
      wanted_boxes.push_back(props[i].box.box);
      wanted_object.push_back(wanted[i]);
    }
  int guard = 0;
  while (remaining > 0 && guard++ < 200) {
    s->Press(Key::kTab, "Tab");
    const Selection sel = s->doc->selection();
    if (sel.kind != ItemKind::kProposal) break;
    const ProposalAnnotation p = s->doc->annotations().proposals[sel.index];
    for (size_t j = 0; j < wanted_boxes.size(); ++j) {
      if ((wanted_boxes[j].center - p.box.box.center).norm() > 1e-9) continue;
      const int k = wanted_object[j];
      const int cls = s->world->truth.boxes[k].class_id;
      if (p.box.class_id == cls)
        s->Press(Key::kEnter, "Return");
      else
        s->Digit(cls);
      done.insert(k);
      --remaining;
      wanted_boxes[j].center.setConstant(1e9);
      break;
    }
  }
  return done;
}

// The nearest pixel over box `index` where a select-tool click picks it (tried on the scratch
// document).
std::optional<Eigen::Vector2d> SelectPixel(const Session& s, int index) {
  AnnotationDocument& scratch = *s.scratch;
  StudioController c(&scratch, s.world->picker.get(), s.ctrl->up(), s.world->gravity);
  c.SetTool(Tool::kSelect);
  const auto& boxes = s.doc->annotations().boxes;
  for (const Eigen::Vector2d& p : PixelsOver(*s.world, s.camera, boxes[index].box, 400)) {
    scratch.Edit("sync", s.doc->annotations(), Selection());
    c.Click(s.camera.PixelRay(p.x(), p.y()), false);
    if (scratch.selection() == Selection{ItemKind::kBox, index}) return p;
  }
  return std::nullopt;
}

// Shift+Enter (all proposals at or above the panel's score), then the select tool: a click and
// Del on each accepted box that is not wanted, a click and the digit on each wanted one of the
// wrong class. Then Tab through what is left for wanted proposals below the score.
std::set<int> AcceptAllThenFix(Session* s, const std::vector<int>& wanted) {
  const Annotations start = s->doc->annotations();
  KeyMods shift;
  shift.shift = true;
  s->Press(Key::kEnter, "shift+Return", shift);
  std::set<int> done;
  std::vector<int> rest_wanted;
  std::vector<std::pair<int, int>> fixes;  // (box index, class or -1 to delete)
  int accepted = 0;
  for (size_t i = 0; i < start.proposals.size(); ++i) {
    if (start.proposals[i].score < s->toggles.accept_score) {
      rest_wanted.push_back(wanted[i]);
      continue;
    }
    const int box = static_cast<int>(start.boxes.size()) + accepted++;
    const int k = wanted[i];
    if (k < 0) {
      fixes.emplace_back(box, -1);
    } else {
      done.insert(k);
      const int cls = s->world->truth.boxes[k].class_id;
      if (start.proposals[i].box.class_id != cls) fixes.emplace_back(box, cls);
    }
  }
  if (!fixes.empty()) {
    s->Press(Key::kV, "v");
    // Deleting shifts the later boxes down: fix from the last.
    std::sort(fixes.rbegin(), fixes.rend());
    for (const auto& [box, cls] : fixes) {
      const auto pixel = SelectPixel(*s, box);
      if (!pixel) continue;  // out of view: left as it is (the labels will show it)
      s->Click(pixel->x(), pixel->y(), false);
      if (cls < 0)
        s->Press(Key::kDelete, "Delete");
      else
        s->Digit(cls);
    }
    s->Press(Key::kB, "b");
  }
  const std::set<int> tabbed = TabThrough(s, rest_wanted);
  done.insert(tabbed.begin(), tabbed.end());
  return done;
}

// Shift+click every object not done (the class for new items is automatic), a digit when the
// class it takes is wrong (the box is fitted again with the right class's size), the walk.
void FitTheRest(Session* s, std::set<int> todo) {
  const World& w = *s->world;
  bool refitted_view = false;
  while (!todo.empty()) {
    const int k = *todo.begin();
    Eigen::Vector4d orbit;
    const auto plan = PlanFitFromSomeView(s, k, todo, &orbit);
    if (!plan) {
      if (!refitted_view) {  // out of view: F fits the whole scene
        s->Press(Key::kF, "f");
        refitted_view = true;
        continue;
      }
      std::fprintf(stderr, "  object %d (class %d): no pixel sees it, left\n", k,
                   w.truth.boxes[k].class_id);
      todo.erase(k);
      continue;
    }
    std::fprintf(stderr, "  object %d (class %d): fit, %s%zu walk steps, owned IoU %.3f\n", k,
                 w.truth.boxes[k].class_id, plan->digit ? "digit, " : "", plan->walk.size(),
                 plan->iou);
    if (!orbit.isZero()) s->Drag(orbit[0], orbit[1], orbit[2], orbit[3]);
    s->Click(plan->pixel.x(), plan->pixel.y(), true);
    const int cls = w.truth.boxes[k].class_id;
    if (s->doc->annotations().boxes.back().class_id != cls) s->Digit(cls);
    for (int step : plan->walk)
      s->Press(step > 0 ? Key::kPageUp : Key::kPageDown, step > 0 ? "Prior" : "Next");
    todo.erase(k);
  }
}

// Where a ray enters a box: the face (box axis, side) and the point; empty when it misses.
struct FaceHit {
  int axis = 0;
  double sign = 1;
  Eigen::Vector3d point;
};
std::optional<FaceHit> EnterBox(const ViewRay& ray, const OrientedBox& box) {
  const Eigen::Matrix3d r = box.rotation.toRotationMatrix();
  const Eigen::Vector3d o = r.transpose() * (ray.origin - box.center);
  const Eigen::Vector3d d = r.transpose() * ray.direction;
  double t_in = -1e18, t_out = 1e18;
  FaceHit hit;
  for (int a = 0; a < 3; ++a) {
    const double h = box.dimensions[a] / 2;
    if (std::abs(d[a]) < 1e-12) {
      if (std::abs(o[a]) > h) return std::nullopt;
      continue;
    }
    double t0 = (-h - o[a]) / d[a], t1 = (h - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_in) {
      t_in = t0;
      hit.axis = a;
      hit.sign = d[a] > 0 ? -1.0 : 1.0;
    }
    t_out = std::min(t_out, t1);
  }
  if (t_in > t_out || t_in <= 0) return std::nullopt;
  hit.point = ray.origin + t_in * ray.direction;
  return hit;
}

// Box `box` with its face (axis, sign) moved out by `delta` metres (the opposite face stays).
OrientedBox PushFace(OrientedBox box, int axis, double sign, double delta) {
  const double size = std::max(0.01, box.dimensions[axis] + delta);
  const Eigen::Vector3d n = box.rotation * Eigen::Vector3d::Unit(axis) * sign;
  box.center += n * ((size - box.dimensions[axis]) / 2);
  box.dimensions[axis] = size;
  return box;
}

// How far face (axis, sign) of `box` must move out to reach the true box's extent along it.
double FaceDelta(const OrientedBox& box, const OrientedBox& truth, int axis, double sign) {
  const Eigen::Matrix3d r = box.rotation.toRotationMatrix();
  double reach = -1e18;
  for (const Eigen::Vector3d& c : truth.Corners())
    reach = std::max(reach, sign * (r.transpose() * (c - box.center))[axis]);
  return reach - box.dimensions[axis] / 2;
}

// A Ctrl+drag that turns `box` about up to the yaw (in 2-degree steps, within 45) with the best 3D
// IoU with `truth`, when that gains more than `gain`: the pixels from and to.
std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> TurnTowards(const Session& s,
                                                                       const OrientedBox& box,
                                                                       const OrientedBox& truth,
                                                                       double now, double gain) {
  const Eigen::Vector3d up = s.ctrl->up();
  double best_angle = 0;
  for (int deg = -45; deg <= 45; deg += 2) {
    OrientedBox turned = box;
    const double a = deg * M_PI / 180;
    turned.rotation = (Eigen::Quaterniond(Eigen::AngleAxisd(a, up)) * box.rotation).normalized();
    const double g = BoxIou3d(turned, truth) - now;
    if (g > gain) {
      gain = g;
      best_angle = a;
    }
  }
  if (best_angle == 0) return std::nullopt;
  // Grab the box where the ray meets it, away from its centre; the grab point turned about the
  // centre's vertical is where to let go.
  for (const Eigen::Vector2d& p : PixelsOver(*s.world, s.camera, box, 400)) {
    const auto hit = EnterBox(s.camera.PixelRay(p.x(), p.y()), box);
    if (!hit) continue;
    Eigen::Vector3d arm = hit->point - box.center;
    arm -= arm.dot(up) * up;
    if (arm.norm() < 0.6 * box.dimensions.maxCoeff() / 2) continue;
    const Eigen::Vector3d to3 =
        box.center + (hit->point - box.center - arm) + Eigen::AngleAxisd(best_angle, up) * arm;
    Eigen::Vector2d to;
    if (!s.camera.ProjectToWindow(to3, &to)) continue;
    to = to.array().round();
    if (!InWindow(*s.world, to) || (to - p).norm() < 8) continue;
    return std::make_pair(p, to);
  }
  return std::nullopt;
}

// Alt+drags on the selected box `index`, one face each, while one brings its 3D IoU with the
// true box `k` up by at least 0.005 (at most 6): each face the view shows moved to the true
// box's extent, or the box turned about up.
void PushFacesTowards(Session* s, int index, int k) {
  const OrientedBox& truth = s->world->truth.boxes[k].box;
  for (int push = 0; push < 6; ++push) {
    const OrientedBox box = s->doc->annotations().boxes[index].box;
    const double now = BoxIou3d(box, truth);
    double best_gain = 0.005;
    std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> best;
    for (int face = 0; face < 6; ++face) {
      const int axis = face / 2;
      const double sign = face % 2 ? 1.0 : -1.0;
      const double delta = FaceDelta(box, truth, axis, sign);
      const double gain = BoxIou3d(PushFace(box, axis, sign, delta), truth) - now;
      if (gain <= best_gain) continue;
      // A pixel where the ray enters the box through this face, nearest its middle.
      for (const Eigen::Vector2d& p : PixelsOver(*s->world, s->camera, box, 400)) {
        const auto hit = EnterBox(s->camera.PixelRay(p.x(), p.y()), box);
        if (!hit || hit->axis != axis || hit->sign != sign) continue;
        const Eigen::Vector3d n = box.rotation * Eigen::Vector3d::Unit(axis) * sign;
        Eigen::Vector2d to;
        if (!s->camera.ProjectToWindow(hit->point + n * delta, &to)) break;
        to = to.array().round();
        if (!InWindow(*s->world, to) || (to - p).norm() < 4) break;  // not a click
        best_gain = gain;
        best = std::make_pair(p, to);
        break;
      }
    }
    bool turn = false;
    if (auto t = TurnTowards(*s, box, truth, now, best_gain)) {
      best = t;
      turn = true;
    }
    if (!best) return;
    s->AltDrag(best->first, best->second, turn);
    std::fprintf(stderr, "  object %d: a face pushed, 3D IoU %.3f -> %.3f\n", k, now,
                 BoxIou3d(s->doc->annotations().boxes[index].box, truth));
  }
}

// A later round, after `label` showed objects off (their true-box indices): select each one's
// box (the select tool, a click) and push its faces towards the object; Ctrl+S, Ctrl+Q.
std::unique_ptr<Session> FixSession(const World& w, const std::vector<int>& off) {
  auto s = std::make_unique<Session>(w);
  s->Press(Key::kV, "v");
  for (int k : off) {
    const auto& boxes = s->doc->annotations().boxes;
    int index = -1;
    double best = 0.05;
    for (size_t j = 0; j < boxes.size(); ++j) {
      const double iou = BoxIou3d(boxes[j].box, w.truth.boxes[k].box);
      if (iou > best) {
        best = iou;
        index = static_cast<int>(j);
      }
    }
    if (index < 0) {
      std::fprintf(stderr, "  object %d: no box of it\n", k);
      continue;
    }
    const auto pixel = SelectPixel(*s, index);
    if (!pixel) {
      std::fprintf(stderr, "  object %d: its box is out of view\n", k);
      continue;
    }
    s->Click(pixel->x(), pixel->y(), false);
    s->Press(Key::kF, "f");  // the box fills the view: its faces can be grabbed precisely
    PushFacesTowards(s.get(), index, k);
  }
  s->actions.push_back("key ctrl+s");
  s->actions.push_back("key ctrl+q");
  return s;
}

std::unique_ptr<Session> RunSession(const World& w, bool accept_all) {
  auto s = std::make_unique<Session>(w);
  std::vector<WeakProposal> weak;
  std::vector<int> wanted = WantedProposals(w, s->doc->annotations(), &weak);
  // A proposal not good enough is still wanted when a fit from the first view is no better.
  std::set<int> all;
  for (size_t k = 0; k < w.truth.boxes.size(); ++k) all.insert(static_cast<int>(k));
  for (const WeakProposal& p : weak) {
    Eigen::Vector4d orbit;
    const auto plan = PlanFitFromSomeView(s.get(), p.object, all, &orbit);
    std::fprintf(stderr, "  object %d: weak proposal %.3f, fit %.3f\n", p.object, p.iou,
                 plan ? plan->iou : -1.0);
    if (!plan || plan->iou < p.iou) wanted[p.proposal] = p.object;
  }
  const std::set<int> done =
      accept_all ? AcceptAllThenFix(s.get(), wanted) : TabThrough(s.get(), wanted);
  std::set<int> todo;
  for (size_t k = 0; k < w.truth.boxes.size(); ++k)
    if (!done.count(static_cast<int>(k))) todo.insert(static_cast<int>(k));
  FitTheRest(s.get(), todo);
  s->actions.push_back("key ctrl+s");
  s->actions.push_back("key ctrl+q");
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: studio_eyes <scene> <actions out> <expected out> [--width W] "
                 "[--good IOU]\n");
    return 2;
  }
  World w;
  w.scene = argv[1];
  std::vector<int> off;
  for (int a = 4; a + 1 < argc; a += 2) {
    const std::string name = argv[a];
    if (name == "--width") w.width = std::atoi(argv[a + 1]);
    if (name == "--good") w.good = std::atof(argv[a + 1]);
    if (name == "--fix")  // true-box indices, comma-separated
      for (const std::string& f : SplitFields(argv[a + 1], ','))
        off.push_back(std::atoi(f.c_str()));
  }
  w.height = w.width * 5 / 8;
  const SceneLayout layout(w.scene);
  Mesh mesh = ReadMesh(layout.IntegratedMesh());
  if (!mesh.HasNormals()) mesh.ComputeVertexNormals();
  w.bounds.setEmpty();
  for (const Eigen::Vector3f& v : mesh.vertices) w.bounds.extend(v.cast<double>());
  w.picker = std::make_unique<ScenePicker>(std::move(mesh));
  w.picker->Segments();
  w.up = SceneUp(layout, &w.gravity);
  if (fs::exists(layout.TrajectoryLog())) w.cameras = ReadTrajectoryLog(layout.TrajectoryLog());
  w.truth = ReadAnnotations(layout.GroundTruth().Boxes());
  const Mesh& m = w.picker->mesh();
  for (const Eigen::Vector3i& t : m.triangles)
    w.area.push_back(0.5 * (m.vertices[t[1]] - m.vertices[t[0]])
                               .cross(m.vertices[t[2]] - m.vertices[t[0]])
                               .cast<double>()
                               .norm());
  w.true_owner = Owners(w, w.truth);
  std::fprintf(stderr, "studio_eyes: %s, %zu objects\n", w.scene.c_str(), w.truth.boxes.size());
  if (!off.empty()) {
    auto fix = FixSession(w, off);
    const bool edits = std::any_of(fix->actions.begin(), fix->actions.end(), [](const auto& a) {
      return a.rfind("altdrag", 0) == 0 || a.rfind("ctrldrag", 0) == 0;
    });
    std::ofstream actions(argv[2]);
    if (edits)  // else the user sees nothing to do: no round
      for (const std::string& line : fix->actions) actions << line << "\n";
    WriteAnnotations(argv[3], fix->doc->annotations());
    std::printf("%zu %s\n", edits ? fix->actions.size() : 0, edits ? "fix" : "nothing");
    return 0;
  }
  std::fprintf(stderr, " Tab through the proposals:\n");
  auto tab = RunSession(w, false);
  std::fprintf(stderr, " %zu actions. Accept all, then fix:\n", tab->actions.size());
  auto bulk = RunSession(w, true);
  std::fprintf(stderr, " %zu actions\n", bulk->actions.size());
  const Session& best = bulk->actions.size() < tab->actions.size() ? *bulk : *tab;
  std::ofstream actions(argv[2]);
  for (const std::string& line : best.actions) actions << line << "\n";
  WriteAnnotations(argv[3], best.doc->annotations());
  std::printf("%zu %s\n", best.actions.size(), &best == bulk.get() ? "accept-all" : "tab");
  return 0;
}
