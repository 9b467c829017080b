#include "scenelabel/io/camera_intrinsics.h"

#include "scenelabel/io/json_util.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace {
const char* kKnownKeys[] = {"intrinsic_matrix",
                            "width",
                            "height",
                            "depth_scale",
                            "depth_format",
                            "fps",
                            "depth_width",
                            "depth_height",
                            "camera_model",
                            "distortion_model",
                            "distortion_coefficients"};

int PositiveInt(const nlohmann::json& json, const std::string& key,
                const std::filesystem::path& path) {
  const int value = RequireInt(RequireField(json, key, path), key, path);
  if (value <= 0) {
    throw InputError(path.string(), "field '" + key + "'",
                     "expected a positive size, got " + std::to_string(value));
  }
  return value;
}
}  // namespace

PinholeCamera CameraIntrinsics::DepthCamera() const {
  if (depth_width <= 0 || depth_height <= 0) return color;
  return color.Scaled(depth_width, depth_height);
}

CameraIntrinsics ParseCameraIntrinsics(const nlohmann::json& json,
                                       const std::filesystem::path& path) {
  CameraIntrinsics out;
  const std::vector<double> m =
      RequireNumbers(RequireField(json, "intrinsic_matrix", path), 9, "intrinsic_matrix", path);
  // Column-major: [fx, 0, 0, 0, fy, 0, cx, cy, 1].
  if (m[1] != 0.0 || m[2] != 0.0 || m[3] != 0.0 || m[5] != 0.0 || m[8] != 1.0) {
    throw InputError(path.string(), "field 'intrinsic_matrix'",
                     "expected a column-major pinhole matrix [fx,0,0, 0,fy,0, cx,cy,1]");
  }
  out.color.fx = m[0];
  out.color.fy = m[4];
  out.color.cx = m[6];
  out.color.cy = m[7];
  out.color.width = PositiveInt(json, "width", path);
  out.color.height = PositiveInt(json, "height", path);
  if (out.color.fx <= 0 || out.color.fy <= 0) {
    throw InputError(path.string(), "field 'intrinsic_matrix'",
                     "expected positive focal lengths, got fx=" + FormatDouble(out.color.fx) +
                         " fy=" + FormatDouble(out.color.fy));
  }
  if (out.color.cx < 0 || out.color.cx > out.color.width || out.color.cy < 0 ||
      out.color.cy > out.color.height) {
    throw InputError(path.string(), "field 'intrinsic_matrix'",
                     "expected the principal point inside the " + std::to_string(out.color.width) +
                         "x" + std::to_string(out.color.height) + " image, got (" +
                         FormatDouble(out.color.cx) + ", " + FormatDouble(out.color.cy) + ")");
  }
  if (json.contains("depth_scale")) {
    out.depth_scale = RequireNumber(json["depth_scale"], "depth_scale", path);
    if (out.depth_scale <= 0) {
      throw InputError(path.string(), "field 'depth_scale'", "expected a positive number");
    }
  }
  if (json.contains("depth_format")) {
    if (!json["depth_format"].is_string()) {
      throw InputError(path.string(), "field 'depth_format'", "expected a string");
    }
    out.depth_format = json["depth_format"].get<std::string>();
  }
  if (json.contains("fps")) out.fps = RequireNumber(json["fps"], "fps", path);
  if (json.contains("depth_width") || json.contains("depth_height")) {
    out.depth_width = PositiveInt(json, "depth_width", path);
    out.depth_height = PositiveInt(json, "depth_height", path);
  }
  if (json.contains("camera_model") && json["camera_model"].is_string()) {
    out.camera_model = json["camera_model"].get<std::string>();
  }
  if (json.contains("distortion_model") && json["distortion_model"].is_string()) {
    out.distortion_model = json["distortion_model"].get<std::string>();
  }
  if (json.contains("distortion_coefficients")) {
    const auto& c = json["distortion_coefficients"];
    out.distortion_coefficients =
        RequireNumbers(c, c.is_array() ? c.size() : 0, "distortion_coefficients", path);
  }
  for (auto it = json.begin(); it != json.end(); ++it) {
    bool known = false;
    for (const char* key : kKnownKeys) known = known || it.key() == key;
    if (!known) out.extra[it.key()] = it.value();
  }
  return out;
}

CameraIntrinsics ReadCameraIntrinsics(const std::filesystem::path& path) {
  return ParseCameraIntrinsics(ReadJsonFile(path), path);
}

nlohmann::json CameraIntrinsicsToJson(const CameraIntrinsics& in) {
  nlohmann::json json = in.extra.is_object() ? in.extra : nlohmann::json::object();
  json["intrinsic_matrix"] = {in.color.fx, 0.0,         0.0,         0.0, in.color.fy,
                              0.0,         in.color.cx, in.color.cy, 1.0};
  json["width"] = in.color.width;
  json["height"] = in.color.height;
  json["depth_scale"] = in.depth_scale;
  json["depth_format"] = in.depth_format;
  json["fps"] = in.fps;
  if (in.depth_width > 0) {
    json["depth_width"] = in.depth_width;
    json["depth_height"] = in.depth_height;
  }
  if (!in.camera_model.empty()) json["camera_model"] = in.camera_model;
  if (!in.distortion_model.empty()) json["distortion_model"] = in.distortion_model;
  if (!in.distortion_coefficients.empty()) {
    json["distortion_coefficients"] = in.distortion_coefficients;
  }
  return json;
}

void WriteCameraIntrinsics(const std::filesystem::path& path, const CameraIntrinsics& in) {
  WriteJsonFile(path, CameraIntrinsicsToJson(in));
}

}  // namespace scenelabel
