#include "scenelabel/export/export_files.h"

#include <system_error>

#include "scenelabel/io/image_io.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace fs = std::filesystem;

void PlaceImage(const ExportScene& scene, const ExportFrame& frame, const fs::path& target) {
  if (frame.color.empty()) {
    const int w = scene.intrinsics.color.width, h = scene.intrinsics.color.height;
    WriteBytes(target, EncodeJpeg(cv::Mat::zeros(h, w, CV_8UC3), 90));
    return;
  }
  std::error_code ec;
  fs::create_hard_link(frame.color, target, ec);
  if (ec) {
    fs::copy_file(frame.color, target, fs::copy_options::overwrite_existing, ec);
    if (ec) throw InputError(target.string(), "", "cannot be written: " + ec.message());
  }
}

std::string FlatFrameName(const ExportScene& scene, const ExportFrame& frame) {
  return scene.name + "_" + frame.frame.stem;
}

nlohmann::json Xywh(const PixelBox& b) {
  return {b.x_min, b.y_min, b.x_max - b.x_min, b.y_max - b.y_min};
}

std::vector<double> RowMajor(const Eigen::Matrix3d& m) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.push_back(m(r, c));
  return v;
}

std::string YamlQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

}  // namespace scenelabel
