// yolo: ultralytics detection, "class cx cy w h" per object (yolo_files.h has the layout).
#include "scenelabel/export/yolo_files.h"

namespace scenelabel {
namespace {

class YoloExporter : public YoloExporterBase {
 protected:
  std::string ObjectFields(const ExportScene& scene, const ExportObject& o) const override {
    return YoloBox(o.box, scene.intrinsics.color.width, scene.intrinsics.color.height);
  }
  std::string FormatName() const override { return "yolo"; }
};

}  // namespace

std::unique_ptr<Exporter> MakeYoloExporter() { return std::make_unique<YoloExporter>(); }

}  // namespace scenelabel
