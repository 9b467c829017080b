// One export format's writer, behind the interface `ExportDataset` (export.h) drives. A new
// format is one new file with an Exporter subclass and one line in registry.cc.
//
// Call order: Begin once; then per scene BeginScene, WriteFrame for every frame (in parallel,
// in any order), AddFrame for every frame (serially, in frame order, with what its WriteFrame
// returned), EndScene; Finish once. Everything goes under ExportDataset::root, the staging
// folder that is renamed into place when Finish returns.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "scenelabel/geometry/pixel_box.h"
#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/label_files.h"
#include "scenelabel/io/reports.h"
#include "scenelabel/io/scene_layout.h"

namespace scenelabel {

struct ExportClass {
  int class_id = 0;
  std::string name;
  int index = 0;          // 0..n-1 in class_id order (YOLO's class index)
  int num_keypoints = 0;  // the most keypoints any box of this class has
};

// A labelled scene, as its labels/ folder and camera describe it.
struct ExportScene {
  SceneLayout layout{""};
  std::string name;   // the scene folder's name
  std::string split;  // "train" or "val"
  int index = 0;      // 0-based position in the dataset (sorted by name)
  CameraIntrinsics intrinsics;
  bool has_color = true;
  std::vector<LabelInstance> instances;  // labels/instances.json
  std::vector<LabelledFrame> frames;     // the frames to export
  std::vector<DroppedFrame> dropped;     // frames `label` left out

  const LabelInstance* Instance(int instance) const;  // by box index; null when unknown
};

// One object of one frame (a row of bbox_2d with at least one visible pixel).
struct ExportObject {
  int instance = 0;  // box index
  int class_id = 0;
  long long area = 0;  // visible pixels
  PixelBox box, amodal;
  double visible_fraction = 1.0;
  bool truncated = false;
  cv::Mat mask;           // CV_8UC1, 1 = visible pixel of this object; released after WriteFrame
  bool has_pose = false;  // bbox_3d has the object
  Rigid3d camera_from_box;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  // x, y, v per keypoint of its class (ExportClass::num_keypoints): v = 2 visible, 1 in the image
  // but hidden, 0 not in the image (then x = y = 0).
  std::vector<double> keypoints;
  int num_keypoints = 0;  // those with v > 0
};

struct ExportFrame {
  LabelledFrame frame;
  std::filesystem::path color;  // the colour image; empty for a depth-only scene
  std::vector<ExportObject> objects;
};

struct ExportDataset {
  std::filesystem::path root;       // write here (the staging folder)
  std::filesystem::path out;        // where it will be (for paths written into files)
  std::vector<std::string> splits;  // "train", and "val" when any scene is in val
  std::vector<ExportClass> classes;
  const std::vector<ExportScene>* scenes = nullptr;

  const ExportClass* FindClass(int class_id) const;  // nullptr when there is none
  const ExportClass& Class(int class_id) const;      // SL_CHECKs that it exists
};

// What one WriteFrame wrote: the objects (indices into ExportFrame::objects) that went into the
// export, and anything the format keeps for AddFrame.
// (The implicit moves of nlohmann::json are not noexcept.)
// NOLINTNEXTLINE(bugprone-exception-escape)
struct WrittenFrame {
  std::vector<int> objects;
  nlohmann::json data;
};

class Exporter {
 public:
  virtual ~Exporter() = default;
  virtual void Begin(const ExportDataset& dataset) { dataset_ = &dataset; }
  virtual void BeginScene(const ExportScene& /*scene*/) {}
  // Thread-safe: writes only this frame's own files.
  virtual WrittenFrame WriteFrame(const ExportScene& scene, const ExportFrame& frame) const = 0;
  virtual void AddFrame(const ExportScene& /*scene*/, const ExportFrame& /*frame*/,
                        const WrittenFrame& /*written*/) {}
  virtual void EndScene(const ExportScene& /*scene*/) {}
  virtual void Finish() {}

 protected:
  const ExportDataset& dataset() const { return *dataset_; }

 private:
  const ExportDataset* dataset_ = nullptr;
};

// Indices of all objects of a frame (what most formats write).
std::vector<int> AllObjects(const ExportFrame& frame);

}  // namespace scenelabel
