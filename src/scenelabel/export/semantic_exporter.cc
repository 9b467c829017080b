// semantic: <split>/images/<scene>_<stem>.jpg and <split>/masks/<scene>_<stem>.png (uint8,
// class_id + 1, 0 = background), and classes.json.
#include <algorithm>

#include "scenelabel/export/export_files.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/util/fs.h"

namespace scenelabel {
namespace {

class SemanticExporter : public Exporter {
 public:
  void Begin(const ExportDataset& dataset) override {
    Exporter::Begin(dataset);
    for (const std::string& split : dataset.splits) {
      CreateDirectories(dataset.root / split / "images");
      CreateDirectories(dataset.root / split / "masks");
    }
  }

  WrittenFrame WriteFrame(const ExportScene& scene, const ExportFrame& frame) const override {
    const std::string name = FlatFrameName(scene, frame);
    const int w = scene.intrinsics.color.width, h = scene.intrinsics.color.height;
    PlaceImage(scene, frame, dataset().root / scene.split / "images" / (name + ".jpg"));
    cv::Mat semantic = cv::Mat::zeros(h, w, CV_8UC1);
    for (const ExportObject& o : frame.objects)
      semantic.setTo(cv::Scalar(std::min(255, o.class_id + 1)), o.mask);
    WriteLabelPng(dataset().root / scene.split / "masks" / (name + ".png"), semantic);
    return {AllObjects(frame), nullptr};
  }

  void Finish() override {
    nlohmann::json classes = nlohmann::json::array({{{"value", 0}, {"name", "background"}}});
    for (const ExportClass& c : dataset().classes)
      classes.push_back({{"value", c.class_id + 1}, {"class_id", c.class_id}, {"name", c.name}});
    WriteJsonFile(dataset().root / "classes.json", classes);
  }
};

}  // namespace

std::unique_ptr<Exporter> MakeSemanticExporter() { return std::make_unique<SemanticExporter>(); }

}  // namespace scenelabel
