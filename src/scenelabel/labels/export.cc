#include "scenelabel/labels/export.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/coco_rle.h"
#include "scenelabel/labels/label_files.h"
#include "scenelabel/labels/label_scene.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/progress.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

ExportFormat ParseExportFormat(const std::string& name) {
  if (name == "coco") return ExportFormat::kCoco;
  if (name == "yolo") return ExportFormat::kYolo;
  if (name == "yolo-seg") return ExportFormat::kYoloSeg;
  if (name == "bop") return ExportFormat::kBop;
  if (name == "semantic") return ExportFormat::kSemantic;
  throw InputError("--format", "", "expected coco, yolo, yolo-seg, bop or semantic, got '" + name + "'");
}

const char* ExportFormatName(ExportFormat f) {
  switch (f) {
    case ExportFormat::kCoco: return "coco";
    case ExportFormat::kYolo: return "yolo";
    case ExportFormat::kYoloSeg: return "yolo-seg";
    case ExportFormat::kBop: return "bop";
    case ExportFormat::kSemantic: return "semantic";
  }
  return "?";
}

void ExportOptions::Validate() const {
  if (out.empty()) throw InputError("--out", "", "expected an output folder");
  if (every < 1) throw InputError("--every", "", "expected an integer >= 1");
  if (!(val_fraction >= 0 && val_fraction <= 1)) throw InputError("--val-fraction", "", "expected a number in 0..1");
  if (!(min_visible_fraction >= 0 && min_visible_fraction <= 1))
    throw InputError("--min-visible-fraction", "", "expected a number in 0..1");
  if (!val_scenes.empty() && val_fraction > 0)
    throw InputError("--val", "", "expected either --val or --val-fraction, not both");
}

namespace {

struct SceneInput {
  fs::path root;
  std::string name;
  std::string split = "train";
  int bop_id = 0;
  CameraIntrinsics intrinsics;
  bool has_color = true;
  std::map<int, int> class_of_value;  // instance value (k + 1) -> class_id
  Annotations annotations;
  std::vector<std::vector<int>> box_keypoints;  // per box: annotation keypoint indices in it
  std::vector<std::string> stems;               // frames to export
  nlohmann::json skipped = nlohmann::json::array();
};

struct ObjectOut {
  int instance = 0;  // box index
  int class_id = 0;
  long long area = 0;
  PixelBox box, amodal;
  double visible_fraction = 1.0;
  bool truncated = false;
  std::string rle;
  std::vector<std::vector<cv::Point>> contours;
  Rigid3d camera_from_box;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  std::vector<double> keypoints;  // x, y, v per keypoint of the box
  int num_keypoints = 0;
};

struct FrameOut {
  std::string file_name;  // of the image in the export
  std::vector<ObjectOut> objects;
  long long skipped_objects = 0;
  cv::Mat semantic;
  std::vector<cv::Mat> visible_masks;  // BOP, per object
};

std::vector<fs::path> LabelledScenes(const fs::path& dataset) {
  const std::vector<fs::path> scenes = ScenesIn(dataset);
  for (const fs::path& s : scenes) {
    if (!fs::exists(s / "labels" / "instances.json"))
      throw InputError((s / "labels").string(), "", "expected the labels of `scenelabel label`; run it first");
  }
  return scenes;
}

// Merges the outer contours of one mask into one polygon (YOLO segmentation has one polygon per
// object): each further contour is joined by a zero-width bridge from the nearest vertex.
std::vector<cv::Point> MergeContours(std::vector<std::vector<cv::Point>> contours) {
  std::sort(contours.begin(), contours.end(),
            [](const auto& a, const auto& b) { return cv::contourArea(a) > cv::contourArea(b); });
  std::vector<cv::Point> poly = contours.empty() ? std::vector<cv::Point>() : contours[0];
  for (size_t c = 1; c < contours.size(); ++c) {
    const auto& next = contours[c];
    size_t best_i = 0, best_j = 0;
    double best = 1e300;
    for (size_t i = 0; i < poly.size(); ++i) {
      for (size_t j = 0; j < next.size(); ++j) {
        const double d = cv::norm(poly[i] - next[j]);
        if (d < best) {
          best = d;
          best_i = i;
          best_j = j;
        }
      }
    }
    std::vector<cv::Point> merged(poly.begin(), poly.begin() + best_i + 1);
    for (size_t k = 0; k <= next.size(); ++k) merged.push_back(next[(best_j + k) % next.size()]);
    merged.insert(merged.end(), poly.begin() + best_i, poly.end());
    poly = std::move(merged);
  }
  return poly;
}

void PlaceImage(const fs::path& source, const fs::path& target, const std::vector<unsigned char>& black) {
  if (source.empty()) {
    WriteBytes(target, black);
    return;
  }
  std::error_code ec;
  fs::create_hard_link(source, target, ec);
  if (ec) {
    fs::copy_file(source, target, fs::copy_options::overwrite_existing, ec);
    if (ec) throw InputError(target.string(), "", "cannot be written: " + ec.message());
  }
}

std::string Yaml(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::vector<double> RowMajor(const Eigen::Matrix3d& m) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.push_back(m(r, c));
  return v;
}

nlohmann::json Xywh(const PixelBox& b) { return {b.x_min, b.y_min, b.x_max - b.x_min, b.y_max - b.y_min}; }

}  // namespace

ExportResult ExportDataset(const fs::path& dataset, const ExportOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  const ExportFormat format = options.format;
  if (fs::exists(options.out) && !fs::is_directory(options.out))
    throw InputError(options.out.string(), "", "expected an output folder, got a file");
  const bool out_exists = fs::exists(options.out);
  if (out_exists && !fs::is_empty(options.out) && !options.overwrite)
    throw InputError(options.out.string(), "", "is not empty (use --overwrite to replace it)");

  // 1. Scenes, their splits, classes and frames.
  std::vector<SceneInput> scenes;
  DatasetMetadata metadata;
  bool have_metadata = false;
  const std::vector<fs::path> roots = LabelledScenes(dataset);
  std::set<std::string> val(options.val_scenes.begin(), options.val_scenes.end());
  for (const std::string& v : options.val_scenes) {
    bool found = false;
    for (const fs::path& r : roots) found = found || r.filename().string() == v;
    if (!found) throw InputError("--val", "", "no scene named '" + v + "' in " + dataset.string());
  }
  int num_val = 0;
  if (options.val_fraction > 0) {
    num_val = static_cast<int>(std::lround(options.val_fraction * roots.size()));
    num_val = std::clamp(num_val, 1, static_cast<int>(roots.size()));
  }
  for (size_t s = 0; s < roots.size(); ++s) {
    SceneInput in;
    in.root = roots[s];
    in.name = roots[s].filename().string();
    if (in.name.empty()) in.name = roots[s].parent_path().filename().string();
    in.bop_id = static_cast<int>(s) + 1;
    if (val.count(in.name) || static_cast<int>(s) >= static_cast<int>(roots.size()) - num_val) in.split = "val";
    const SceneLayout layout(in.root);
    in.intrinsics = ReadCameraIntrinsics(layout.Intrinsics());
    in.has_color = fs::is_directory(layout.ColorDir());
    const fs::path instances_json = in.root / "labels" / "instances.json";
    const nlohmann::json inst = ReadJsonFile(instances_json);
    for (const auto& item : RequireField(inst, "instances", instances_json)) {
      in.class_of_value[RequireInt(RequireField(item, "value", instances_json), "value", instances_json)] =
          RequireInt(RequireField(item, "class_id", instances_json), "class_id", instances_json);
    }
    fs::path annotations_path = layout.Annotations();
    const fs::path report_path = in.root / "labels" / "label_report.json";
    nlohmann::json report;
    if (fs::exists(report_path)) {
      report = ReadJsonFile(report_path);
      if (report.contains("annotations") && fs::exists(report["annotations"].get<std::string>()))
        annotations_path = report["annotations"].get<std::string>();
    }
    if (fs::exists(annotations_path)) in.annotations = ReadAnnotations(annotations_path);
    in.box_keypoints.resize(in.annotations.boxes.size());
    for (size_t k = 0; k < in.annotations.keypoints.size(); ++k) {
      int best = -1;
      for (size_t b = 0; b < in.annotations.boxes.size(); ++b) {
        const OrientedBox& box = in.annotations.boxes[b].box;
        if (box.Contains(in.annotations.keypoints[k].position) &&
            (best < 0 || box.Volume() < in.annotations.boxes[best].box.Volume()))
          best = static_cast<int>(b);
      }
      if (best >= 0) in.box_keypoints[best].push_back(static_cast<int>(k));
    }
    if (report.contains("frames") && report["frames"].contains("dropped_frames")) {
      for (const auto& d : report["frames"]["dropped_frames"]) in.skipped.push_back(d);
    }
    const std::vector<std::string> stems = LabelledStems(in.root / "labels");
    for (size_t j = 0; j < stems.size(); j += options.every) in.stems.push_back(stems[j]);
    const fs::path metadata_path = FindMetadata(in.root);
    if (!metadata_path.empty() && !have_metadata) {
      metadata = ReadMetadata(metadata_path);
      have_metadata = true;
    }
    scenes.push_back(std::move(in));
  }
  // Classes: those of metadata.json, plus any other class id the labels use.
  std::map<int, std::string> class_names;
  for (const ClassInfo& c : metadata.classes) class_names[c.class_id] = c.name;
  for (const SceneInput& s : scenes)
    for (const auto& [value, class_id] : s.class_of_value)
      if (!class_names.count(class_id)) class_names[class_id] = "class_" + std::to_string(class_id);
  std::map<int, int> yolo_index;  // class_id -> 0..n-1
  for (const auto& [id, name] : class_names) yolo_index[id] = static_cast<int>(yolo_index.size());
  std::map<int, int> keypoints_per_class;
  for (const SceneInput& s : scenes)
    for (size_t b = 0; b < s.annotations.boxes.size(); ++b)
      keypoints_per_class[s.annotations.boxes[b].class_id] =
          std::max(keypoints_per_class[s.annotations.boxes[b].class_id], static_cast<int>(s.box_keypoints[b].size()));

  // 2. Staging and folders.
  StagedDir staged(options.out, out_exists);
  const fs::path root = staged.path();
  std::set<std::string> splits = {"train"};
  for (const SceneInput& s : scenes) splits.insert(s.split);
  for (const std::string& split : splits) {
    switch (format) {
      case ExportFormat::kCoco:
        CreateDirectories(root / "images" / split);
        CreateDirectories(root / "annotations");
        break;
      case ExportFormat::kYolo:
      case ExportFormat::kYoloSeg:
        CreateDirectories(root / "images" / split);
        CreateDirectories(root / "labels" / split);
        break;
      case ExportFormat::kSemantic:
        CreateDirectories(root / split / "images");
        CreateDirectories(root / split / "masks");
        break;
      case ExportFormat::kBop:
        CreateDirectories(root / split);
        break;
    }
  }

  // 3. Frames, in parallel per scene; JSON assembled in order afterwards.
  ExportResult result;
  result.scenes = static_cast<int>(scenes.size());
  long long total_frames = 0;
  for (const SceneInput& s : scenes) total_frames += static_cast<long long>(s.stems.size());
  Progress progress("export", total_frames);
  std::map<std::string, nlohmann::json> coco;  // per split
  for (const std::string& split : splits) {
    nlohmann::json categories = nlohmann::json::array();
    for (const auto& [id, name] : class_names) {
      nlohmann::json c = {{"id", id + 1}, {"name", name}, {"supercategory", "object"}};
      const int nk = keypoints_per_class.count(id) ? keypoints_per_class[id] : 0;
      if (nk > 0) {
        nlohmann::json names = nlohmann::json::array();
        for (int k = 0; k < nk; ++k) names.push_back("kp" + std::to_string(k));
        c["keypoints"] = names;
        c["skeleton"] = nlohmann::json::array();
      }
      categories.push_back(c);
    }
    coco[split] = {{"info", {{"description", "scenelabel export"}, {"version", "1"}}},
                   {"licenses", nlohmann::json::array()},
                   {"images", nlohmann::json::array()},
                   {"annotations", nlohmann::json::array()},
                   {"categories", categories}};
  }
  std::map<std::string, std::map<int, long long>> counts;  // split -> class -> objects
  std::map<int, long long> skipped_per_class;
  nlohmann::json skipped_frames = nlohmann::json::array();
  long long next_image_id = 1, next_annotation_id = 1;

  for (SceneInput& scene : scenes) {
    for (const auto& d : scene.skipped) {
      nlohmann::json entry = d;
      entry["scene"] = scene.name;
      skipped_frames.push_back(entry);
    }
    const int w = scene.intrinsics.color.width, h = scene.intrinsics.color.height;
    std::vector<unsigned char> black;
    if (!scene.has_color) black = EncodeJpeg(cv::Mat::zeros(h, w, CV_8UC3), 90);
    const SceneLayout layout(scene.root);
    std::vector<FrameOut> frames(scene.stems.size());
    const fs::path labels = scene.root / "labels";
    if (format == ExportFormat::kBop) {
      CreateDirectories(root / scene.split / FrameStem(scene.bop_id) / "rgb");
      CreateDirectories(root / scene.split / FrameStem(scene.bop_id) / "mask_visib");
    }
    tbb::parallel_for(size_t{0}, scene.stems.size(), [&](size_t j) {
      const std::string& stem = scene.stems[j];
      FrameOut& f = frames[j];
      const cv::Mat instance = ReadDepthPng(labels / "instance" / (stem + ".png"), w, h);
      const std::vector<Bbox2dRow> rows = ReadBbox2dCsv(labels / "bbox_2d" / (stem + ".csv"));
      std::map<int, Bbox3dRow> boxes3d;
      if (format == ExportFormat::kBop)
        for (const Bbox3dRow& r : ReadBbox3dCsv(labels / "bbox_3d" / (stem + ".csv"))) boxes3d[r.instance] = r;
      std::map<int, KeypointRow> keypoints;
      if (format == ExportFormat::kCoco && fs::exists(labels / "keypoints" / (stem + ".csv")))
        for (const KeypointRow& r : ReadKeypointsCsv(labels / "keypoints" / (stem + ".csv"))) keypoints[r.index] = r;
      const std::string prefix = format == ExportFormat::kBop ? "" : scene.name + "_";
      f.file_name = prefix + stem + ".jpg";
      if (format == ExportFormat::kSemantic) f.semantic = cv::Mat::zeros(h, w, CV_8UC1);
      for (const Bbox2dRow& row : rows) {
        if (row.visible_fraction < options.min_visible_fraction) {
          ++f.skipped_objects;
          continue;
        }
        ObjectOut o;
        o.instance = row.instance;
        o.class_id = row.class_id;
        o.box = row.visible;
        o.amodal = row.amodal;
        o.visible_fraction = row.visible_fraction;
        o.truncated = row.truncated;
        cv::Mat mask = instance == (row.instance + 1);
        mask /= 255;
        o.area = cv::countNonZero(mask);
        if (o.area == 0) continue;
        if (format == ExportFormat::kCoco) o.rle = EncodeRleCounts(MaskRuns(mask));
        if (format == ExportFormat::kYoloSeg) {
          std::vector<std::vector<cv::Point>> contours;
          cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
          for (auto& c : contours) {
            std::vector<cv::Point> simple;
            cv::approxPolyDP(c, simple, 1.0, true);
            if (simple.size() >= 3) o.contours.push_back(simple);
          }
          if (o.contours.empty()) continue;
        }
        if (format == ExportFormat::kSemantic) f.semantic.setTo(cv::Scalar(std::min(255, o.class_id + 1)), mask);
        if (format == ExportFormat::kBop) {
          const auto it = boxes3d.find(row.instance);
          if (it == boxes3d.end()) continue;
          o.camera_from_box = it->second.camera_from_box;
          o.dimensions = it->second.dimensions;
          f.visible_masks.push_back(mask * 255);
        }
        if (format == ExportFormat::kCoco && row.instance < static_cast<int>(scene.box_keypoints.size())) {
          const int nk = keypoints_per_class.count(o.class_id) ? keypoints_per_class.at(o.class_id) : 0;
          const std::vector<int>& mine = scene.box_keypoints[row.instance];
          for (int k = 0; k < nk; ++k) {
            double x = 0, y = 0, v = 0;
            if (k < static_cast<int>(mine.size())) {
              const auto kp = keypoints.find(mine[k]);
              if (kp != keypoints.end()) {
                x = kp->second.pixel.x();
                y = kp->second.pixel.y();
                v = kp->second.visible ? 2 : 1;
                ++o.num_keypoints;
              }
            }
            o.keypoints.insert(o.keypoints.end(), {x, y, v});
          }
        }
        f.objects.push_back(std::move(o));
      }
      // The image and the per-frame files.
      const fs::path color = scene.has_color ? layout.ColorPath(stem) : fs::path();
      switch (format) {
        case ExportFormat::kCoco:
          PlaceImage(color, root / "images" / scene.split / f.file_name, black);
          break;
        case ExportFormat::kYolo:
        case ExportFormat::kYoloSeg: {
          PlaceImage(color, root / "images" / scene.split / f.file_name, black);
          std::ostringstream txt;
          for (const ObjectOut& o : f.objects) {
            txt << yolo_index.at(o.class_id);
            if (format == ExportFormat::kYolo) {
              txt << ' ' << FormatDouble(0.5 * (o.box.x_min + o.box.x_max) / w) << ' '
                  << FormatDouble(0.5 * (o.box.y_min + o.box.y_max) / h) << ' '
                  << FormatDouble(double(o.box.x_max - o.box.x_min) / w) << ' '
                  << FormatDouble(double(o.box.y_max - o.box.y_min) / h);
            } else {
              for (const cv::Point& p : MergeContours(o.contours))
                txt << ' ' << FormatDouble(double(p.x) / w) << ' ' << FormatDouble(double(p.y) / h);
            }
            txt << '\n';
          }
          WriteTextFile(root / "labels" / scene.split / (scene.name + "_" + stem + ".txt"), txt.str());
          break;
        }
        case ExportFormat::kSemantic:
          PlaceImage(color, root / scene.split / "images" / f.file_name, black);
          WriteLabelPng(root / scene.split / "masks" / (scene.name + "_" + stem + ".png"), f.semantic);
          f.semantic.release();
          break;
        case ExportFormat::kBop: {
          const fs::path dir = root / scene.split / FrameStem(scene.bop_id);
          PlaceImage(color, dir / "rgb" / (FrameStem(std::stoi(stem)) + ".jpg"), black);
          for (size_t g = 0; g < f.visible_masks.size(); ++g)
            WriteLabelPng(dir / "mask_visib" / (FrameStem(std::stoi(stem)) + "_" + FrameStem(static_cast<int>(g)) + ".png"),
                          f.visible_masks[g]);
          f.visible_masks.clear();
          break;
        }
      }
      progress.Advance();
    });
    // Scene-level JSON, in frame order.
    nlohmann::json scene_camera = nlohmann::json::object(), scene_gt = nlohmann::json::object(),
                   scene_gt_info = nlohmann::json::object();
    for (size_t j = 0; j < frames.size(); ++j) {
      FrameOut& f = frames[j];
      result.skipped_objects += f.skipped_objects;
      ++result.images;
      const long long image_id = next_image_id++;
      if (format == ExportFormat::kCoco) {
        coco[scene.split]["images"].push_back({{"id", image_id}, {"file_name", f.file_name}, {"width", w},
                                               {"height", h}, {"scene", scene.name}, {"frame", std::stoi(scene.stems[j])}});
      }
      const int im_id = std::stoi(scene.stems[j]);
      if (format == ExportFormat::kBop) {
        const Eigen::Matrix3d K = scene.intrinsics.color.K();
        scene_camera[std::to_string(im_id)] = {{"cam_K", RowMajor(K)}, {"depth_scale", 1.0}};
        scene_gt[std::to_string(im_id)] = nlohmann::json::array();
        scene_gt_info[std::to_string(im_id)] = nlohmann::json::array();
      }
      for (const ObjectOut& o : f.objects) {
        ++counts[scene.split][o.class_id];
        ++result.objects;
        if (format == ExportFormat::kCoco) {
          nlohmann::json a = {{"id", next_annotation_id++},
                              {"image_id", image_id},
                              {"category_id", o.class_id + 1},
                              {"segmentation", {{"size", {h, w}}, {"counts", o.rle}}},
                              {"area", o.area},
                              {"bbox", Xywh(o.box)},
                              {"iscrowd", 0},
                              {"instance", o.instance},
                              {"amodal_bbox", Xywh(o.amodal)},
                              {"visible_fraction", o.visible_fraction},
                              {"truncated", o.truncated}};
          if (!o.keypoints.empty()) {
            a["keypoints"] = o.keypoints;
            a["num_keypoints"] = o.num_keypoints;
          }
          coco[scene.split]["annotations"].push_back(a);
        }
        if (format == ExportFormat::kBop) {
          const Eigen::Vector3d t = 1000.0 * o.camera_from_box.translation;
          scene_gt[std::to_string(im_id)].push_back(
              {{"obj_id", o.class_id + 1},
               {"cam_R_m2c", RowMajor(o.camera_from_box.rotation.toRotationMatrix())},
               {"cam_t_m2c", {t.x(), t.y(), t.z()}},
               {"instance", o.instance},
               {"box_dimensions_mm", {1000 * o.dimensions.x(), 1000 * o.dimensions.y(), 1000 * o.dimensions.z()}}});
          const long long all = std::max<long long>(o.area, static_cast<long long>(std::lround(o.area / std::max(1e-9, o.visible_fraction))));
          scene_gt_info[std::to_string(im_id)].push_back({{"bbox_obj", Xywh(o.amodal)},
                                                          {"bbox_visib", Xywh(o.box)},
                                                          {"px_count_all", all},
                                                          {"px_count_visib", o.area},
                                                          {"visib_fract", o.visible_fraction}});
        }
      }
    }
    if (format == ExportFormat::kBop) {
      const fs::path dir = root / scene.split / FrameStem(scene.bop_id);
      WriteJsonFile(dir / "scene_camera.json", scene_camera);
      WriteJsonFile(dir / "scene_gt.json", scene_gt);
      WriteJsonFile(dir / "scene_gt_info.json", scene_gt_info);
    }
  }
  progress.Finish();

  // 4. Dataset-level files.
  if (format == ExportFormat::kCoco) {
    for (const std::string& split : splits)
      WriteTextFile(root / "annotations" / ("instances_" + split + ".json"), coco[split].dump() + "\n");
  }
  if (format == ExportFormat::kYolo || format == ExportFormat::kYoloSeg) {
    std::ostringstream yaml;
    yaml << "# written by scenelabel export --format " << ExportFormatName(format) << "\n";
    yaml << "path: " << Yaml(fs::absolute(options.out).lexically_normal().string()) << "\n";
    yaml << "train: images/train\n";
    if (splits.count("val")) {
      yaml << "val: images/val\n";
    } else {
      yaml << "val: images/train  # no validation scenes were chosen (--val, --val-fraction)\n";
    }
    yaml << "names:\n";
    for (const auto& [id, name] : class_names) yaml << "  " << yolo_index[id] << ": " << Yaml(name) << "\n";
    WriteTextFile(root / "dataset.yaml", yaml.str());
  }
  if (format == ExportFormat::kBop) {
    nlohmann::json models = nlohmann::json::object();
    for (const auto& [id, name] : class_names) models[std::to_string(id + 1)] = {{"name", name}};
    WriteJsonFile(root / "models_info.json", models);
  }
  if (format == ExportFormat::kSemantic) {
    nlohmann::json classes = nlohmann::json::array({{{"value", 0}, {"name", "background"}}});
    for (const auto& [id, name] : class_names) classes.push_back({{"value", id + 1}, {"class_id", id}, {"name", name}});
    WriteJsonFile(root / "classes.json", classes);
  }
  nlohmann::json per_class = nlohmann::json::object();
  for (const auto& [id, name] : class_names) {
    nlohmann::json c = {{"class_id", id}};
    for (const std::string& split : splits) c[split] = counts[split][id];
    per_class[name] = c;
  }
  nlohmann::json scene_list = nlohmann::json::array();
  for (const SceneInput& s : scenes)
    scene_list.push_back({{"name", s.name}, {"split", s.split}, {"frames", s.stems.size()}});
  result.skipped_frames = static_cast<int>(skipped_frames.size());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const nlohmann::json report = {
      {"version", 1},
      {"format", ExportFormatName(format)},
      {"source", fs::absolute(dataset).lexically_normal().string()},
      {"scenes", scene_list},
      {"images", result.images},
      {"objects", result.objects},
      {"objects_per_class", per_class},
      {"skipped_objects", {{"count", result.skipped_objects},
                           {"reason", "visible fraction below " + FormatDouble(options.min_visible_fraction)}}},
      {"skipped_frames", skipped_frames},
      {"every", options.every}};
  WriteJsonFile(root / "export_report.json", report);
  staged.Commit();
  return result;
}

}  // namespace scenelabel
