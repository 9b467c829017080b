// The studio's open document: a scene's annotations and its dataset's classes, with undo/redo
// for every edit, the selection, atomic saves (the previous file kept as annotations.json.bak)
// and autosave to annotations.autosave.json. No OpenGL here: the studio window is a thin client.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/io/annotations.h"

namespace scenelabel {

enum class ItemKind { kNone, kBox, kKeypoint, kRectangle, kProposal };

struct Selection {
  ItemKind kind = ItemKind::kNone;
  int index = -1;
  bool operator==(const Selection& o) const { return kind == o.kind && index == o.index; }
};

class AnnotationDocument {
 public:
  // Reads <scene>/annotations.json when it exists (both dialects; unknown fields are kept) and
  // the dataset's metadata.json. Throws InputError naming the file when one is malformed.
  explicit AnnotationDocument(const std::filesystem::path& scene);

  const Annotations& annotations() const { return annotations_; }
  const DatasetMetadata& metadata() const { return metadata_; }
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& scene() const { return scene_; }
  std::filesystem::path AutosavePath() const;

  // Every change goes through Edit: the state before is kept for Undo. `what` names the edit.
  void Edit(const std::string& what, const Annotations& after, Selection selection);
  bool CanUndo() const { return !undo_.empty(); }
  bool CanRedo() const { return !redo_.empty(); }
  std::string UndoName() const;
  std::string RedoName() const;
  void Undo();
  void Redo();

  const Selection& selection() const { return selection_; }
  void Select(Selection s);

  // Unsaved changes since the last Save (or load).
  bool dirty() const { return generation_ != saved_generation_; }
  // Changes whenever the annotations do (undo back to a state gives that state's generation
  // again): what views that derive from the annotations compare to know they are stale.
  long long generation() const { return generation_; }
  // Atomic save; the previous file is kept as annotations.json.bak; removes the autosave.
  void Save();
  // Writes the autosave file when there are unsaved changes and `interval_s` has passed since
  // the last one (now_s: a monotonic clock in seconds). Returns whether it wrote.
  bool MaybeAutosave(double now_s, double interval_s = 30.0);
  // An autosave newer than annotations.json (left by a crash): RestoreAutosave loads it as an
  // edit (so it can be undone and must be saved).
  bool HasNewerAutosave() const;
  void RestoreAutosave();
  void DiscardAutosave();

  // The class for new items: kAutoClass (the default when metadata.json lists two or more
  // classes: a Shift+click fit takes the class whose size fits best; other new items the first
  // class), or one the user picked.
  static constexpr int kAutoClass = -1;
  int current_class() const { return current_class_; }
  void SetCurrentClass(int class_id) { current_class_ = class_id; }
  // current_class(), with kAutoClass as the first class (0 without metadata).
  int ClassForNewItems() const;
  Eigen::Vector3d ClassSize(int class_id) const;
  std::string ClassName(int class_id) const;

 private:
  struct Step {
    std::string what;
    Annotations state;
    Selection selection;
    long long generation = 0;  // of `state`; equal generations mean equal content
  };
  // Pops a step from `from`, pushes the current state onto `to`, and makes the step current.
  void Restore(std::vector<Step>* from, std::vector<Step>* to);
  std::filesystem::path scene_, path_;
  Annotations annotations_;
  DatasetMetadata metadata_;
  Selection selection_;
  std::vector<Step> undo_, redo_;
  long long generation_ = 0, saved_generation_ = 0, next_generation_ = 1;
  double last_autosave_s_ = -1e18;
  long long autosaved_generation_ = 0;
  int current_class_ = 0;  // or kAutoClass
};

}  // namespace scenelabel
