#include "scenelabel/labels/label_eval.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <unordered_map>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/label_files.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/frame_labeler.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

namespace {

struct Region {
  long long area = 0;
  PixelBox box{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), -1, -1};
  void Add(int x, int y) {
    ++area;
    box.x_min = std::min(box.x_min, x);
    box.y_min = std::min(box.y_min, y);
    box.x_max = std::max(box.x_max, x + 1);
    box.y_max = std::max(box.y_max, y + 1);
  }
};

double BoxIou(const PixelBox& a, const PixelBox& b) {
  if (a.Empty() || b.Empty()) return 0.0;
  const PixelBox i{std::max(a.x_min, b.x_min), std::max(a.y_min, b.y_min),
                   std::min(a.x_max, b.x_max), std::min(a.y_max, b.y_max)};
  const double inter = static_cast<double>(i.Area());
  return inter / static_cast<double>(a.Area() + b.Area() - i.Area());
}

// Per frame: regions of each ground-truth object and each label instance, and their overlaps.
struct FrameStats {
  std::map<int, Region> gt, pred;
  std::map<std::pair<int, int>, long long> overlap;  // (gt, pred) -> pixels
  std::map<int, int> gt_class;  // LabelMe: ground-truth object -> class id (-1 unknown)
};

struct Instance {
  int class_id = -1;
  std::string name;
};

cv::Mat ReadInstancePng(const fs::path& path, int width, int height) {
  if (!fs::exists(path))
    throw InputError(path.string(), "", "expected an instance PNG for this frame");
  const cv::Mat m = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw InputError(path.string(), "", "expected a PNG that decodes");
  if (m.type() != CV_16UC1 && m.type() != CV_8UC1)
    throw InputError(path.string(), "", "expected a single-channel 8- or 16-bit instance image");
  if (width > 0 && (m.cols != width || m.rows != height)) {
    throw InputError(path.string(), "",
                     "expected " + std::to_string(width) + "x" + std::to_string(height) + ", got " +
                         std::to_string(m.cols) + "x" + std::to_string(m.rows));
  }
  cv::Mat out;
  m.convertTo(out, CV_16U);
  return out;
}

void Accumulate(const cv::Mat& gt, const cv::Mat& pred, FrameStats* s) {
  long long last_key = -1;
  long long* last = nullptr;
  for (int row = 0; row < gt.rows; ++row) {
    const uint16_t* g = gt.ptr<uint16_t>(row);
    const uint16_t* p = pred.ptr<uint16_t>(row);
    for (int col = 0; col < gt.cols; ++col) {
      if (g[col] == 0 && p[col] == 0) continue;
      if (g[col]) s->gt[g[col]].Add(col, row);
      if (p[col]) s->pred[p[col]].Add(col, row);
      if (g[col] && p[col]) {
        const long long key = (static_cast<long long>(g[col]) << 16) | p[col];
        if (key != last_key) {
          last = &s->overlap[{g[col], p[col]}];
          last_key = key;
        }
        ++*last;
      }
    }
  }
}

struct Accumulator {
  std::vector<double> mask, box;
  void Add(double m, double b) {
    mask.push_back(m);
    box.push_back(b);
  }
};

void MeanStd(const std::vector<double>& v, double* mean, double* std_dev) {
  *mean = *std_dev = 0;
  if (v.empty()) return;
  for (double x : v) *mean += x;
  *mean /= static_cast<double>(v.size());
  for (double x : v) *std_dev += (x - *mean) * (x - *mean);
  *std_dev = std::sqrt(*std_dev / static_cast<double>(v.size()));
}

// A LabelMe file as an instance mask (value k + 1 = its k-th polygon or rectangle); the class of
// each object, by its label's class name, goes into *gt_class (-1 unknown).
cv::Mat ReadLabelMeMask(const fs::path& path, cv::Size size,
                        const std::map<std::string, int>& class_by_name,
                        std::map<int, int>* gt_class) {
  const nlohmann::json j = ReadJsonFile(path);
  if (!j.is_object() || !j.contains("shapes") || !j["shapes"].is_array())
    throw InputError(path.string(), "shapes", "expected a LabelMe file with a shapes array");
  cv::Mat gt = cv::Mat::zeros(size, CV_16UC1);
  int next = 1;
  for (size_t s = 0; s < j["shapes"].size(); ++s) {
    const auto& shape = j["shapes"][s];
    const std::string where = "shapes[" + std::to_string(s) + "]";
    if (!shape.is_object() || !shape.contains("points") || !shape["points"].is_array())
      throw InputError(path.string(), where, "expected points");
    const std::string label = shape.value("label", "");
    const std::string type = shape.value("shape_type", "polygon");
    std::vector<cv::Point> points;
    for (const auto& p : shape["points"]) {
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() ||
          !(std::abs(p[0].get<double>()) < 1e6 && std::abs(p[1].get<double>()) < 1e6))
        throw InputError(path.string(), where, "expected points as [x, y] pairs of pixels");
      points.emplace_back(static_cast<int>(std::lround(p[0].get<double>())),
                          static_cast<int>(std::lround(p[1].get<double>())));
    }
    if (type == "rectangle" && points.size() == 2) {
      points = {points[0], {points[1].x, points[0].y}, points[1], {points[0].x, points[1].y}};
    } else if (type != "polygon" || points.size() < 3) {
      continue;  // points, lines and circles carry no mask
    }
    const auto it = class_by_name.find(label);
    (*gt_class)[next] = it == class_by_name.end() ? -1 : it->second;
    cv::fillPoly(gt, std::vector<std::vector<cv::Point>>{points}, cv::Scalar(next));
    ++next;
  }
  return gt;
}

// Per-frame overlaps of ground truth and labels, in parallel. A LabelMe frame without a file is
// not scored (its stats stay empty).
std::vector<FrameStats> FrameOverlaps(const LabelsLayout& labels,
                                      const std::vector<std::string>& stems,
                                      const LabelEvalOptions& options,
                                      const std::map<std::string, int>& class_by_name) {
  const bool labelme = !options.labelme.empty();
  std::vector<FrameStats> stats(stems.size());
  tbb::parallel_for(size_t{0}, stems.size(), [&](size_t f) {
    const cv::Mat pred = ReadInstancePng(labels.InstancePng(stems[f]), 0, 0);
    cv::Mat gt;
    if (!labelme) {
      gt = ReadInstancePng(options.gt_instances / (stems[f] + ".png"), pred.cols, pred.rows);
    } else {
      const fs::path path = options.labelme / (stems[f] + ".json");
      if (!fs::exists(path)) return;
      gt = ReadLabelMeMask(path, pred.size(), class_by_name, &stats[f].gt_class);
    }
    Accumulate(gt, pred, &stats[f]);
    if (options.amodal_boxes) {
      for (const Bbox2dRow& row : ReadBbox2dCsv(labels.Bbox2dCsv(stems[f]))) {
        const auto it = stats[f].pred.find(row.instance + 1);
        if (it != stats[f].pred.end()) it->second.box = row.amodal;
      }
    }
  });
  return stats;
}

// Instance PNGs: ground-truth objects are matched to label instances once for the whole sequence,
// greedily on total IoU. Returns gt value -> label value.
std::map<int, int> MatchOverSequence(const std::vector<FrameStats>& stats) {
  std::map<int, long long> gt_area, pred_area;
  std::map<std::pair<int, int>, long long> overlap;
  for (const FrameStats& s : stats) {
    for (const auto& [g, r] : s.gt) gt_area[g] += r.area;
    for (const auto& [p, r] : s.pred) pred_area[p] += r.area;
    for (const auto& [k, v] : s.overlap) overlap[k] += v;
  }
  std::vector<std::tuple<double, int, int>> pairs;
  pairs.reserve(overlap.size());
  for (const auto& [k, v] : overlap)
    pairs.emplace_back(double(v) / double(gt_area[k.first] + pred_area[k.second] - v), k.first,
                       k.second);
  std::sort(pairs.rbegin(), pairs.rend());
  std::map<int, int> match;
  std::set<int> used;
  for (const auto& [iou, g, p] : pairs) {
    if (match.count(g) || used.count(p)) continue;
    match[g] = p;
    used.insert(p);
  }
  return match;
}

// LabelMe: within the frame, the label instance of the same class that overlaps object g most.
int MatchInFrame(const FrameStats& s, int g, int class_id, const std::map<int, Instance>& instances,
                 std::set<int>* used) {
  int p = -1;
  long long best = 0;
  for (const auto& [k, v] : s.overlap) {
    if (k.first != g || used->count(k.second) || v <= best) continue;
    const auto inst = instances.find(k.second);
    if (inst != instances.end() && inst->second.class_id != class_id) continue;
    best = v;
    p = k.second;
  }
  if (p >= 0) used->insert(p);
  return p;
}

// The classes of the ground-truth instance values when the instance folder sits in a synth
// ground_truth/ folder with its boxes.json (value k + 1 is box k): an object the labels miss
// entirely then still counts in its own class. Empty when there is none.
std::map<int, int> GroundTruthClasses(const fs::path& gt_instances) {
  const GroundTruthLayout truth(gt_instances.parent_path());
  std::map<int, int> classes;
  if (gt_instances.filename() != truth.InstanceDir().filename() || !fs::exists(truth.Boxes()))
    return classes;
  const Annotations boxes = ReadAnnotations(truth.Boxes());
  for (size_t k = 0; k < boxes.boxes.size(); ++k)
    classes[static_cast<int>(k) + 1] = boxes.boxes[k].class_id;
  return classes;
}

// Adds one frame's objects to the per-class and overall scores.
// The scores so far: per class, per ground-truth object (instance PNGs only), all.
struct Scores {
  std::map<int, Accumulator> by_class, by_object;
  std::map<int, int> object_class;
  Accumulator all;
};

void ScoreFrame(const FrameStats& s, const std::map<int, int>& sequence_match,
                const std::map<int, Instance>& instances, const std::map<int, int>& gt_classes,
                const LabelEvalOptions& options, Scores* scores) {
  const bool labelme = !options.labelme.empty();
  std::set<int> used;
  for (const auto& [g, region] : s.gt) {
    if (region.area < options.min_pixels) continue;
    int p = -1, class_id = -1;
    if (!labelme) {
      const auto it = sequence_match.find(g);
      if (it != sequence_match.end()) p = it->second;
      const auto inst = instances.find(p);
      if (p >= 0 && inst != instances.end()) class_id = inst->second.class_id;
      const auto truth = gt_classes.find(g);
      if (truth != gt_classes.end()) class_id = truth->second;
    } else {
      class_id = s.gt_class.at(g);
      p = MatchInFrame(s, g, class_id, instances, &used);
    }
    double mask_iou = 0, box_iou = 0;
    const auto pred = p >= 0 ? s.pred.find(p) : s.pred.end();
    if (pred != s.pred.end()) {
      const auto o = s.overlap.find({g, p});
      const double inter = o == s.overlap.end() ? 0.0 : double(o->second);
      mask_iou = inter / double(region.area + pred->second.area - inter);
      box_iou = BoxIou(region.box, pred->second.box);
    }
    scores->by_class[class_id].Add(mask_iou, box_iou);
    scores->all.Add(mask_iou, box_iou);
    if (!labelme) {
      scores->by_object[g].Add(mask_iou, box_iou);
      scores->object_class[g] = class_id;
    }
  }
}

void Summarize(const Scores& scores, const std::map<int, int>& sequence_match,
               const std::map<int, Instance>& instances, LabelEvalResult* result) {
  auto score = [](const Accumulator& a, ClassScore* c) {
    c->samples = static_cast<int>(a.mask.size());
    MeanStd(a.mask, &c->mask_iou_mean, &c->mask_iou_std);
    MeanStd(a.box, &c->box_iou_mean, &c->box_iou_std);
  };
  const std::map<int, Accumulator>& by_class = scores.by_class;
  for (const auto& [g, acc] : scores.by_object) {
    ObjectScore o;
    o.gt_value = g;
    o.class_id = scores.object_class.at(g);
    const auto m = sequence_match.find(g);
    o.label_value = m == sequence_match.end() ? -1 : m->second;
    ClassScore c;
    score(acc, &c);
    o.samples = c.samples;
    o.mask_iou_mean = c.mask_iou_mean;
    o.box_iou_mean = c.box_iou_mean;
    result->objects.push_back(o);
  }
  for (const auto& [class_id, acc] : by_class) {
    ClassScore c;
    c.class_id = class_id;
    c.name = "(unmatched)";
    for (const auto& [value, inst] : instances)
      if (inst.class_id == class_id)
        c.name = inst.name.empty() ? "class " + std::to_string(class_id) : inst.name;
    score(acc, &c);
    result->classes.push_back(c);
    result->mean_of_classes_mask += c.mask_iou_mean / static_cast<double>(by_class.size());
    result->mean_of_classes_box += c.box_iou_mean / static_cast<double>(by_class.size());
  }
  result->all.name = "all";
  score(scores.all, &result->all);
}

}  // namespace

void LabelEvalOptions::Validate() const {
  if (gt_instances.empty() == labelme.empty())
    throw OptionError("gt_instances/labelme", "exactly one ground truth");
  if (min_pixels < 0) throw OptionError("min_pixels", "pixels >= 0");
}

LabelEvalResult EvaluateLabels(const fs::path& scene, const LabelEvalOptions& options) {
  options.Validate();
  const LabelsLayout labels = SceneLayout(scene).Labels();
  std::map<int, Instance> instances;
  std::map<std::string, int> class_by_name;
  for (const LabelInstance& item : ReadInstancesJson(labels.InstancesJson())) {
    instances[item.value] = {item.class_id, item.class_name};
    if (!item.class_name.empty()) class_by_name[item.class_name] = item.class_id;
  }
  std::vector<std::string> stems;
  for (const LabelledFrame& f : LabelledFrames(labels.root)) stems.push_back(f.stem);
  if (stems.empty()) throw InputError(labels.InstanceDir().string(), "", "expected instance PNGs");
  const fs::path gt_dir = options.gt_instances.empty() ? options.labelme : options.gt_instances;
  if (!fs::is_directory(gt_dir))
    throw InputError(gt_dir.string(), "", "expected a folder of ground truth");
  const bool labelme = !options.labelme.empty();

  const std::vector<FrameStats> stats = FrameOverlaps(labels, stems, options, class_by_name);
  const std::map<int, int> sequence_match =
      labelme ? std::map<int, int>() : MatchOverSequence(stats);
  const std::map<int, int> gt_classes =
      labelme ? std::map<int, int>() : GroundTruthClasses(options.gt_instances);
  Scores scores;
  LabelEvalResult result;
  for (const FrameStats& s : stats) {
    if (labelme && s.gt.empty() && s.gt_class.empty()) continue;
    ++result.frames;
    ScoreFrame(s, sequence_match, instances, gt_classes, options, &scores);
  }
  if (scores.all.mask.empty())
    throw InputError(gt_dir.string(), "",
                     "expected ground-truth objects of at least " +
                         std::to_string(options.min_pixels) + " pixels");
  Summarize(scores, sequence_match, instances, &result);
  return result;
}

std::string FormatLabelTable(const LabelEvalResult& r) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof(line), "%-16s %8s   %-17s   %-17s\n", "class", "samples", "mask IoU",
                "box IoU");
  out += line;
  auto row = [&](const ClassScore& c) {
    std::snprintf(line, sizeof(line), "%-16s %8d   %.3f +- %.3f     %.3f +- %.3f\n", c.name.c_str(),
                  c.samples, c.mask_iou_mean, c.mask_iou_std, c.box_iou_mean, c.box_iou_std);
    out += line;
  };
  for (const ClassScore& c : r.classes) row(c);
  row(r.all);
  std::snprintf(line, sizeof(line), "%-16s %8s   %.3f             %.3f\n", "mean of classes", "",
                r.mean_of_classes_mask, r.mean_of_classes_box);
  out += line;
  std::snprintf(line, sizeof(line), "(%d frames; paper, Table I: mask 0.86, box 0.86)\n", r.frames);
  out += line;
  return out;
}

}  // namespace scenelabel
