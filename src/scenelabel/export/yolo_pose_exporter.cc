// yolo-pose: ultralytics pose, "class cx cy w h x1 y1 v1 ... xK yK vK" per object, normalised,
// with K the most keypoints any box has (missing ones "0 0 0") and dataset.yaml's
// kpt_shape: [K, 3]. Visibility as COCO: 2 visible, 1 in the image but hidden, 0 not labelled
// in this frame.
#include <algorithm>

#include "scenelabel/export/yolo_files.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace {

class YoloPoseExporter : public YoloExporterBase {
 public:
  void Begin(const ExportDataset& dataset) override {
    YoloExporterBase::Begin(dataset);
    for (const ExportClass& c : dataset.classes) keypoints_ = std::max(keypoints_, c.num_keypoints);
    if (keypoints_ == 0) {
      throw InputError(dataset.scenes->front().layout.Labels().InstancesJson().string(), "",
                       "expected boxes with keypoints for yolo-pose, got none (add keypoints in the "
                       "studio, then run `scenelabel label`)");
    }
  }

 protected:
  std::string ObjectFields(const ExportScene& scene, const ExportObject& o) const override {
    const int w = scene.intrinsics.color.width, h = scene.intrinsics.color.height;
    std::string fields = YoloBox(o.box, w, h);
    for (int k = 0; k < keypoints_; ++k) {
      const bool have = 3 * k + 2 < static_cast<int>(o.keypoints.size()) && o.keypoints[3 * k + 2] > 0;
      if (!have) {
        fields += " 0 0 0";
        continue;
      }
      const double x = std::clamp(o.keypoints[3 * k] / w, 0.0, 1.0);
      const double y = std::clamp(o.keypoints[3 * k + 1] / h, 0.0, 1.0);
      fields += ' ' + FormatDouble(x) + ' ' + FormatDouble(y) + ' ' +
                std::to_string(static_cast<int>(o.keypoints[3 * k + 2]));
    }
    return fields;
  }
  std::string ExtraYaml() const override {
    return "kpt_shape: [" + std::to_string(keypoints_) + ", 3]\n";
  }
  std::string FormatName() const override { return "yolo-pose"; }

 private:
  int keypoints_ = 0;
};

}  // namespace

std::unique_ptr<Exporter> MakeYoloPoseExporter() { return std::make_unique<YoloPoseExporter>(); }

}  // namespace scenelabel
