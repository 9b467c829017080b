#include "scenelabel/labels/colour_snap.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "scenelabel/util/error.h"

namespace scenelabel {

void ColourSnapOptions::Validate() const {
  if (band_px < 0 || band_px > 32) throw OptionError("band_px", "pixels in 0..32");
  if (radius_px < 1 || radius_px > 64) throw OptionError("radius_px", "pixels in 1..64");
  if (!(min_contrast >= 0 && min_contrast <= 1))
    throw OptionError("min_contrast", "a colour distance in 0..1");
}

namespace {

// The part of the image an object's outline can move in: its visible box grown by the band and
// the means' window.
cv::Rect SnapWindow(const PixelBox& box, int grow, const cv::Size& size) {
  const cv::Rect r(box.x_min - grow, box.y_min - grow, box.x_max - box.x_min + 2 * grow,
                   box.y_max - box.y_min + 2 * grow);
  return r & cv::Rect(0, 0, size.width, size.height);
}

// The mean colours of an object's pixels and of the background's around each pixel of a window,
// within about radius pixels. Means change slowly, so they are taken on cells of kCell x kCell
// pixels (area averages, then a box filter over the cells) and looked up by cell: the cost is a
// pass over the window, whatever the radius.
class LocalMeans {
 public:
  static constexpr int kCell = 4;

  LocalMeans(const cv::Mat& bgr, const cv::Mat& mask, int radius) {
    const cv::Size cells((bgr.cols + kCell - 1) / kCell, (bgr.rows + kCell - 1) / kCell);
    cv::Mat masked = cv::Mat::zeros(bgr.size(), bgr.type());
    bgr.copyTo(masked, mask);
    cv::Mat fraction, inside, all;
    cv::resize(mask, fraction, cells, 0, 0, cv::INTER_AREA);
    cv::resize(masked, inside, cells, 0, 0, cv::INTER_AREA);
    cv::resize(bgr, all, cells, 0, 0, cv::INTER_AREA);
    const int r = std::max(1, (radius + kCell / 2) / kCell);
    const cv::Size box(2 * r + 1, 2 * r + 1);
    fraction.convertTo(fraction, CV_32F, 1.0 / 255.0);
    inside.convertTo(inside, CV_32FC3);
    all.convertTo(all, CV_32FC3);
    cv::blur(fraction, fraction_, box, cv::Point(-1, -1), cv::BORDER_REPLICATE);
    cv::blur(inside, inside_, box, cv::Point(-1, -1), cv::BORDER_REPLICATE);
    cv::blur(all, all_, box, cv::Point(-1, -1), cv::BORDER_REPLICATE);
  }

  // The two means around pixel (r, c); false where the cells around hold only one side.
  bool Means(int r, int c, cv::Vec3f* object, cv::Vec3f* background) const {
    const int cr = r / kCell, cc = c / kCell;
    const float f = fraction_.at<float>(cr, cc);
    if (f < 1e-3f || f > 1 - 1e-3f) return false;
    const cv::Vec3f in = inside_.at<cv::Vec3f>(cr, cc), all = all_.at<cv::Vec3f>(cr, cc);
    *object = in / f;
    *background = (all - in) / (1 - f);
    return true;
  }

 private:
  cv::Mat fraction_, inside_, all_;  // per cell: the object's share, its colour x share, colour
};

// Whether pixel (r, c) of the window, colour `pixel`, is the object's by the colour: nearer the
// object's mean colour around it than the background's, where the two differ by min_contrast
// (colour in 0..1). `drawn` where they do not, or the window holds one side only.
bool ObjectByColour(const LocalMeans& means, int r, int c, const cv::Vec3b& pixel, bool drawn,
                    float min_contrast_255) {
  cv::Vec3f object, background;
  if (!means.Means(r, c, &object, &background)) return drawn;
  const cv::Vec3f d = object - background;
  if (d.dot(d) < min_contrast_255 * min_contrast_255) return drawn;
  const cv::Vec3f p(pixel), a = p - object, b = p - background;
  return a.dot(a) < b.dot(b);
}

void SnapBox(const cv::Mat& bgr, const ColourSnapOptions& options, cv::Mat* instance,
             BoxLabel* box) {
  const uint16_t id = static_cast<uint16_t>(box->instance + 1);
  const cv::Rect window =
      SnapWindow(box->visible_box, options.band_px + options.radius_px, instance->size());
  if (window.empty()) return;
  cv::Mat labels = (*instance)(window);
  const cv::Mat mask = labels == id;
  const cv::Mat kernel = cv::getStructuringElement(
      cv::MORPH_ELLIPSE, cv::Size(2 * options.band_px + 1, 2 * options.band_px + 1));
  cv::Mat outer, inner, near_others;
  cv::dilate(mask, outer, kernel);
  cv::erode(mask, inner, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(255));
  // Where another object is within the band, the outline between the two stays as drawn.
  cv::dilate((labels != id) & (labels != 0), near_others, kernel);
  const cv::Mat colour = bgr(window);
  const LocalMeans means(colour, mask, options.radius_px);
  const auto min_contrast = static_cast<float>(255.0 * options.min_contrast);
  for (int r = 0; r < window.height; ++r) {
    uint16_t* l = labels.ptr<uint16_t>(r);
    const uint8_t* o = outer.ptr<uint8_t>(r);
    const uint8_t* in = inner.ptr<uint8_t>(r);
    const uint8_t* other = near_others.ptr<uint8_t>(r);
    const cv::Vec3b* px = colour.ptr<cv::Vec3b>(r);
    for (int c = 0; c < window.width; ++c) {
      // Not in the band, or on or beside another object (near_others holds their pixels too).
      if (!o[c] || in[c] || other[c]) continue;
      const bool drawn = l[c] == id;
      const bool object = ObjectByColour(means, r, c, px[c], drawn, min_contrast);
      if (object != drawn) l[c] = object ? id : 0;
    }
  }
  RecountVisible(*instance, window, id, box);
}

}  // namespace

void SnapToColour(const cv::Mat& bgr, const ColourSnapOptions& options, FrameLabels* labels) {
  options.Validate();
  if (options.band_px == 0 || labels->boxes.empty()) return;
  SL_CHECK(bgr.type() == CV_8UC3 && bgr.size() == labels->instance.size());
  for (BoxLabel& box : labels->boxes) SnapBox(bgr, options, &labels->instance, &box);
  labels->boxes.erase(std::remove_if(labels->boxes.begin(), labels->boxes.end(),
                                     [](const BoxLabel& b) { return b.visible_pixels == 0; }),
                      labels->boxes.end());
}

}  // namespace scenelabel
