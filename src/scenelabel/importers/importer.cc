#include "scenelabel/importers/importer.h"

#include <chrono>

#include "scenelabel/importers/importers_internal.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"

namespace scenelabel {
namespace fs = std::filesystem;

void ImportOptions::Validate() const {
  if (format != "auto" && format != "stray" && format != "tum" && format != "redwood" &&
      format != "7scenes" && format != "sunrgbd") {
    throw OptionError("format",
                      "auto, stray, tum, redwood, 7scenes or sunrgbd, got '" + format + "'");
  }
  if (every < 1) throw OptionError("every", "a positive integer, got " + std::to_string(every));
  if (confidence < 0 || confidence > 2)
    throw OptionError("confidence", "0, 1 or 2, got " + std::to_string(confidence));
  if ((width > 0) != (height > 0) || width < 0 || height < 0)
    throw OptionError("size", "width and height both positive or both omitted");
  if (jpeg_quality < 1 || jpeg_quality > 100)
    throw OptionError("jpeg_quality", "1..100, got " + std::to_string(jpeg_quality));
  if (!tum_preset.empty() && tum_preset != "fr1" && tum_preset != "fr2" && tum_preset != "fr3")
    throw OptionError("tum_preset", "fr1, fr2 or fr3, got '" + tum_preset + "'");
  if (!(fps > 0)) throw OptionError("fps", "a positive frame rate");
  if (!intrinsics.empty() && !fs::exists(intrinsics)) {
    throw InputError(intrinsics.string(), "", "file not found");
  }
}

std::string DetectCaptureFormat(const fs::path& capture) {
  if (!fs::is_directory(capture)) {
    throw InputError(capture.string(), "", "capture folder not found");
  }
  if (LooksLikeStray(capture)) return "stray";
  if (LooksLikeTum(capture)) return "tum";
  if (LooksLikeSevenScenes(capture)) return "7scenes";
  if (LooksLikeSunRgbd(capture)) return "sunrgbd";  // before Redwood: it has image/ and depth/ too
  if (LooksLikeRedwood(capture)) return "redwood";
  throw InputError(
      capture.string(), "",
      "expected a Stray Scanner capture (odometry.csv, camera_matrix.csv, depth/), a "
      "TUM sequence (rgb.txt, depth.txt), a 7-Scenes folder (frame-*.depth.png), SUN RGB-D "
      "frames (calib/, image/, depth_derived/) or an Open3D/Redwood folder (color/ "
      "or image/, depth/); found none of these");
}

ImportResult ImportCapture(const fs::path& capture, const fs::path& dataset,
                           const ImportOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  if (!fs::is_directory(capture)) {
    throw InputError(capture.string(), "", "capture folder not found");
  }
  const std::string format =
      options.format == "auto" ? DetectCaptureFormat(capture) : options.format;
  std::string name = options.scene_name;
  if (name.empty()) name = fs::absolute(capture).lexically_normal().filename().string();
  if (name.empty())
    name = fs::absolute(capture).lexically_normal().parent_path().filename().string();
  if (format == "sunrgbd" && options.scene_name.empty() && !options.frame.empty())
    name += "-" + options.frame;
  const fs::path target = dataset / name;
  if (fs::exists(target) && !options.force) {
    LogInfo(target.string() + " exists, skipped (use --force to replace it)");
    ImportResult skipped;
    skipped.scene = target;
    skipped.format = format;
    skipped.skipped = true;
    return skipped;
  }
  ImportResult result;
  if (format == "stray")
    result = ImportStray(capture, target, options);
  else if (format == "tum")
    result = ImportTum(capture, target, options);
  else if (format == "7scenes")
    result = ImportSevenScenes(capture, target, options);
  else if (format == "sunrgbd")
    result = ImportSunRgbd(capture, target, options);
  else
    result = ImportRedwood(capture, target, options);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace scenelabel
