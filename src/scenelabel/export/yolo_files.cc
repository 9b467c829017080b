#include "scenelabel/export/yolo_files.h"

#include <sstream>

#include "scenelabel/export/export_files.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {

std::string YoloBox(const PixelBox& b, int w, int h) {
  return FormatDouble(0.5 * (b.x_min + b.x_max) / w) + ' ' +
         FormatDouble(0.5 * (b.y_min + b.y_max) / h) + ' ' +
         FormatDouble(double(b.x_max - b.x_min) / w) + ' ' +
         FormatDouble(double(b.y_max - b.y_min) / h);
}

void YoloExporterBase::Begin(const ExportDataset& dataset) {
  Exporter::Begin(dataset);
  for (const std::string& split : dataset.splits) {
    CreateDirectories(dataset.root / "images" / split);
    CreateDirectories(dataset.root / "labels" / split);
  }
}

WrittenFrame YoloExporterBase::WriteFrame(const ExportScene& scene,
                                          const ExportFrame& frame) const {
  const std::string name = FlatFrameName(scene, frame);
  PlaceImage(scene, frame, dataset().root / "images" / scene.split / (name + ".jpg"));
  WrittenFrame written;
  std::ostringstream txt;
  for (size_t i = 0; i < frame.objects.size(); ++i) {
    const ExportObject& o = frame.objects[i];
    const std::string fields = ObjectFields(scene, o);
    if (fields.empty()) continue;
    txt << dataset().Class(o.class_id).index << ' ' << fields << '\n';
    written.objects.push_back(static_cast<int>(i));
  }
  WriteTextFile(dataset().root / "labels" / scene.split / (name + ".txt"), txt.str());
  return written;
}

void YoloExporterBase::Finish() {
  std::ostringstream yaml;
  yaml << "# written by scenelabel export --format " << FormatName() << "\n";
  yaml << "path: " << YamlQuote(dataset().out.string()) << "\n";
  yaml << "train: images/train\n";
  const bool has_val =
      std::find(dataset().splits.begin(), dataset().splits.end(), "val") != dataset().splits.end();
  if (has_val) {
    yaml << "val: images/val\n";
  } else {
    yaml << "val: images/train  # no validation scenes were chosen (--val, --val-fraction)\n";
  }
  yaml << ExtraYaml();
  yaml << "names:\n";
  for (const ExportClass& c : dataset().classes)
    yaml << "  " << c.index << ": " << YamlQuote(c.name) << "\n";
  WriteTextFile(dataset().root / "dataset.yaml", yaml.str());
}

}  // namespace scenelabel
