#include "scenelabel/studio/document.h"

#include <system_error>

#include "scenelabel/io/json_util.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"

namespace scenelabel {
namespace fs = std::filesystem;

AnnotationDocument::AnnotationDocument(const fs::path& scene)
    : scene_(scene), path_(SceneLayout(scene).Annotations()) {
  if (fs::exists(path_)) annotations_ = ReadAnnotations(path_);
  const fs::path metadata = SceneLayout(scene).FindMetadata();
  if (!metadata.empty()) metadata_ = ReadMetadata(metadata);
  if (!metadata_.classes.empty()) current_class_ = metadata_.classes.front().class_id;
  if (metadata_.classes.size() >= 2) current_class_ = kAutoClass;
}

int AnnotationDocument::ClassForNewItems() const {
  if (current_class_ != kAutoClass) return current_class_;
  return metadata_.classes.empty() ? 0 : metadata_.classes.front().class_id;
}

fs::path AnnotationDocument::AutosavePath() const { return scene_ / "annotations.autosave.json"; }

void AnnotationDocument::Edit(const std::string& what, const Annotations& after,
                              Selection selection) {
  undo_.push_back({what, annotations_, selection_, generation_});
  redo_.clear();
  annotations_ = after;
  selection_ = selection;
  generation_ = next_generation_++;
}

std::string AnnotationDocument::UndoName() const { return undo_.empty() ? "" : undo_.back().what; }
std::string AnnotationDocument::RedoName() const { return redo_.empty() ? "" : redo_.back().what; }

void AnnotationDocument::Restore(std::vector<Step>* from, std::vector<Step>* to) {
  if (from->empty()) return;
  Step step = std::move(from->back());
  from->pop_back();
  to->push_back({step.what, std::move(annotations_), selection_, generation_});
  annotations_ = std::move(step.state);
  selection_ = step.selection;
  generation_ = step.generation;
}

void AnnotationDocument::Undo() { Restore(&undo_, &redo_); }
void AnnotationDocument::Redo() { Restore(&redo_, &undo_); }

void AnnotationDocument::Select(Selection s) {
  const int count =
      s.kind == ItemKind::kBox         ? static_cast<int>(annotations_.boxes.size())
      : s.kind == ItemKind::kKeypoint  ? static_cast<int>(annotations_.keypoints.size())
      : s.kind == ItemKind::kRectangle ? static_cast<int>(annotations_.rectangles.size())
      : s.kind == ItemKind::kProposal  ? static_cast<int>(annotations_.proposals.size())
                                       : 0;
  selection_ = (s.index >= 0 && s.index < count) ? s : Selection();
}

void AnnotationDocument::Save() {
  WriteAnnotations(path_, annotations_);
  saved_generation_ = generation_;
  DiscardAutosave();
}

bool AnnotationDocument::MaybeAutosave(double now_s, double interval_s) {
  if (!dirty() || generation_ == autosaved_generation_ || now_s - last_autosave_s_ < interval_s)
    return false;
  WriteFileAtomic(AutosavePath(), AnnotationsToJson(annotations_).dump(2) + "\n");
  last_autosave_s_ = now_s;
  autosaved_generation_ = generation_;
  return true;
}

bool AnnotationDocument::HasNewerAutosave() const {
  std::error_code ec;
  if (!fs::exists(AutosavePath(), ec)) return false;
  if (!fs::exists(path_, ec)) return true;
  return fs::last_write_time(AutosavePath(), ec) > fs::last_write_time(path_, ec);
}

void AnnotationDocument::RestoreAutosave() {
  const Annotations restored = ReadAnnotations(AutosavePath());
  Edit("restore autosave", restored, Selection());
}

void AnnotationDocument::DiscardAutosave() {
  std::error_code ec;
  fs::remove(AutosavePath(), ec);
}

Eigen::Vector3d AnnotationDocument::ClassSize(int class_id) const {
  const ClassInfo* info = metadata_.Find(class_id);
  return info ? info->size : Eigen::Vector3d(0.2, 0.2, 0.2);
}

std::string AnnotationDocument::ClassName(int class_id) const {
  const ClassInfo* info = metadata_.Find(class_id);
  return info && !info->name.empty() ? info->name : "class " + std::to_string(class_id);
}

}  // namespace scenelabel
