#include "scenelabel/labels/preview.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/io/video.h"
#include "scenelabel/labels/label_scene.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/progress.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

cv::Scalar ClassColor(int class_id) {
  // Hues spread by the golden angle, full saturation, bright.
  const double hue = std::fmod(class_id * 137.508 + 20.0, 360.0) / 60.0;
  const int sector = static_cast<int>(hue) % 6;
  const double f = hue - std::floor(hue);
  const double v = 255, p = 40, q = 40 + (255 - 40) * (1 - f), t = 40 + (255 - 40) * f;
  double r = v, g = t, b = p;
  switch (sector) {
    case 0:
      r = v;
      g = t;
      b = p;
      break;
    case 1:
      r = q;
      g = v;
      b = p;
      break;
    case 2:
      r = p;
      g = v;
      b = t;
      break;
    case 3:
      r = p;
      g = q;
      b = v;
      break;
    case 4:
      r = t;
      g = p;
      b = v;
      break;
    default:
      r = v;
      g = p;
      b = q;
      break;
  }
  return cv::Scalar(b, g, r);
}

void DrawLabels(const std::map<int, std::string>& names, PreviewFrame* f) {
  cv::Mat& img = f->bgr;
  SL_CHECK(img.type() == CV_8UC3 && f->instance.type() == CV_16UC1 &&
           img.size() == f->instance.size());
  const double s = img.cols / 640.0;  // line widths relative to a 640-pixel-wide image
  const int thick = std::max(1, static_cast<int>(std::lround(2 * s)));
  std::map<int, int> class_of;
  for (const Bbox2dRow& b : f->boxes) class_of[b.instance + 1] = b.class_id;
  // 1. Masks, tinted.
  for (int row = 0; row < img.rows; ++row) {
    const uint16_t* id = f->instance.ptr<uint16_t>(row);
    cv::Vec3b* px = img.ptr<cv::Vec3b>(row);
    for (int col = 0; col < img.cols; ++col) {
      if (!id[col]) continue;
      const auto it = class_of.find(id[col]);
      const cv::Scalar c = ClassColor(it == class_of.end() ? 0 : it->second);
      for (int k = 0; k < 3; ++k) px[col][k] = static_cast<uint8_t>(0.5 * px[col][k] + 0.5 * c[k]);
    }
  }
  // 2. 3D boxes: the 12 edges between corners differing in one axis bit.
  for (const Bbox3dRow& b : f->boxes_3d) {
    const cv::Scalar c = ClassColor(b.class_id) * 0.7;
    for (int i = 0; i < 8; ++i) {
      for (int bit = 0; bit < 3; ++bit) {
        const int j = i | (1 << bit);
        if (j == i || !b.corners[i].allFinite() || !b.corners[j].allFinite()) continue;
        cv::line(img, cv::Point2d(b.corners[i].x(), b.corners[i].y()),
                 cv::Point2d(b.corners[j].x(), b.corners[j].y()), c, std::max(1, thick / 2),
                 cv::LINE_AA);
      }
    }
  }
  // 3. 2D boxes and names.
  for (const Bbox2dRow& b : f->boxes) {
    const cv::Scalar c = ClassColor(b.class_id);
    cv::rectangle(img, cv::Point(b.visible.x_min, b.visible.y_min),
                  cv::Point(b.visible.x_max - 1, b.visible.y_max - 1), c, thick);
    const auto name = names.find(b.class_id);
    std::string text = name != names.end() && !name->second.empty()
                           ? name->second
                           : "class " + std::to_string(b.class_id);
    text += " #";
    text += std::to_string(b.instance);
    if (b.visible_fraction < 0.999) {
      text += ' ';
      text += std::to_string(static_cast<int>(100 * b.visible_fraction));
      text += '%';
    }
    const double font = 0.5 * s;
    int base = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, font, thick, &base);
    const cv::Point origin(b.visible.x_min, std::max(size.height + 2, b.visible.y_min - 3));
    cv::rectangle(img, origin + cv::Point(0, base),
                  origin + cv::Point(size.width, -size.height - 2), c, cv::FILLED);
    cv::putText(img, text, origin, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0),
                std::max(1, thick / 2), cv::LINE_AA);
  }
  // 4. Keypoints.
  for (const KeypointRow& k : f->keypoints) {
    const cv::Point p(static_cast<int>(std::lround(k.pixel.x())),
                      static_cast<int>(std::lround(k.pixel.y())));
    const int r = std::max(3, static_cast<int>(std::lround(4 * s)));
    cv::circle(img, p, r, ClassColor(k.class_id), k.visible ? cv::FILLED : thick, cv::LINE_AA);
    cv::circle(img, p, r, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
}

void PreviewOptions::Validate() const {
  if (every < 1) throw OptionError("every", "an integer >= 1");
  if (!(scale > 0.05 && scale <= 1)) throw OptionError("scale", "a factor in (0.05, 1]");
}

PreviewResult PreviewScene(const fs::path& scene, const PreviewOptions& options) {
  options.Validate();
  const SceneLayout layout(scene);
  const LabelsLayout labels = layout.Labels();
  const CameraIntrinsics intrinsics = ReadCameraIntrinsics(layout.Intrinsics());
  const int w = intrinsics.color.width, h = intrinsics.color.height;
  std::map<int, std::string> names;
  for (const LabelInstance& item : ReadInstancesJson(labels.InstancesJson()))
    names[item.class_id] = item.class_name;
  std::vector<std::string> stems;
  std::set<int> wanted(options.frames.begin(), options.frames.end());
  for (const LabelledFrame& f : LabelledFrames(labels.root))
    if (options.frames.empty() || wanted.erase(f.frame)) stems.push_back(f.stem);
  if (!wanted.empty())
    throw InputError(
        "--frames", "",
        "frame " + std::to_string(*wanted.begin()) + " has no labels in " + labels.root.string());
  std::vector<std::string> chosen;
  for (size_t j = 0; j < stems.size(); j += options.every) chosen.push_back(stems[j]);
  const bool has_color = fs::is_directory(layout.ColorDir());
  const fs::path out = options.out.empty() ? scene / "preview" : options.out;
  const bool mp4 = out.extension() == ".mp4";
  const int ow = std::max(2, 2 * static_cast<int>(std::lround(w * options.scale / 2)));
  const int oh = std::max(2, 2 * static_cast<int>(std::lround(h * options.scale / 2)));
  auto render = [&](const std::string& stem) {
    PreviewFrame f;
    f.bgr = has_color ? ReadColorImage(layout.ColorPath(stem), w, h)
                      : cv::Mat(cv::Mat::zeros(h, w, CV_8UC3));
    f.instance = ReadDepthPng(labels.InstancePng(stem), w, h);
    f.boxes = ReadBbox2dCsv(labels.Bbox2dCsv(stem));
    f.boxes_3d = ReadBbox3dCsv(labels.Bbox3dCsv(stem));
    if (fs::exists(labels.KeypointsCsv(stem)))
      f.keypoints = ReadKeypointsCsv(labels.KeypointsCsv(stem));
    DrawLabels(names, &f);
    cv::Mat small;
    cv::resize(f.bgr, small, cv::Size(ow, oh), 0, 0, cv::INTER_AREA);
    return small;
  };
  PreviewResult result;
  result.out = out;
  Progress progress("preview", static_cast<long long>(chosen.size()));
  if (mp4) {
    if (fs::exists(out) && fs::is_directory(out))
      throw InputError(out.string(), "", "expected a file name, got a folder");
    CreateDirectories(out.has_parent_path() ? out.parent_path() : fs::path("."));
    const fs::path temp = out.parent_path() / ("." + out.filename().string() + ".partial.mp4");
    {
      VideoWriter::Options vo;
      vo.fps = intrinsics.fps > 0 ? intrinsics.fps / options.every : 10.0;
      VideoWriter video(temp, ow, oh, vo);
      for (size_t b = 0; b < chosen.size(); b += 8) {  // decode 8 at a time, in parallel
        std::vector<cv::Mat> images(std::min<size_t>(8, chosen.size() - b));
        tbb::parallel_for(size_t{0}, images.size(),
                          [&](size_t i) { images[i] = render(chosen[b + i]); });
        for (const cv::Mat& m : images) {
          video.Write(m);
          progress.Advance();
        }
      }
      video.Close();
    }
    fs::rename(temp, out);
  } else {
    StagedDir staged(out, true);
    tbb::parallel_for(size_t{0}, chosen.size(), [&](size_t i) {
      WriteJpeg(staged.path() / (chosen[i] + ".jpg"), render(chosen[i]), 90);
      progress.Advance();
    });
    staged.Commit();
  }
  progress.Finish();
  result.frames = static_cast<int>(chosen.size());
  return result;
}

}  // namespace scenelabel
