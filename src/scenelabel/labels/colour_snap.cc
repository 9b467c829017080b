#include "scenelabel/labels/colour_snap.h"

#include <algorithm>
#include <map>
#include <memory>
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

  // The two means around pixel (r, c); false where the cells around hold only one side, or
  // (r, c) lies outside the image the means were taken over.
  bool Means(int r, int c, cv::Vec3f* object, cv::Vec3f* background) const {
    if (r < 0 || c < 0) return false;
    const int cr = r / kCell, cc = c / kCell;
    if (cr >= fraction_.rows || cc >= fraction_.cols) return false;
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

// Whether `pixel` is nearer colour `first` than `second`, where the two differ by min_contrast;
// `drawn` where they do not.
bool NearerFirst(const cv::Vec3b& pixel, const cv::Vec3f& first, const cv::Vec3f& second,
                 bool drawn, float min_contrast_255) {
  const cv::Vec3f d = first - second;
  if (d.dot(d) < min_contrast_255 * min_contrast_255) return drawn;
  const cv::Vec3f p(pixel), a = p - first, b = p - second;
  return a.dot(a) < b.dot(b);
}

// Whether pixel (r, c) of the window, colour `pixel`, is the object's by the colour: nearer the
// object's mean colour around it than the background's, where the two differ by min_contrast
// (colour in 0..1). `drawn` where they do not, or the window holds one side only.
bool ObjectByColour(const LocalMeans& means, int r, int c, const cv::Vec3b& pixel, bool drawn,
                    float min_contrast_255) {
  cv::Vec3f object, background;
  if (!means.Means(r, c, &object, &background)) return drawn;
  return NearerFirst(pixel, object, background, drawn, min_contrast_255);
}

// The same between the object and one other object (`other`: the means of that object's pixels):
// the two objects' own mean colours, not the object's against all else, where the background
// meets both.
struct OtherMeans {
  cv::Point origin;  // of the part of the window they cover
  std::unique_ptr<LocalMeans> means;
};

bool ObjectNotOther(const LocalMeans& means, const OtherMeans& other, int r, int c,
                    const cv::Vec3b& pixel, bool drawn, float min_contrast_255) {
  cv::Vec3f object, rest, other_object;
  if (!other.means || !means.Means(r, c, &object, &rest) ||
      !other.means->Means(r - other.origin.y, c - other.origin.x, &other_object, &rest))
    return drawn;
  return NearerFirst(pixel, object, other_object, drawn, min_contrast_255);
}

// The other object nearest pixel (r, c) of `labels` within `band` pixels (not `id`, not the
// background); 0 where there is none.
uint16_t NearestOther(const cv::Mat& labels, int r, int c, int band, uint16_t id) {
  uint16_t best = 0;
  int best_d2 = band * band + 1;
  for (int dr = -band; dr <= band; ++dr) {
    if (r + dr < 0 || r + dr >= labels.rows) continue;
    const uint16_t* l = labels.ptr<uint16_t>(r + dr);
    for (int dc = -band; dc <= band; ++dc) {
      if (c + dc < 0 || c + dc >= labels.cols) continue;
      const uint16_t v = l[c + dc];
      const int d2 = dr * dr + dc * dc;
      if (v != 0 && v != id && d2 < best_d2) {
        best = v;
        best_d2 = d2;
      }
    }
  }
  return best;
}

// Snaps one object's outline; `traded` gets, per other object that lost or gained pixels, the
// image rectangle where it did (its visible pixels are recounted there afterwards).
void SnapBox(const cv::Mat& bgr, const ColourSnapOptions& options,
             const std::vector<BoxLabel>& boxes, cv::Mat* instance, BoxLabel* box,
             ChangedRects* traded) {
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
  cv::dilate((labels != id) & (labels != 0), near_others, kernel);
  const cv::Mat colour = bgr(window);
  const LocalMeans means(colour, mask, options.radius_px);
  // Per other object met, when first met: its means over the part of the window near it (its
  // visible box, which pixels traded before may have outgrown by a band, grown by the band and
  // the means' window and two cells).
  const int reach = 2 * options.band_px + options.radius_px + 2 * LocalMeans::kCell;
  std::map<uint16_t, OtherMeans> other_means;
  const auto ObjectMeans = [&](uint16_t other) -> const OtherMeans& {
    const auto [it, added] = other_means.try_emplace(other);
    OtherMeans& m = it->second;
    if (added) {
      cv::Rect near = window;
      for (const BoxLabel& b : boxes)
        if (b.instance + 1 == other) near &= SnapWindow(b.visible_box, reach, instance->size());
      near -= window.tl();
      // On the window's cells, and as far from their edges as the window's own means: the same
      // means as over the whole window, at a fraction of the cost beside a large object.
      const int k = LocalMeans::kCell;
      const int x0 = near.x / k * k, y0 = near.y / k * k;
      const int x1 = std::min(window.width, (near.x + near.width + k - 1) / k * k);
      const int y1 = std::min(window.height, (near.y + near.height + k - 1) / k * k);
      near = near.empty() ? near : cv::Rect(x0, y0, x1 - x0, y1 - y0);
      m.origin = near.tl();
      if (!near.empty())
        m.means =
            std::make_unique<LocalMeans>(colour(near), labels(near) == other, options.radius_px);
    }
    return m;
  };
  const auto min_contrast = static_cast<float>(255.0 * options.min_contrast);
  for (int r = 0; r < window.height; ++r) {
    uint16_t* l = labels.ptr<uint16_t>(r);
    const uint8_t* o = outer.ptr<uint8_t>(r);
    const uint8_t* in = inner.ptr<uint8_t>(r);
    const uint8_t* other = near_others.ptr<uint8_t>(r);
    const cv::Vec3b* px = colour.ptr<cv::Vec3b>(r);
    for (int c = 0; c < window.width; ++c) {
      if (!o[c] || in[c]) continue;  // not within the band of the outline
      if (other[c] && !options.between_objects) continue;
      const bool drawn = l[c] == id;
      // The other side: the object drawn there, or the other object within the band, if any.
      const uint16_t other_side = !drawn     ? l[c]
                                  : other[c] ? NearestOther(labels, r, c, options.band_px, id)
                                             : 0;
      const bool object = other_side == 0 ? ObjectByColour(means, r, c, px[c], drawn, min_contrast)
                                          : ObjectNotOther(means, ObjectMeans(other_side), r, c,
                                                           px[c], drawn, min_contrast);
      if (object == drawn) continue;
      l[c] = object ? id : other_side;
      if (other_side == 0) continue;
      AddChanged(other_side, cv::Rect(window.x + c, window.y + r, 1, 1), traded);
    }
  }
  RecountVisible(*instance, window, id, box);
}

}  // namespace

void SnapToColour(const cv::Mat& bgr, const ColourSnapOptions& options, FrameLabels* labels) {
  options.Validate();
  if (options.band_px == 0 || labels->boxes.empty()) return;
  SL_CHECK(bgr.type() == CV_8UC3 && bgr.size() == labels->instance.size());
  ChangedRects traded;
  for (BoxLabel& box : labels->boxes)
    SnapBox(bgr, options, labels->boxes, &labels->instance, &box, &traded);
  RecountChanged(traded, labels);
  labels->boxes.erase(std::remove_if(labels->boxes.begin(), labels->boxes.end(),
                                     [](const BoxLabel& b) { return b.visible_pixels == 0; }),
                      labels->boxes.end());
}

}  // namespace scenelabel
