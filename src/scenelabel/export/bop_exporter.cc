// bop: the BOP 6D pose layout (bop_toolkit's reader conventions):
//   models/obj_<id>.ply        each labelled object's own geometry (labels/objects/, the box's
//                              re-fused triangles) in its box frame, millimetres
//   models/models_info.json    per obj_id: diameter, min_x/y/z, size_x/y/z (mm), and our
//                              class_id, name, scene and instance
//   <split>/<scene id>/scene_camera.json   cam_K (row-major), depth_scale (depth PNG unit, mm)
//   <split>/<scene id>/scene_gt.json       obj_id, cam_R_m2c, cam_t_m2c (mm) per object
//   <split>/<scene id>/scene_gt_info.json  bbox_obj, bbox_visib, px_count_all, px_count_visib,
//                                          visib_fract
//   <split>/<scene id>/rgb/<im>.jpg, depth/<im>.png (uint16 mm at the colour size, nearest
//   depth pixel), mask/<im>_<gt>.png (the object's whole silhouette: the model drawn alone, with
//   its visible pixels), mask_visib/<im>_<gt>.png (its visible pixels)
// obj_id numbers the objects of the whole dataset from 1 (scene by scene, box by box): each
// object has its own model. The box frame is the model frame.
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "scenelabel/export/export_files.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/render/rasterizer.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

// The diameter of a point set: the largest distance between two of its points, taken over the
// points extreme along 256 directions (within a fraction of a percent of the exact value).
double Diameter(const std::vector<Eigen::Vector3f>& points) {
  std::vector<Eigen::Vector3f> extreme;
  const int n = 256;
  for (int i = 0; i < n; ++i) {
    // Fibonacci sphere directions.
    const double z = 1.0 - (2.0 * i + 1.0) / n, r = std::sqrt(1.0 - z * z),
                 phi = 2.399963229728653 * i;
    const Eigen::Vector3f d(static_cast<float>(r * std::cos(phi)),
                            static_cast<float>(r * std::sin(phi)), static_cast<float>(z));
    size_t best = 0;
    for (size_t p = 1; p < points.size(); ++p)
      if (points[p].dot(d) > points[best].dot(d)) best = p;
    extreme.push_back(points[best]);
  }
  double diameter = 0;
  for (size_t a = 0; a < extreme.size(); ++a)
    for (size_t b = a + 1; b < extreme.size(); ++b)
      diameter = std::max(diameter, static_cast<double>((extreme[a] - extreme[b]).norm()));
  return diameter;
}

class BopExporter : public Exporter {
 public:
  void Begin(const ExportDataset& dataset) override {
    Exporter::Begin(dataset);
    CreateDirectories(dataset.root / "models");
    for (const std::string& split : dataset.splits) CreateDirectories(dataset.root / split);
    int next = 1;
    for (const ExportScene& scene : *dataset.scenes)
      for (const LabelInstance& inst : scene.instances)
        obj_ids_[{scene.index, inst.value - 1}] = next++;
  }

  void BeginScene(const ExportScene& scene) override {
    const fs::path dir = SceneDir(scene);
    for (const char* sub : {"rgb", "depth", "mask", "mask_visib"}) CreateDirectories(dir / sub);
    scene_camera_ = nlohmann::json::object();
    scene_gt_ = nlohmann::json::object();
    scene_gt_info_ = nlohmann::json::object();
    models_.clear();
    for (const LabelInstance& inst : scene.instances) WriteModel(scene, inst);
  }

  WrittenFrame WriteFrame(const ExportScene& scene, const ExportFrame& frame) const override {
    const fs::path dir = SceneDir(scene);
    const std::string im = ImageStem(frame);
    PlaceImage(scene, frame, dir / "rgb" / (im + ".jpg"));
    WriteDepth(scene, frame, dir / "depth" / (im + ".png"));
    WrittenFrame written;
    written.data = nlohmann::json::array();
    for (size_t i = 0; i < frame.objects.size(); ++i) {
      const ExportObject& o = frame.objects[i];
      if (!o.has_pose) continue;
      const std::string gt = FrameStem(static_cast<int>(written.objects.size()));
      std::string mask_name = im;
      mask_name.append("_").append(gt).append(".png");
      WriteLabelPng(dir / "mask_visib" / mask_name, o.mask * 255);
      const cv::Mat whole = WholeMask(scene, o);
      WriteLabelPng(dir / "mask" / mask_name, whole * 255);
      written.data.push_back(cv::countNonZero(whole));
      written.objects.push_back(static_cast<int>(i));
    }
    return written;
  }

  void AddFrame(const ExportScene& scene, const ExportFrame& frame,
                const WrittenFrame& written) override {
    const std::string im = std::to_string(frame.frame.frame);
    scene_camera_[im] = {{"cam_K", RowMajor(scene.intrinsics.color.K())},
                         {"depth_scale", DepthScale(scene)}};
    nlohmann::json gt = nlohmann::json::array(), info = nlohmann::json::array();
    for (size_t g = 0; g < written.objects.size(); ++g) {
      const ExportObject& o = frame.objects[written.objects[g]];
      const Eigen::Vector3d t = 1000.0 * o.camera_from_box.translation;
      gt.push_back({{"obj_id", obj_ids_.at({scene.index, o.instance})},
                    {"cam_R_m2c", RowMajor(o.camera_from_box.rotation.toRotationMatrix())},
                    {"cam_t_m2c", {t.x(), t.y(), t.z()}},
                    {"instance", o.instance},
                    {"class_id", o.class_id},
                    {"box_dimensions_mm",
                     {1000 * o.dimensions.x(), 1000 * o.dimensions.y(), 1000 * o.dimensions.z()}}});
      const long long all = std::max<long long>(o.area, written.data[g].get<long long>());
      info.push_back({{"bbox_obj", Xywh(o.amodal)},
                      {"bbox_visib", Xywh(o.box)},
                      {"px_count_all", all},
                      {"px_count_visib", o.area},
                      {"px_count_valid", o.area},
                      {"visib_fract", o.visible_fraction}});
    }
    scene_gt_[im] = gt;
    scene_gt_info_[im] = info;
  }

  void EndScene(const ExportScene& scene) override {
    const fs::path dir = SceneDir(scene);
    WriteJsonFile(dir / "scene_camera.json", scene_camera_);
    WriteJsonFile(dir / "scene_gt.json", scene_gt_);
    WriteJsonFile(dir / "scene_gt_info.json", scene_gt_info_);
  }

  void Finish() override {
    WriteJsonFile(dataset().root / "models" / "models_info.json", models_info_);
  }

 private:
  struct Model {
    std::unique_ptr<Rasterizer> rasterizer;  // the model in metres, for its whole mask
  };

  fs::path SceneDir(const ExportScene& scene) const {
    return dataset().root / scene.split / FrameStem(scene.index + 1);
  }
  static std::string ImageStem(const ExportFrame& frame) { return FrameStem(frame.frame.frame); }
  // Depth PNG values are in 1 / depth_scale metres; BOP's depth_scale is the mm per unit.
  static double DepthScale(const ExportScene& scene) {
    return 1000.0 / scene.intrinsics.depth_scale;
  }

  // models/obj_<id>.ply in mm and its models_info entry, from labels/objects/<k>.ply.
  void WriteModel(const ExportScene& scene, const LabelInstance& inst) {
    const fs::path source = scene.layout.Labels().ObjectMesh(inst.value - 1);
    if (!fs::exists(source)) {
      throw InputError(source.string(), "",
                       "expected the object's geometry (labels of an older "
                       "`scenelabel label`? run it again)");
    }
    Mesh mesh = ReadMesh(source);
    const int obj_id = obj_ids_.at({scene.index, inst.value - 1});
    models_[inst.value - 1].rasterizer = std::make_unique<Rasterizer>(mesh);
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
    for (Eigen::Vector3f& v : mesh.vertices) {
      v *= 1000.0f;
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    WriteMesh(dataset().root / "models" / ("obj_" + FrameStem(obj_id) + ".ply"), mesh);
    models_info_[std::to_string(obj_id)] = {{"diameter", Diameter(mesh.vertices)},
                                            {"min_x", lo.x()},
                                            {"min_y", lo.y()},
                                            {"min_z", lo.z()},
                                            {"size_x", hi.x() - lo.x()},
                                            {"size_y", hi.y() - lo.y()},
                                            {"size_z", hi.z() - lo.z()},
                                            {"class_id", inst.class_id},
                                            {"name", dataset().Class(inst.class_id).name},
                                            {"scene", scene.name},
                                            {"instance", inst.value - 1}};
  }

  // The object's whole silhouette in the frame: its model drawn alone, joined with its visible
  // pixels (CV_8UC1, 1 inside). The label's colour snap may put the visible outline a pixel or
  // three outside the model's, and mask_visib must lie within mask.
  cv::Mat WholeMask(const ExportScene& scene, const ExportObject& o) const {
    cv::Mat mask = ModelMask(scene, o);
    if (o.mask.size() == mask.size()) mask |= o.mask;
    return mask;
  }

  // The model drawn alone (CV_8UC1, 1 inside).
  cv::Mat ModelMask(const ExportScene& scene, const ExportObject& o) const {
    const PinholeCamera& camera = scene.intrinsics.color;
    cv::Mat mask = cv::Mat::zeros(camera.height, camera.width, CV_8UC1);
    const auto model = models_.find(o.instance);
    if (model == models_.end()) return mask;
    RasterImage& image = images_.local();
    if (image.width != camera.width || image.height != camera.height)
      image.Reset(camera.width, camera.height);
    // The amodal box bounds the in-box geometry's own mask; a pixel of margin covers centroids
    // that fall just outside it.
    PixelWindow window{std::max(0, o.amodal.x_min - 2), std::max(0, o.amodal.y_min - 2),
                       std::min(camera.width, o.amodal.x_max + 2),
                       std::min(camera.height, o.amodal.y_max + 2)};
    if (window.col1 <= window.col0 || window.row1 <= window.row0) return mask;
    image.Clear(window);
    model->second.rasterizer->Render(camera, o.camera_from_box.Inverse(), &image, &window);
    for (int row = window.row0; row < window.row1; ++row)
      for (int col = window.col0; col < window.col1; ++col)
        if (image.triangle[image.Index(row, col)] >= 0) mask.at<uint8_t>(row, col) = 1;
    return mask;
  }

  // depth/<im>.png: the frame's depth PNG resized to the colour size (nearest pixel).
  static void WriteDepth(const ExportScene& scene, const ExportFrame& frame,
                         const fs::path& target) {
    const fs::path source = scene.layout.DepthPath(frame.frame.stem);
    const cv::Mat depth = ReadDepthPng(source);
    cv::Mat full;
    cv::resize(depth, full, cv::Size(scene.intrinsics.color.width, scene.intrinsics.color.height),
               0, 0, cv::INTER_NEAREST);
    WriteLabelPng(target, full);
  }

  std::map<std::pair<int, int>, int> obj_ids_;  // (scene index, instance) -> obj_id
  std::map<int, Model> models_;                 // of the current scene, by instance
  mutable tbb::enumerable_thread_specific<RasterImage> images_;
  nlohmann::json scene_camera_, scene_gt_, scene_gt_info_;
  nlohmann::json models_info_ = nlohmann::json::object();
};

}  // namespace

std::unique_ptr<Exporter> MakeBopExporter() { return std::make_unique<BopExporter>(); }

}  // namespace scenelabel
