#include "scenelabel/export/coco_rle.h"

#include "scenelabel/util/error.h"

namespace scenelabel {

std::vector<long long> MaskRuns(const cv::Mat& mask) {
  SL_CHECK(mask.type() == CV_8UC1);
  std::vector<long long> runs;
  bool current = false;
  long long length = 0;
  for (int col = 0; col < mask.cols; ++col) {
    for (int row = 0; row < mask.rows; ++row) {
      const bool v = mask.at<uint8_t>(row, col) != 0;
      if (v != current) {
        runs.push_back(length);
        length = 0;
        current = v;
      }
      ++length;
    }
  }
  runs.push_back(length);
  return runs;
}

std::string EncodeRleCounts(const std::vector<long long>& runs) {
  std::string s;
  for (size_t i = 0; i < runs.size(); ++i) {
    long long x = runs[i];
    if (i > 2) x -= runs[i - 2];
    bool more = true;
    while (more) {
      int c = static_cast<int>(x & 0x1f);
      x >>= 5;  // arithmetic shift: negative differences end in a run of ones
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

std::vector<long long> DecodeRleCounts(const std::string& counts) {
  std::vector<long long> runs;
  size_t p = 0;
  while (p < counts.size()) {
    long long x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      if (p >= counts.size() || k > 12)
        throw InputError("", "segmentation", "expected COCO RLE counts");
      const long long c = static_cast<long long>(counts[p]) - 48;
      if (c < 0 || c > 63) throw InputError("", "segmentation", "expected COCO RLE counts");
      x |= (c & 0x1f) << (5 * k);
      more = (c & 0x20) != 0;
      ++p;
      ++k;
      if (!more && (c & 0x10)) x |= -1LL << (5 * k);
    }
    if (runs.size() > 2) x += runs[runs.size() - 2];
    runs.push_back(x);
  }
  return runs;
}

cv::Mat RunsToMask(const std::vector<long long>& runs, int height, int width) {
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8UC1);
  long long pos = 0;
  const long long total = 1LL * height * width;
  bool value = false;
  for (long long run : runs) {
    if (run < 0 || pos + run > total)
      throw InputError("", "segmentation", "expected runs that fit the image");
    if (value) {
      for (long long i = pos; i < pos + run; ++i)
        mask.at<uint8_t>(static_cast<int>(i % height), static_cast<int>(i / height)) = 1;
    }
    pos += run;
    value = !value;
  }
  if (pos != total) throw InputError("", "segmentation", "expected runs covering the image");
  return mask;
}

}  // namespace scenelabel
