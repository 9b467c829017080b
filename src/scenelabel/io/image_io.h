// Image files through OpenCV (cv::Mat is the image type above io). Readers validate type and size
// and throw InputError naming the file; writers throw when a file cannot be written.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace scenelabel {

// A uint16 single-channel PNG (depth in the scene's depth_scale units). expected_width/height of
// 0 skip the size check.
cv::Mat ReadDepthPng(const std::filesystem::path& path, int expected_width = 0,
                     int expected_height = 0);
// An 8-bit single-channel PNG (Stray confidence maps).
cv::Mat ReadGrayPng(const std::filesystem::path& path, int expected_width = 0,
                    int expected_height = 0);
// Any colour image OpenCV decodes, returned as 8-bit BGR.
cv::Mat ReadColorImage(const std::filesystem::path& path, int expected_width = 0,
                       int expected_height = 0);
// Decoded at 1/reduction of its size (1, 2, 4 or 8; JPEG decodes faster that way). width/height
// of the full-size image, when given, are checked.
cv::Mat ReadColorImageReduced(const std::filesystem::path& path, int reduction, int width = 0,
                              int height = 0);
// Only the size of an image file, from its header (JPEG and PNG), without decoding pixels.
cv::Size ReadImageSize(const std::filesystem::path& path);

// Encodes to memory, then writes (PNG: fast compression level; JPEG: given quality).
std::vector<unsigned char> EncodeJpeg(const cv::Mat& bgr, int quality);
void WritePng(const std::filesystem::path& path, const cv::Mat& image);
// For label images (large flat regions): zlib's run-length strategy, several times faster.
void WriteLabelPng(const std::filesystem::path& path, const cv::Mat& image);
void WriteJpeg(const std::filesystem::path& path, const cv::Mat& bgr, int quality);
void WriteBytes(const std::filesystem::path& path, const std::vector<unsigned char>& bytes);

// Stray's pre-2022 depth: a .npy array of float32/float64 metres or uint16 millimetres, 2D.
// Returned as uint16 millimetres (0 where invalid).
cv::Mat ReadNpyDepth(const std::filesystem::path& path);

}  // namespace scenelabel
