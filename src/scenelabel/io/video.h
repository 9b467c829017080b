// Video files through FFmpeg's libraries (in-process; FFmpeg types stay in video.cc).
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace scenelabel {

// Sequential decoder: frames come out in presentation order, as 8-bit BGR.
class VideoReader {
 public:
  struct Options {
    bool require_hevc = true;  // Stray captures are HEVC; anything else is rejected
    int output_width = 0;      // 0 = the video's own size; else frames are resized (area filter)
    int output_height = 0;
    int threads = 0;  // decoder threads, 0 = one per core
  };

  // Opens the file and its first video stream. Throws InputError naming the file when it is
  // missing, not a video, truncated, or (with require_hevc) not HEVC.
  VideoReader(const std::filesystem::path& path, const Options& options);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  int width() const;
  int height() const;
  double fps() const;
  // Frame count from the container index; -1 when the container does not say.
  long long frame_count() const;
  std::string codec_name() const;

  // Decodes the next frame into *bgr (reusing its buffer). Returns false at the end of the
  // stream. Throws InputError naming the file and frame on corrupt data.
  bool Read(cv::Mat* bgr);
  // Number of frames returned so far.
  long long frames_read() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// MP4 writer, HEVC (libx265) by default, used by `synth` to produce Stray-like captures.
class VideoWriter {
 public:
  struct Options {
    double fps = 30.0;
    int crf = 23;                      // x265 constant rate factor (lower = better quality)
    std::string preset = "ultrafast";  // x265 preset
    std::string encoder = "libx265";   // FFmpeg encoder name (tests use others)
  };
  VideoWriter(const std::filesystem::path& path, int width, int height, const Options& options);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Appends one 8-bit BGR frame of the writer's size.
  void Write(const cv::Mat& bgr);
  // Flushes the encoder and writes the file trailer. Called by the destructor if needed.
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scenelabel
