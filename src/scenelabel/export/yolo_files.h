// The ultralytics layout the YOLO formats share: images/<split>/<scene>_<stem>.jpg, one
// labels/<split>/<scene>_<stem>.txt per image (a line per object: class index, then the format's
// normalised numbers) and dataset.yaml.
#pragma once

#include <string>

#include "scenelabel/export/exporter.h"

namespace scenelabel {

class YoloExporterBase : public Exporter {
 public:
  void Begin(const ExportDataset& dataset) override;
  WrittenFrame WriteFrame(const ExportScene& scene, const ExportFrame& frame) const override;
  void Finish() override;

 protected:
  // The numbers after the class index for one object, or "" to leave the object out.
  virtual std::string ObjectFields(const ExportScene& scene, const ExportObject& object) const = 0;
  // Lines dataset.yaml adds after names (e.g. kpt_shape); "" for none.
  virtual std::string ExtraYaml() const { return ""; }
  virtual std::string FormatName() const = 0;
};

// "cx cy w h" of a pixel box, normalised by the image size.
std::string YoloBox(const PixelBox& box, int width, int height);

}  // namespace scenelabel
