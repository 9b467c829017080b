// Stray Scanner raw captures (FORMATS.md §1).
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <set>

#include "scenelabel/importers/importers_internal.h"
#include "scenelabel/importers/scene_writer.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/stray_capture.h"
#include "scenelabel/io/video.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/progress.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

// Stray Scanner records colour at 1920x1440; the camera matrix is for that size.
constexpr int kStrayVideoWidth = 1920;
constexpr int kStrayVideoHeight = 1440;

struct StrayFiles {
  fs::path root;
  std::vector<FrameRecord> odometry;
  Eigen::Matrix3d camera_matrix;
  bool npy_depth = false;
  bool has_confidence = false;
  bool has_video = false;
};

std::string ListFrames(const std::vector<int>& frames) {
  std::string out;
  for (size_t i = 0; i < frames.size() && i < 5; ++i) out += (i ? ", " : "") + FrameStem(frames[i]);
  if (frames.size() > 5) out += ", ... (" + std::to_string(frames.size()) + " in all)";
  return out;
}

// Every odometry row has a file dir/<stem><ext> and there are no others.
void CheckPerFrameFolder(const fs::path& dir, const std::string& ext,
                         const std::vector<FrameRecord>& odometry, const fs::path& odometry_path) {
  std::set<int> on_disk;
  std::vector<std::string> foreign;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file() || entry.path().extension() != ext) continue;
    const auto index = ParseInt(entry.path().stem().string());
    if (!index) {
      foreign.push_back(entry.path().filename().string());
      continue;
    }
    on_disk.insert(static_cast<int>(*index));
  }
  std::vector<int> missing;
  for (const FrameRecord& r : odometry) {
    if (on_disk.erase(r.frame) == 0) missing.push_back(r.frame);
  }
  if (!missing.empty()) {
    throw InputError(dir.string(), "",
                     "expected one file per row of " + odometry_path.string() + " (" +
                         std::to_string(odometry.size()) + "), missing frames " +
                         ListFrames(missing));
  }
  if (!on_disk.empty() || !foreign.empty()) {
    const std::vector<int> extra(on_disk.begin(), on_disk.end());
    throw InputError(dir.string(), "",
                     "expected only the " + std::to_string(odometry.size()) + " frames of " +
                         odometry_path.string() + ", got extra " +
                         (extra.empty() ? foreign.front() : "frames " + ListFrames(extra)));
  }
}

StrayFiles InspectStray(const fs::path& root, const ImportOptions& options) {
  StrayFiles files;
  files.root = root;
  files.camera_matrix = ReadCameraMatrixCsv(root / "camera_matrix.csv");
  files.odometry = ReadStrayOdometry(root / "odometry.csv", options.fps);
  if (files.odometry.empty()) {
    throw InputError((root / "odometry.csv").string(), "", "expected at least one row, got none");
  }
  const fs::path depth_dir = root / "depth";
  if (!fs::is_directory(depth_dir)) throw InputError(depth_dir.string(), "", "folder not found");
  bool any_png = false;
  for (const auto& entry : fs::directory_iterator(depth_dir)) {
    any_png = any_png || entry.path().extension() == ".png";
    files.npy_depth = files.npy_depth || entry.path().extension() == ".npy";
  }
  files.npy_depth = files.npy_depth && !any_png;
  CheckPerFrameFolder(depth_dir, files.npy_depth ? ".npy" : ".png", files.odometry,
                      root / "odometry.csv");
  files.has_confidence = fs::is_directory(root / "confidence");
  if (files.has_confidence) {
    CheckPerFrameFolder(root / "confidence", ".png", files.odometry, root / "odometry.csv");
  }
  files.has_video = fs::exists(root / "rgb.mp4");
  return files;
}

cv::Mat LoadDepth(const StrayFiles& files, int frame, const cv::Size& expected) {
  const fs::path dir = files.root / "depth";
  cv::Mat depth = files.npy_depth ? ReadNpyDepth(dir / (FrameStem(frame) + ".npy"))
                                  : ReadDepthPng(dir / (FrameStem(frame) + ".png"));
  if (expected.width > 0 && depth.size() != expected) {
    throw InputError((dir / FrameStem(frame)).string() + (files.npy_depth ? ".npy" : ".png"), "",
                     "expected " + std::to_string(expected.width) + "x" +
                         std::to_string(expected.height) + " like frame " +
                         FrameStem(files.odometry.front().frame) + ", got " +
                         std::to_string(depth.cols) + "x" + std::to_string(depth.rows));
  }
  return depth;
}

// Depth and confidence of the kept frames, in parallel. Depth is zeroed where confidence is
// below the threshold and where it is under 10 mm, as Stray's importer does.
void WriteDepthFrames(const StrayFiles& files, const std::vector<FrameRecord>& kept,
                      const cv::Size& depth_size, const ImportOptions& options,
                      const SceneWriter& writer) {
  Progress progress("depth", static_cast<long long>(kept.size()));
  tbb::parallel_for(size_t{0}, kept.size(), [&](size_t i) {
    const int frame = kept[i].frame;
    cv::Mat depth = LoadDepth(files, frame, depth_size);
    depth.setTo(0, depth < 10);
    if (files.has_confidence) {
      const cv::Mat confidence = ReadGrayPng(
          files.root / "confidence" / (FrameStem(frame) + ".png"), depth.cols, depth.rows);
      depth.setTo(0, confidence < options.confidence);
      writer.WriteConfidence(frame, confidence);
    }
    writer.WriteDepth(frame, depth);
    progress.Advance();
  });
}

// Decodes rgb.mp4 once, in order; frames whose row is kept are encoded as JPEG in parallel while
// the decoder (itself threaded) goes on. At most a few frames are in flight: memory stays bounded.
void WriteColorFrames(const fs::path& video_path, const std::vector<FrameRecord>& odometry,
                      const std::vector<bool>& keep, const ImportOptions& options,
                      VideoReader* video, const SceneWriter& writer) {
  Progress progress("colour", static_cast<long long>(std::count(keep.begin(), keep.end(), true)));
  size_t next_row = 0;
  struct Item {
    cv::Mat bgr;
    int frame = 0;
  };
  tbb::parallel_pipeline(
      /*max_number_of_live_tokens=*/6,
      tbb::make_filter<void, Item*>(
          tbb::filter_mode::serial_in_order,
          [&](tbb::flow_control& fc) -> Item* {
            while (true) {
              auto item = std::make_unique<Item>();
              if (!video->Read(&item->bgr)) {
                if (next_row != odometry.size()) {
                  throw InputError(video_path.string(), "",
                                   "expected " + std::to_string(odometry.size()) +
                                       " frames (one per odometry.csv row), got " +
                                       std::to_string(next_row) + "; frames " +
                                       FrameStem(odometry[next_row].frame) +
                                       " onwards have no video frame");
                }
                fc.stop();
                return nullptr;
              }
              if (next_row >= odometry.size()) {
                throw InputError(video_path.string(), "",
                                 "expected " + std::to_string(odometry.size()) +
                                     " frames (one per odometry.csv row), got more");
              }
              const size_t row = next_row++;
              if (!keep[row]) continue;
              item->frame = odometry[row].frame;
              return item.release();
            }
          }) &
          tbb::make_filter<Item*, void>(tbb::filter_mode::parallel, [&](Item* raw) {
            std::unique_ptr<Item> item(raw);
            writer.WriteColor(item->frame, item->bgr, options.jpeg_quality);
            progress.Advance();
          }));
}

}  // namespace

bool LooksLikeStray(const fs::path& capture) {
  return fs::exists(capture / "odometry.csv") && fs::exists(capture / "camera_matrix.csv") &&
         fs::is_directory(capture / "depth");
}

namespace {

// Opens rgb.mp4 and checks that it has one frame per odometry row.
std::unique_ptr<VideoReader> OpenStrayVideo(const fs::path& capture, const StrayFiles& files,
                                            const ImportOptions& options) {
  const fs::path video_path = capture / "rgb.mp4";
  VideoReader::Options video_options;
  video_options.output_width = options.width;
  video_options.output_height = options.height;
  auto video = std::make_unique<VideoReader>(video_path, video_options);
  const long long n = video->frame_count();
  const size_t rows = files.odometry.size();
  if (n >= 0 && n != static_cast<long long>(rows)) {
    throw InputError(
        video_path.string(), "",
        "expected " + std::to_string(rows) + " frames (one per row of " +
            (capture / "odometry.csv").string() + "), got " + std::to_string(n) +
            (n < static_cast<long long>(rows)
                 ? "; frames " + FrameStem(files.odometry[n].frame) + " onwards have no video frame"
                 : ""));
  }
  return video;
}

// A depth-only capture's frame rate: the median step between odometry timestamps, else `fps`.
double FpsFromOdometry(const std::vector<FrameRecord>& odometry, double fps) {
  if (odometry.size() < 2 || odometry.back().timestamp <= odometry.front().timestamp) return fps;
  std::vector<double> steps;
  for (size_t i = 1; i < odometry.size(); ++i)
    steps.push_back(odometry[i].timestamp - odometry[i - 1].timestamp);
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  return steps[steps.size() / 2] > 0 ? std::round(1.0 / steps[steps.size() / 2]) : fps;
}

// The scene's cameras: camera_matrix.csv (or --intrinsics) at the video's size, scaled to the
// imported colour size; for a depth-only capture the colour camera is the depth camera itself.
CameraIntrinsics StrayIntrinsics(const StrayFiles& files, const ImportOptions& options,
                                 const VideoReader* video, const cv::Size& depth_size, double fps) {
  const int video_width = video ? video->width() : kStrayVideoWidth;
  const int video_height = video ? video->height() : kStrayVideoHeight;
  PinholeCamera video_camera;
  video_camera.width = video_width;
  video_camera.height = video_height;
  video_camera.fx = files.camera_matrix(0, 0);
  video_camera.fy = files.camera_matrix(1, 1);
  video_camera.cx = files.camera_matrix(0, 2);
  video_camera.cy = files.camera_matrix(1, 2);
  if (!options.intrinsics.empty()) {
    video_camera = ReadIntrinsicsFile(options.intrinsics, video_width, video_height);
  }
  CameraIntrinsics intrinsics;
  if (video) {
    intrinsics.color =
        (options.width > 0) ? video_camera.Scaled(options.width, options.height) : video_camera;
  } else {
    intrinsics.color = video_camera.Scaled(depth_size.width, depth_size.height);
  }
  intrinsics.depth_width = depth_size.width;
  intrinsics.depth_height = depth_size.height;
  intrinsics.fps = fps;
  intrinsics.camera_model = "pinhole";
  return intrinsics;
}

}  // namespace

ImportResult ImportStray(const fs::path& capture, const fs::path& target,
                         const ImportOptions& options) {
  const StrayFiles files = InspectStray(capture, options);
  std::unique_ptr<VideoReader> video;
  double fps = options.fps;
  if (files.has_video) {
    video = OpenStrayVideo(capture, files, options);
    if (video->fps() > 0) fps = video->fps();
  } else {
    fps = FpsFromOdometry(files.odometry, fps);
    LogWarning((capture / "rgb.mp4").string() +
               " not found: importing a depth-only scene (no colour images)");
  }

  std::vector<bool> keep(files.odometry.size());
  std::vector<FrameRecord> kept;
  for (size_t i = 0; i < files.odometry.size(); ++i) {
    keep[i] = i % options.every == 0;
    if (keep[i]) kept.push_back(files.odometry[i]);
  }
  const cv::Mat first_depth = LoadDepth(files, files.odometry.front().frame, cv::Size());
  const CameraIntrinsics intrinsics =
      StrayIntrinsics(files, options, video.get(), first_depth.size(), fps);

  SceneWriter writer(target, options.force, files.has_video, files.has_confidence);
  if (options.keep_annotations) writer.KeepExistingAnnotations();
  WriteDepthFrames(files, kept, first_depth.size(), options, writer);
  if (video)
    WriteColorFrames(capture / "rgb.mp4", files.odometry, keep, options, video.get(), writer);

  writer.CopyCaptureExtras(capture, kept);
  CaptureInfo info;
  info.source_format = "stray";
  info.source_path = fs::absolute(capture).string();
  info.pose_source = options.no_poses ? PoseSource::kNone : PoseSource::kOdometry;
  info.gravity_aligned = !options.no_poses;
  info.has_color = files.has_video;
  info.every = options.every;
  info.confidence_threshold = files.has_confidence ? options.confidence : -1;
  writer.Finish(options.no_poses ? WithoutPoses(kept) : kept, intrinsics, info, std::nullopt);

  ImportResult result;
  result.scene = target;
  result.format = "stray";
  result.num_frames = static_cast<int>(kept.size());
  result.has_color = files.has_video;
  return result;
}

}  // namespace scenelabel
