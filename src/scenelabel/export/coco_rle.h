// COCO's run-length mask encoding, as pycocotools writes it: runs over the mask in column-major
// order, starting with a run of zeros, each count after the second stored as the difference to
// the count two before, written 5 bits per character (offset 48, bit 0x20 = more follows).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace scenelabel {

// Runs of `mask` (CV_8UC1, nonzero = inside), column-major, starting with zeros.
std::vector<long long> MaskRuns(const cv::Mat& mask);
std::string EncodeRleCounts(const std::vector<long long>& runs);
// Throws InputError (naming nothing) on a malformed string.
std::vector<long long> DecodeRleCounts(const std::string& counts);
// The mask of `runs` at height x width (CV_8UC1, 1 inside).
cv::Mat RunsToMask(const std::vector<long long>& runs, int height, int width);

}  // namespace scenelabel
