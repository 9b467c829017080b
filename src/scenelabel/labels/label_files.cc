#include "scenelabel/labels/label_files.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "scenelabel/io/image_io.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

void WriteFrameLabelFiles(const LabelsLayout& dir, const std::string& stem,
                          const FrameLabels& labels, const Annotations& annotations) {
  SL_CHECK(labels.instance.type() == CV_16UC1);
  WriteLabelPng(dir.InstancePng(stem), labels.instance);
  cv::Mat semantic(labels.instance.size(), CV_8UC1, cv::Scalar(0));
  for (int row = 0; row < semantic.rows; ++row) {
    const uint16_t* in = labels.instance.ptr<uint16_t>(row);
    uint8_t* out = semantic.ptr<uint8_t>(row);
    for (int col = 0; col < semantic.cols; ++col) {
      if (in[col] == 0) continue;
      const int class_id = annotations.boxes.at(in[col] - 1).class_id;
      out[col] = static_cast<uint8_t>(std::min(255, class_id + 1));
    }
  }
  WriteLabelPng(dir.SemanticPng(stem), semantic);

  std::ostringstream b2, b3, kp;
  b2 << kBbox2dHeader << "\n";
  b3 << Bbox3dHeader() << "\n";
  for (const BoxLabel& b : labels.boxes) {
    b2 << b.instance << ',' << b.class_id << ',' << b.visible_box.x_min << ','
       << b.visible_box.y_min << ',' << b.visible_box.x_max << ',' << b.visible_box.y_max << ','
       << b.amodal_box.x_min << ',' << b.amodal_box.y_min << ',' << b.amodal_box.x_max << ','
       << b.amodal_box.y_max << ',' << b.visible_pixels << ',' << FormatDouble(b.visible_fraction)
       << ',' << (b.truncated ? 1 : 0) << "\n";
    const Eigen::Vector3d& t = b.camera_from_box.translation;
    const Eigen::Quaterniond& q = b.camera_from_box.rotation;
    b3 << b.instance << ',' << b.class_id;
    for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w(), b.dimensions.x(),
                     b.dimensions.y(), b.dimensions.z()})
      b3 << ',' << FormatDouble(v);
    for (int c = 0; c < 8; ++c) {
      // A corner behind the camera has no projection: empty fields.
      if (b.corner_depths[c] > 0) {
        b3 << ',' << FormatDouble(b.corners[c].x()) << ',' << FormatDouble(b.corners[c].y());
      } else {
        b3 << ",,";
      }
    }
    b3 << "\n";
  }
  kp << kKeypointsHeader << "\n";
  for (const KeypointLabel& k : labels.keypoints) {
    if (!k.in_image) continue;
    kp << k.index << ',' << k.class_id << ',' << FormatDouble(k.pixel.x()) << ','
       << FormatDouble(k.pixel.y()) << ',' << FormatDouble(k.depth) << ',' << (k.visible ? 1 : 0)
       << "\n";
  }
  if (!annotations.rectangles.empty()) {
    std::ostringstream rc;
    rc << kRectanglesHeader << "\n";
    for (const RectangleLabel& r : labels.rectangles) {
      rc << r.index << ',' << r.class_id;
      for (const Eigen::Vector2d& c : r.corners)
        rc << ',' << FormatDouble(c.x()) << ',' << FormatDouble(c.y());
      rc << "\n";
    }
    WriteTextFile(dir.RectanglesCsv(stem), rc.str());
  }
  WriteTextFile(dir.Bbox2dCsv(stem), b2.str());
  WriteTextFile(dir.Bbox3dCsv(stem), b3.str());
  WriteTextFile(dir.KeypointsCsv(stem), kp.str());
}

std::vector<std::vector<int>> KeypointsPerBox(const Annotations& annotations) {
  std::vector<std::vector<int>> per_box(annotations.boxes.size());
  for (size_t k = 0; k < annotations.keypoints.size(); ++k) {
    int best = -1;
    for (size_t b = 0; b < annotations.boxes.size(); ++b) {
      const OrientedBox& box = annotations.boxes[b].box;
      if (box.Contains(annotations.keypoints[k].position) &&
          (best < 0 || box.Volume() < annotations.boxes[best].box.Volume()))
        best = static_cast<int>(b);
    }
    if (best >= 0) per_box[best].push_back(static_cast<int>(k));
  }
  return per_box;
}

void WriteInstancesJson(const fs::path& path, const Annotations& annotations,
                        const DatasetMetadata& metadata) {
  const std::vector<std::vector<int>> keypoints = KeypointsPerBox(annotations);
  nlohmann::json instances = nlohmann::json::array();
  for (size_t k = 0; k < annotations.boxes.size(); ++k) {
    const int class_id = annotations.boxes[k].class_id;
    const ClassInfo* info = metadata.Find(class_id);
    instances.push_back({{"value", k + 1},
                         {"class_id", class_id},
                         {"class_name", info ? info->name : ""},
                         {"annotation_index", k},
                         {"keypoints", keypoints[k]}});
  }
  WriteFileAtomic(path, nlohmann::json({{"instances", instances}}).dump(2) + "\n");
}

void WriteObjectMeshes(const LabelsLayout& labels, const LabelMesh& label_mesh,
                       const Annotations& annotations) {
  const Mesh& mesh = label_mesh.mesh;
  for (size_t k = 0; k < annotations.boxes.size(); ++k) {
    const OrientedBox& box = annotations.boxes[k].box;
    std::vector<char> mine(mesh.triangles.size(), 0);
    bool any = false;
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      if (label_mesh.owner[t] != static_cast<int32_t>(k)) continue;
      const Eigen::Vector3i& tri = mesh.triangles[t];
      const Eigen::Vector3f centroid =
          (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0f;
      mine[t] = box.Contains(centroid.cast<double>());
      any = any || mine[t];
    }
    if (!any) continue;
    Mesh object = mesh.SelectTriangles(mine);
    const Rigid3d box_from_world = box.WorldFromBox().Inverse();
    const Eigen::Matrix3f rotation = box_from_world.rotation.toRotationMatrix().cast<float>();
    for (Eigen::Vector3f& v : object.vertices)
      v = (box_from_world * v.cast<double>()).cast<float>();
    for (Eigen::Vector3f& n : object.normals) n = rotation * n;
    WriteMesh(labels.ObjectMesh(static_cast<int>(k)), object);
  }
}

}  // namespace scenelabel
