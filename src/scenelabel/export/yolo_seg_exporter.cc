// yolo-seg: ultralytics segmentation, "class x1 y1 x2 y2 ..." per object: one polygon, normalised,
// from the outer contours of its mask (several parts joined into one, as the format has one
// polygon per object). Objects whose mask gives no polygon of 3 points are left out.
#include <opencv2/imgproc.hpp>

#include "scenelabel/export/yolo_files.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace {

// Merges contours into one polygon: each further contour is joined by a zero-width bridge from
// the nearest vertex.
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

class YoloSegExporter : public YoloExporterBase {
 protected:
  std::string ObjectFields(const ExportScene& scene, const ExportObject& o) const override {
    std::vector<std::vector<cv::Point>> contours, polygons;
    cv::findContours(o.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    for (const auto& c : contours) {
      std::vector<cv::Point> simple;
      cv::approxPolyDP(c, simple, 1.0, true);
      if (simple.size() >= 3) polygons.push_back(simple);
    }
    if (polygons.empty()) return "";
    const double w = scene.intrinsics.color.width, h = scene.intrinsics.color.height;
    std::string fields;
    for (const cv::Point& p : MergeContours(polygons))
      fields += (fields.empty() ? "" : " ") + FormatDouble(p.x / w) + ' ' + FormatDouble(p.y / h);
    return fields;
  }
  std::string FormatName() const override { return "yolo-seg"; }
};

}  // namespace

std::unique_ptr<Exporter> MakeYoloSegExporter() { return std::make_unique<YoloSegExporter>(); }

}  // namespace scenelabel
