#include "scenelabel/export/registry.h"

#include "scenelabel/util/error.h"

namespace scenelabel {

// Each format's factory, defined in its own file.
std::unique_ptr<Exporter> MakeCocoExporter();
std::unique_ptr<Exporter> MakeYoloExporter();
std::unique_ptr<Exporter> MakeYoloSegExporter();
std::unique_ptr<Exporter> MakeYoloPoseExporter();
std::unique_ptr<Exporter> MakeBopExporter();
std::unique_ptr<Exporter> MakeSemanticExporter();

const std::vector<ExportFormatInfo>& ExportFormats() {
  static const std::vector<ExportFormatInfo> formats = {
      {"coco", "COCO instances with RLE masks and keypoints", MakeCocoExporter},
      {"yolo", "ultralytics detection (boxes)", MakeYoloExporter},
      {"yolo-seg", "ultralytics segmentation (polygons)", MakeYoloSegExporter},
      {"yolo-pose", "ultralytics pose (boxes and keypoints)", MakeYoloPoseExporter},
      {"bop", "BOP 6D pose (models, rgb, depth, masks, poses)", MakeBopExporter},
      {"semantic", "semantic PNG masks", MakeSemanticExporter},
  };
  return formats;
}

std::string ExportFormatNames(const std::string& separator) {
  std::string names;
  for (const ExportFormatInfo& f : ExportFormats())
    names += (names.empty() ? "" : separator) + f.name;
  return names;
}

const ExportFormatInfo& FindExportFormat(const std::string& name) {
  for (const ExportFormatInfo& f : ExportFormats())
    if (f.name == name) return f;
  throw OptionError("format", "one of " + ExportFormatNames(", ") + ", got '" + name + "'");
}

}  // namespace scenelabel
