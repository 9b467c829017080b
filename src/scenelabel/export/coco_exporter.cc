// coco: images/<split>/<scene>_<stem>.jpg and annotations/instances_<split>.json (COCO object
// detection: RLE masks, bbox, area, keypoints; our own fields instance, amodal_bbox,
// visible_fraction, truncated; images carry scene and frame).
#include <map>

#include "scenelabel/export/coco_rle.h"
#include "scenelabel/export/export_files.h"
#include "scenelabel/util/fs.h"

namespace scenelabel {
namespace {

class CocoExporter : public Exporter {
 public:
  void Begin(const ExportDataset& dataset) override {
    Exporter::Begin(dataset);
    CreateDirectories(dataset.root / "annotations");
    for (const std::string& split : dataset.splits) {
      CreateDirectories(dataset.root / "images" / split);
      files_[split] = {{"info", {{"description", "scenelabel export"}, {"version", "1"}}},
                       {"licenses", nlohmann::json::array()},
                       {"images", nlohmann::json::array()},
                       {"annotations", nlohmann::json::array()},
                       {"categories", Categories()}};
    }
  }

  WrittenFrame WriteFrame(const ExportScene& scene, const ExportFrame& frame) const override {
    PlaceImage(scene, frame, dataset().root / "images" / scene.split / FileName(scene, frame));
    WrittenFrame written;
    written.objects = AllObjects(frame);
    written.data = nlohmann::json::array();
    for (const ExportObject& o : frame.objects)
      written.data.push_back(EncodeRleCounts(MaskRuns(o.mask)));
    return written;
  }

  void AddFrame(const ExportScene& scene, const ExportFrame& frame,
                const WrittenFrame& written) override {
    const int w = scene.intrinsics.color.width, h = scene.intrinsics.color.height;
    nlohmann::json& file = files_.at(scene.split);
    const long long image_id = next_image_id_++;
    file["images"].push_back({{"id", image_id},
                              {"file_name", FileName(scene, frame)},
                              {"width", w},
                              {"height", h},
                              {"scene", scene.name},
                              {"frame", frame.frame.frame}});
    for (size_t i = 0; i < frame.objects.size(); ++i) {
      const ExportObject& o = frame.objects[i];
      nlohmann::json a = {{"id", next_annotation_id_++},
                          {"image_id", image_id},
                          {"category_id", o.class_id + 1},
                          {"segmentation", {{"size", {h, w}}, {"counts", written.data[i]}}},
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
      file["annotations"].push_back(a);
    }
  }

  void Finish() override {
    for (const auto& [split, file] : files_)
      WriteTextFile(dataset().root / "annotations" / ("instances_" + split + ".json"),
                    file.dump() + "\n");
  }

 private:
  static std::string FileName(const ExportScene& scene, const ExportFrame& frame) {
    return FlatFrameName(scene, frame) + ".jpg";
  }

  nlohmann::json Categories() const {
    nlohmann::json categories = nlohmann::json::array();
    for (const ExportClass& c : dataset().classes) {
      nlohmann::json entry = {
          {"id", c.class_id + 1}, {"name", c.name}, {"supercategory", "object"}};
      if (c.num_keypoints > 0) {
        nlohmann::json names = nlohmann::json::array();
        for (int k = 0; k < c.num_keypoints; ++k) names.push_back("kp" + std::to_string(k));
        entry["keypoints"] = names;
        entry["skeleton"] = nlohmann::json::array();
      }
      categories.push_back(entry);
    }
    return categories;
  }

  std::map<std::string, nlohmann::json> files_;  // per split
  long long next_image_id_ = 1, next_annotation_id_ = 1;
};

}  // namespace

std::unique_ptr<Exporter> MakeCocoExporter() { return std::make_unique<CocoExporter>(); }

}  // namespace scenelabel
