#include "scenelabel/export/export.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "scenelabel/export/exporter.h"
#include "scenelabel/export/registry.h"
#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/progress.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

void ExportOptions::Validate() const {
  FindExportFormat(format);
  if (out.empty()) throw OptionError("out", "an output folder");
  if (every < 1) throw OptionError("every", "an integer >= 1");
  if (!(val_fraction >= 0 && val_fraction <= 1))
    throw OptionError("val_fraction", "a number in 0..1");
  if (!(min_visible_fraction >= 0 && min_visible_fraction <= 1))
    throw OptionError("min_visible_fraction", "a number in 0..1");
  if (!val_scenes.empty() && val_fraction > 0)
    throw OptionError("val_scenes", "either val scenes or a val fraction, not both");
}

const LabelInstance* ExportScene::Instance(int instance) const {
  for (const LabelInstance& i : instances)
    if (i.value == instance + 1) return &i;
  return nullptr;
}

const ExportClass* ExportDataset::FindClass(int class_id) const {
  for (const ExportClass& c : classes)
    if (c.class_id == class_id) return &c;
  return nullptr;
}

const ExportClass& ExportDataset::Class(int class_id) const {
  const ExportClass* c = FindClass(class_id);
  SL_CHECK(c != nullptr);
  return *c;
}

std::vector<int> AllObjects(const ExportFrame& frame) {
  std::vector<int> all(frame.objects.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return all;
}

namespace {

void CheckOutputFolder(const ExportOptions& options) {
  if (fs::exists(options.out) && !fs::is_directory(options.out))
    throw InputError(options.out.string(), "", "expected an output folder, got a file");
  if (fs::exists(options.out) && !fs::is_empty(options.out) && !options.overwrite)
    throw InputError(options.out.string(), "", "is not empty (use --overwrite to replace it)");
}

// The split of each scene: --val by name, else the last val_fraction of them.
std::vector<std::string> AssignSplits(const std::vector<fs::path>& roots, const fs::path& dataset,
                                      const ExportOptions& options) {
  const std::set<std::string> val(options.val_scenes.begin(), options.val_scenes.end());
  for (const std::string& v : options.val_scenes) {
    bool found = false;
    for (const fs::path& r : roots) found = found || SceneLayout(r).Name() == v;
    if (!found)
      throw OptionError("val_scenes",
                        "scene folder names of " + dataset.string() + ", got '" + v + "'");
  }
  int num_val = 0;
  if (options.val_fraction > 0) {
    num_val = static_cast<int>(std::lround(options.val_fraction * roots.size()));
    num_val = std::clamp(num_val, 1, static_cast<int>(roots.size()));
  }
  std::vector<std::string> splits;
  for (size_t s = 0; s < roots.size(); ++s) {
    const bool is_val = val.count(SceneLayout(roots[s]).Name()) ||
                        static_cast<int>(s) >= static_cast<int>(roots.size()) - num_val;
    splits.push_back(is_val ? "val" : "train");
  }
  return splits;
}

ExportScene ReadExportScene(const fs::path& root, const ExportOptions& options) {
  ExportScene scene;
  scene.layout = SceneLayout(root);
  scene.name = scene.layout.Name();
  const LabelsLayout labels = scene.layout.Labels();
  scene.instances = ReadInstancesJson(labels.InstancesJson());
  scene.intrinsics = ReadCameraIntrinsics(scene.layout.Intrinsics());
  scene.has_color = fs::is_directory(scene.layout.ColorDir());
  scene.dropped = ReadDroppedFrames(labels.Report());
  const std::vector<LabelledFrame> frames = LabelledFrames(labels.root);
  for (size_t j = 0; j < frames.size(); j += options.every) scene.frames.push_back(frames[j]);
  return scene;
}

// The dataset's scenes, or those options.scenes names.
std::vector<fs::path> ChosenScenes(const fs::path& dataset, const ExportOptions& options) {
  std::vector<fs::path> all = ScenesIn(dataset);
  if (options.scenes.empty()) return all;
  std::vector<fs::path> chosen;
  for (const std::string& name : options.scenes) {
    bool found = false;
    for (const fs::path& r : all) {
      if (SceneLayout(r).Name() != name) continue;
      chosen.push_back(r);
      found = true;
    }
    if (!found)
      throw OptionError("scenes",
                        "scene folder names of " + dataset.string() + ", got '" + name + "'");
  }
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  return chosen;
}

std::vector<ExportScene> ReadExportScenes(const fs::path& dataset, const ExportOptions& options) {
  const std::vector<fs::path> roots = ChosenScenes(dataset, options);
  const std::vector<std::string> splits = AssignSplits(roots, dataset, options);
  std::vector<ExportScene> scenes;
  for (size_t s = 0; s < roots.size(); ++s) {
    scenes.push_back(ReadExportScene(roots[s], options));
    scenes.back().split = splits[s];
    scenes.back().index = static_cast<int>(s);
  }
  return scenes;
}

// The classes of metadata.json (of the first scene that has one), plus any other class id the
// labels use, with their keypoint counts.
std::vector<ExportClass> CollectClasses(const std::vector<ExportScene>& scenes) {
  std::map<int, ExportClass> classes;
  for (const ExportScene& s : scenes) {
    const fs::path metadata = s.layout.FindMetadata();
    if (metadata.empty()) continue;
    for (const ClassInfo& c : ReadMetadata(metadata).classes)
      classes[c.class_id] = {c.class_id, c.name, 0, 0};
    break;
  }
  for (const ExportScene& s : scenes) {
    for (const LabelInstance& i : s.instances) {
      ExportClass& c = classes[i.class_id];
      c.class_id = i.class_id;
      if (c.name.empty())
        c.name = i.class_name.empty() ? "class_" + std::to_string(i.class_id) : i.class_name;
      c.num_keypoints = std::max(c.num_keypoints, static_cast<int>(i.keypoints.size()));
    }
  }
  std::vector<ExportClass> out;
  for (auto& [id, c] : classes) {
    c.index = static_cast<int>(out.size());
    out.push_back(c);
  }
  return out;
}

// The keypoints of one object: its instance's keypoints, in order, padded to its class's count.
void FillKeypoints(const ExportScene& scene, const ExportClass& c,
                   const std::map<int, KeypointRow>& keypoints, ExportObject* o) {
  const LabelInstance* inst = scene.Instance(o->instance);
  for (int k = 0; k < c.num_keypoints; ++k) {
    double x = 0, y = 0, v = 0;
    if (inst && k < static_cast<int>(inst->keypoints.size())) {
      const auto kp = keypoints.find(inst->keypoints[k]);
      if (kp != keypoints.end()) {
        x = kp->second.pixel.x();
        y = kp->second.pixel.y();
        v = kp->second.visible ? 2 : 1;
        ++o->num_keypoints;
      }
    }
    o->keypoints.insert(o->keypoints.end(), {x, y, v});
  }
}

// One frame's objects from its label files; objects below the visible fraction are counted in
// *skipped and left out.
ExportFrame ReadExportFrame(const ExportScene& scene, const LabelledFrame& frame,
                            const ExportDataset& dataset, const ExportOptions& options,
                            long long* skipped) {
  const LabelsLayout labels = scene.layout.Labels();
  const int w = scene.intrinsics.color.width, h = scene.intrinsics.color.height;
  ExportFrame out;
  out.frame = frame;
  if (scene.has_color) out.color = scene.layout.ColorPath(frame.stem);
  const cv::Mat instance = ReadDepthPng(labels.InstancePng(frame.stem), w, h);
  std::map<int, Bbox3dRow> boxes3d;
  for (const Bbox3dRow& r : ReadBbox3dCsv(labels.Bbox3dCsv(frame.stem))) boxes3d[r.instance] = r;
  std::map<int, KeypointRow> keypoints;
  if (fs::exists(labels.KeypointsCsv(frame.stem)))
    for (const KeypointRow& r : ReadKeypointsCsv(labels.KeypointsCsv(frame.stem)))
      keypoints[r.index] = r;
  for (const Bbox2dRow& row : ReadBbox2dCsv(labels.Bbox2dCsv(frame.stem))) {
    if (row.visible_fraction < options.min_visible_fraction) {
      ++*skipped;
      continue;
    }
    if (!dataset.FindClass(row.class_id)) {
      throw InputError(labels.Bbox2dCsv(frame.stem).string(),
                       "instance " + std::to_string(row.instance),
                       "class_id " + std::to_string(row.class_id) +
                           " is in neither instances.json nor metadata.json");
    }
    ExportObject o;
    o.instance = row.instance;
    o.class_id = row.class_id;
    o.box = row.visible;
    o.amodal = row.amodal;
    o.visible_fraction = row.visible_fraction;
    o.truncated = row.truncated;
    o.mask = instance == (row.instance + 1);
    o.mask /= 255;
    o.area = cv::countNonZero(o.mask);
    if (o.area == 0) continue;
    const auto pose = boxes3d.find(row.instance);
    if (pose != boxes3d.end()) {
      o.has_pose = true;
      o.camera_from_box = pose->second.camera_from_box;
      o.dimensions = pose->second.dimensions;
    }
    FillKeypoints(scene, dataset.Class(o.class_id), keypoints, &o);
    out.objects.push_back(std::move(o));
  }
  return out;
}

struct ExportCounts {
  std::map<std::string, std::map<int, long long>> per_split;  // split -> class -> objects
  nlohmann::json skipped_frames = nlohmann::json::array();
};

// Writes one scene: its frames in parallel, then AddFrame in frame order.
void WriteExportScene(const ExportScene& scene, const ExportDataset& dataset,
                      const ExportOptions& options, Exporter* exporter, Progress* progress,
                      ExportResult* result, ExportCounts* counts) {
  for (const DroppedFrame& d : scene.dropped)
    counts->skipped_frames.push_back(
        {{"scene", scene.name}, {"frame", d.frame}, {"reason", d.reason}});
  exporter->BeginScene(scene);
  std::vector<ExportFrame> frames(scene.frames.size());
  std::vector<WrittenFrame> written(scene.frames.size());
  std::vector<long long> skipped(scene.frames.size(), 0);
  tbb::parallel_for(size_t{0}, scene.frames.size(), [&](size_t j) {
    frames[j] = ReadExportFrame(scene, scene.frames[j], dataset, options, &skipped[j]);
    written[j] = exporter->WriteFrame(scene, frames[j]);
    for (ExportObject& o : frames[j].objects) o.mask.release();
    progress->Advance();
  });
  for (size_t j = 0; j < frames.size(); ++j) {
    exporter->AddFrame(scene, frames[j], written[j]);
    ++result->images;
    result->skipped_objects += skipped[j];
    for (int o : written[j].objects) {
      ++counts->per_split[scene.split][frames[j].objects[o].class_id];
      ++result->objects;
    }
  }
  exporter->EndScene(scene);
}

void WriteExportReport(const fs::path& dataset_path, const ExportDataset& dataset,
                       const ExportOptions& options, const ExportCounts& counts,
                       const ExportResult& result) {
  nlohmann::json per_class = nlohmann::json::object();
  for (const ExportClass& c : dataset.classes) {
    nlohmann::json entry = {{"class_id", c.class_id}};
    for (const std::string& split : dataset.splits) {
      const auto s = counts.per_split.find(split);
      const bool any = s != counts.per_split.end() && s->second.count(c.class_id);
      entry[split] = any ? s->second.at(c.class_id) : 0;
    }
    per_class[c.name] = entry;
  }
  nlohmann::json scene_list = nlohmann::json::array();
  for (const ExportScene& s : *dataset.scenes)
    scene_list.push_back({{"name", s.name}, {"split", s.split}, {"frames", s.frames.size()}});
  const nlohmann::json report = {
      {"version", 1},
      {"format", options.format},
      {"source", fs::absolute(dataset_path).lexically_normal().string()},
      {"scenes", scene_list},
      {"images", result.images},
      {"objects", result.objects},
      {"objects_per_class", per_class},
      {"skipped_objects",
       {{"count", result.skipped_objects},
        {"reason", "visible fraction below " + FormatDouble(options.min_visible_fraction)}}},
      {"skipped_frames", counts.skipped_frames},
      {"every", options.every}};
  WriteJsonFile(dataset.root / "export_report.json", report);
}

}  // namespace

ExportResult ExportLabelledDataset(const fs::path& dataset_path, const ExportOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  CheckOutputFolder(options);
  const std::vector<ExportScene> scenes = ReadExportScenes(dataset_path, options);
  std::unique_ptr<Exporter> exporter = FindExportFormat(options.format).make();

  StagedDir staged(options.out, fs::exists(options.out));
  ExportDataset dataset;
  dataset.root = staged.path();
  dataset.out = fs::absolute(options.out).lexically_normal();
  dataset.classes = CollectClasses(scenes);
  dataset.scenes = &scenes;
  std::set<std::string> splits = {"train"};
  for (const ExportScene& s : scenes) splits.insert(s.split);
  dataset.splits.assign(splits.begin(), splits.end());

  ExportResult result;
  result.scenes = static_cast<int>(scenes.size());
  ExportCounts counts;
  long long total_frames = 0;
  for (const ExportScene& s : scenes) total_frames += static_cast<long long>(s.frames.size());
  Progress progress("export", total_frames);
  exporter->Begin(dataset);
  for (const ExportScene& scene : scenes)
    WriteExportScene(scene, dataset, options, exporter.get(), &progress, &result, &counts);
  exporter->Finish();
  progress.Finish();
  result.skipped_frames = static_cast<int>(counts.skipped_frames.size());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WriteExportReport(dataset_path, dataset, options, counts, result);
  staged.Commit();
  return result;
}

}  // namespace scenelabel
