#include "scenelabel/importers/frame_pairs.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "scenelabel/importers/scene_writer.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/progress.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

ImportResult WriteFramePairs(const FramePairImport& input, const fs::path& target,
                             const ImportOptions& options) {
  if (input.frames.empty()) {
    throw InputError(input.info.source_path, "", "expected at least one frame, found none");
  }
  std::vector<FramePair> kept;
  for (size_t i = 0; i < input.frames.size(); i += options.every) kept.push_back(input.frames[i]);
  const bool has_color = !kept.front().color.empty();
  for (const FramePair& pair : kept) {
    for (const fs::path& p : {pair.color, pair.depth}) {
      if (!p.empty() && !fs::exists(p)) throw InputError(p.string(), "", "file not found");
    }
  }

  const bool resize = options.width > 0;
  CameraIntrinsics intrinsics;
  intrinsics.color =
      resize ? input.color_camera.Scaled(options.width, options.height) : input.color_camera;
  if (!has_color) intrinsics.color = input.depth_camera;
  intrinsics.depth_width = input.depth_camera.width;
  intrinsics.depth_height = input.depth_camera.height;
  intrinsics.fps = input.fps;
  intrinsics.camera_model = "pinhole";

  SceneWriter writer(target, options.force, has_color, /*has_confidence=*/false);
  if (options.keep_annotations) writer.KeepExistingAnnotations();
  Progress progress("frames", static_cast<long long>(kept.size()));
  tbb::parallel_for(size_t{0}, kept.size(), [&](size_t i) {
    const FramePair& pair = kept[i];
    cv::Mat depth = ReadDepthPng(pair.depth, input.depth_camera.width, input.depth_camera.height);
    if (input.invalid_depth != 0) depth.setTo(0, depth == input.invalid_depth);
    if (input.depth_to_mm != 1.0) {
      cv::Mat scaled;
      depth.convertTo(scaled, CV_16U, input.depth_to_mm);  // rounds to nearest
      depth = scaled;
    }
    writer.WriteDepth(pair.record.frame, depth);
    if (has_color) {
      const fs::path out = writer.layout().ColorPath(FrameStem(pair.record.frame));
      if (!resize && pair.color.extension() == ".jpg") {
        // Already a JPEG of the right size: copy it bit for bit (after checking it decodes).
        ReadColorImage(pair.color, input.color_camera.width, input.color_camera.height);
        fs::copy_file(pair.color, out, fs::copy_options::overwrite_existing);
      } else {
        cv::Mat bgr =
            ReadColorImage(pair.color, input.color_camera.width, input.color_camera.height);
        if (resize) {
          cv::Mat resized;
          cv::resize(bgr, resized, cv::Size(options.width, options.height), 0, 0, cv::INTER_AREA);
          bgr = resized;
        }
        writer.WriteColor(pair.record.frame, bgr, options.jpeg_quality);
      }
    }
    progress.Advance();
  });

  std::vector<FrameRecord> records;
  records.reserve(kept.size());
  for (const FramePair& pair : kept) records.push_back(pair.record);
  CaptureInfo info = input.info;
  info.has_color = has_color;
  info.every = options.every;
  std::optional<std::vector<FrameRecord>> ground_truth;
  if (input.has_poses && input.poses_are_ground_truth) ground_truth = records;
  const bool use_poses = input.has_poses && !options.no_poses;
  info.pose_source = !use_poses                     ? PoseSource::kNone
                     : input.poses_are_ground_truth ? PoseSource::kGroundTruth
                                                    : PoseSource::kOdometry;
  if (input.write_extras) input.write_extras(writer.layout());
  writer.Finish(use_poses ? records : WithoutPoses(records), intrinsics, info, ground_truth);

  ImportResult result;
  result.scene = target;
  result.format = info.source_format;
  result.num_frames = static_cast<int>(kept.size());
  result.has_color = has_color;
  return result;
}

}  // namespace scenelabel
