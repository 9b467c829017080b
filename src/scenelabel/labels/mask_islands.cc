#include "scenelabel/labels/mask_islands.h"

#include <algorithm>
#include <map>
#include <opencv2/imgproc.hpp>

#include "scenelabel/util/error.h"

namespace scenelabel {

void IslandOptions::Validate() const {
  if (min_pixels < 0 || min_pixels > 100000) throw OptionError("min_pixels", "pixels in 0..100000");
  if (!(min_fraction >= 0 && min_fraction <= 0.5))
    throw OptionError("min_fraction", "a fraction in 0..0.5");
}

namespace {

// The label most common on the ring of pixels around the piece `rect` of `pieces` (value i) holds,
// other than `id`; 0 (none) when the ring holds nothing else.
uint16_t SurroundingLabel(const cv::Mat& instance, const cv::Mat& pieces, int i,
                          const cv::Rect& rect, uint16_t id) {
  const cv::Rect ring_rect = cv::Rect(rect.x - 1, rect.y - 1, rect.width + 2, rect.height + 2) &
                             cv::Rect(0, 0, instance.cols, instance.rows);
  const cv::Mat piece = pieces(ring_rect) == i;
  cv::Mat ring;
  cv::dilate(piece, ring, cv::Mat());
  ring &= ~piece;
  std::map<uint16_t, int> votes;
  for (int r = 0; r < ring_rect.height; ++r) {
    const uint8_t* m = ring.ptr<uint8_t>(r);
    const uint16_t* l = instance.ptr<uint16_t>(ring_rect.y + r) + ring_rect.x;
    for (int c = 0; c < ring_rect.width; ++c)
      if (m[c] && l[c] != id) ++votes[l[c]];
  }
  uint16_t best = 0;
  int most = 0;
  for (const auto& [label, n] : votes)
    if (n > most) {
      most = n;
      best = label;
    }
  return best;
}

// Drops one object's specks (inside its visible box); returns the pixels changed. `grown` gets,
// per other object that took a speck, the image rectangle the speck was in.
long long DropObjectSpecks(const IslandOptions& options, cv::Mat* instance, BoxLabel* box,
                           ChangedRects* grown) {
  const uint16_t id = static_cast<uint16_t>(box->instance + 1);
  const cv::Rect window = VisibleRect(*box) & cv::Rect(0, 0, instance->cols, instance->rows);
  if (window.empty()) return 0;
  cv::Mat pieces, stats, centroids;
  const int n = cv::connectedComponentsWithStats((*instance)(window) == id, pieces, stats,
                                                 centroids, 8, CV_32S);
  if (n <= 2) return 0;  // the background and one piece
  int largest = 1;
  for (int i = 2; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(largest, cv::CC_STAT_AREA)) largest = i;
  const long long bar = std::max<long long>(
      options.min_pixels,
      static_cast<long long>(options.min_fraction * static_cast<double>(box->visible_pixels)));
  cv::Mat labels = (*instance)(window);
  long long changed = 0;
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (i == largest || area >= bar) continue;
    const cv::Rect rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                        stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    const uint16_t fill = SurroundingLabel(labels, pieces, i, rect, id);
    labels(rect).setTo(fill, pieces(rect) == i);
    changed += area;
    if (fill != 0) AddChanged(fill, rect + window.tl(), grown);
  }
  if (changed > 0) RecountVisible(*instance, window, id, box);
  return changed;
}

}  // namespace

long long DropSpecks(const IslandOptions& options, FrameLabels* labels) {
  options.Validate();
  if (options.min_pixels == 0) return 0;
  long long changed = 0;
  ChangedRects grown;
  for (BoxLabel& box : labels->boxes)
    changed += DropObjectSpecks(options, &labels->instance, &box, &grown);
  RecountChanged(grown, labels);
  return changed;
}

}  // namespace scenelabel
