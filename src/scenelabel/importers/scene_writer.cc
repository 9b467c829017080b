#include "scenelabel/importers/scene_writer.h"

#include <set>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/stray_capture.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

SceneWriter::SceneWriter(const fs::path& target, bool overwrite, bool has_color,
                         bool has_confidence)
    : staged_(target, overwrite), layout_(staged_.path()) {
  if (has_color) CreateDirectories(layout_.ColorDir());
  CreateDirectories(layout_.DepthDir());
  if (has_confidence) CreateDirectories(layout_.ConfidenceDir());
}

void SceneWriter::WriteColor(int frame, const cv::Mat& bgr, int jpeg_quality) const {
  WriteJpeg(layout_.ColorPath(FrameStem(frame)), bgr, jpeg_quality);
}

void SceneWriter::WriteDepth(int frame, const cv::Mat& depth_mm) const {
  SL_CHECK(depth_mm.type() == CV_16UC1);
  WritePng(layout_.DepthPath(FrameStem(frame)), depth_mm);
}

void SceneWriter::WriteConfidence(int frame, const cv::Mat& confidence) const {
  WritePng(layout_.ConfidencePath(FrameStem(frame)), confidence);
}

void SceneWriter::Finish(const std::vector<FrameRecord>& frames, const CameraIntrinsics& intrinsics,
                         const CaptureInfo& info,
                         const std::optional<std::vector<FrameRecord>>& ground_truth) {
  WriteFramesCsv(layout_.FramesCsv(), frames);
  WriteCameraIntrinsics(layout_.Intrinsics(), intrinsics);
  WriteCaptureInfo(layout_.CaptureInfo(), info);
  if (ground_truth) {
    CreateDirectories(layout_.GroundTruthDir());
    WriteFramesCsv(layout_.GroundTruthFrames(), *ground_truth);
  }
  const SceneLayout existing(staged_.target());
  if (keep_annotations_ && fs::exists(existing.Annotations())) {
    ReadAnnotations(existing.Annotations());  // the user's file must be whole to be kept
    for (const fs::path& file :
         {existing.Annotations(), fs::path(existing.Annotations().string() + ".bak")}) {
      if (fs::exists(file))
        fs::copy_file(file, layout_.root / file.filename(), fs::copy_options::overwrite_existing);
    }
  }
  staged_.Commit();
  // The class list belongs to the dataset folder; an existing one is the user's and is kept.
  const fs::path dataset_metadata = staged_.target().parent_path() / "metadata.json";
  if (!metadata_source_.empty() && !fs::exists(dataset_metadata)) {
    WriteMetadata(dataset_metadata, ReadMetadata(metadata_source_));
  }
}

void SceneWriter::CopyCaptureExtras(const fs::path& capture, const std::vector<FrameRecord>& kept) {
  if (fs::exists(capture / "annotations.json")) {
    WriteAnnotations(layout_.Annotations(), ReadAnnotations(capture / "annotations.json"));
  }
  if (fs::exists(capture / "metadata.json")) {
    ReadMetadata(capture / "metadata.json");  // validate before the scene is committed
    metadata_source_ = capture / "metadata.json";
  }
  const fs::path truth = CaptureGroundTruth(capture).root;
  if (!fs::is_directory(truth)) return;
  std::set<std::string> stems;
  for (const FrameRecord& f : kept) stems.insert(FrameStem(f.frame));
  CreateDirectories(layout_.GroundTruthDir());
  for (const auto& entry : fs::directory_iterator(truth)) {
    const fs::path to = layout_.GroundTruthDir() / entry.path().filename();
    if (entry.path().filename() == "frames.csv") {
      std::vector<FrameRecord> rows;
      for (const FrameRecord& r : ReadFramesCsv(entry.path())) {
        if (stems.count(FrameStem(r.frame)) != 0) rows.push_back(r);
      }
      WriteFramesCsv(to, rows);
    } else if (entry.is_directory()) {
      CreateDirectories(to);
      for (const auto& file : fs::directory_iterator(entry.path())) {
        if (stems.count(file.path().stem().string()) != 0) {
          fs::copy_file(file.path(), to / file.path().filename());
        }
      }
    } else {
      fs::copy_file(entry.path(), to);
    }
  }
}

std::vector<FrameRecord> WithoutPoses(std::vector<FrameRecord> frames) {
  for (FrameRecord& f : frames) f.world_from_camera = Rigid3d();
  return frames;
}

PinholeCamera ReadIntrinsicsFile(const fs::path& path, int width, int height) {
  PinholeCamera camera;
  camera.width = width;
  camera.height = height;
  const std::string ext = path.extension().string();
  if (ext == ".json") {
    const nlohmann::json json = ReadJsonFile(path);
    if (json.contains("intrinsic_matrix")) {
      const CameraIntrinsics in = ParseCameraIntrinsics(json, path);
      return (in.color.width == width && in.color.height == height)
                 ? in.color
                 : in.color.Scaled(width, height);
    }
    camera.fx = RequireNumber(RequireField(json, "fx", path), "fx", path);
    camera.fy = RequireNumber(RequireField(json, "fy", path), "fy", path);
    const char* cx_key = json.contains("cx") ? "cx" : "x_offset";
    const char* cy_key = json.contains("cy") ? "cy" : "y_offset";
    camera.cx = RequireNumber(RequireField(json, cx_key, path), cx_key, path);
    camera.cy = RequireNumber(RequireField(json, cy_key, path), cy_key, path);
  } else {
    Eigen::Matrix3d k;
    if (ext == ".csv") {
      k = ReadCameraMatrixCsv(path);
    } else {
      std::vector<double> values;
      for (const std::string& field : SplitWhitespace(ReadTextFile(path))) {
        const auto v = ParseDouble(field);
        if (!v) {
          throw InputError(path.string(), "",
                           "expected a 3x3 matrix of numbers, got '" + field + "'");
        }
        values.push_back(*v);
      }
      if (values.size() != 9) {
        throw InputError(path.string(), "",
                         "expected a 3x3 matrix (9 numbers), got " + std::to_string(values.size()));
      }
      for (int i = 0; i < 9; ++i) k(i / 3, i % 3) = values[i];
    }
    camera.fx = k(0, 0);
    camera.fy = k(1, 1);
    camera.cx = k(0, 2);
    camera.cy = k(1, 2);
  }
  if (!camera.IsValid()) {
    throw InputError(path.string(), "", "expected positive focal lengths");
  }
  return camera;
}

}  // namespace scenelabel
