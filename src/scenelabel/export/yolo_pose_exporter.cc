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
      throw InputError(
          dataset.scenes->front().layout.Labels().InstancesJson().string(), "",
          "expected boxes with keypoints for yolo-pose, got none (add keypoints in the "
          "studio, then run `scenelabel label`)");
    }
  }

 protected:
  std::string ObjectFields(const ExportScene& scene, const ExportObject& o) const override {
    const int w = scene.intrinsics.color.width, h = scene.intrinsics.color.height;
    std::string fields = YoloBox(o.box, w, h);
    for (size_t k = 0; k < static_cast<size_t>(keypoints_); ++k) {
      const double* kp = 3 * k + 2 < o.keypoints.size() ? &o.keypoints[3 * k] : nullptr;
      if (!kp || kp[2] <= 0) {
        fields += " 0 0 0";
        continue;
      }
      const double x = std::clamp(kp[0] / w, 0.0, 1.0);
      const double y = std::clamp(kp[1] / h, 0.0, 1.0);
      fields += ' ' + FormatDouble(x) + ' ' + FormatDouble(y) + ' ' +
                std::to_string(static_cast<int>(kp[2]));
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
