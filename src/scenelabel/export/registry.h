// The export formats by name. Adding one: its writer file, and one line in registry.cc.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "scenelabel/export/exporter.h"

namespace scenelabel {

struct ExportFormatInfo {
  std::string name;         // --format value
  std::string description;  // one line for --help
  std::unique_ptr<Exporter> (*make)();
};

// In the order --help lists them.
const std::vector<ExportFormatInfo>& ExportFormats();
// Throws InputError naming --format, listing the known names, for an unknown one.
const ExportFormatInfo& FindExportFormat(const std::string& name);
// "coco | yolo | ...".
std::string ExportFormatNames(const std::string& separator);

}  // namespace scenelabel
