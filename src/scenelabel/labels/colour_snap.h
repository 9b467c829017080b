// The colour frame's own edges at each object's outline. A mask drawn from the fused mesh is off
// by a pixel or three where the depth is coarse: a 1.5 cm pole seen from 1.5 m is two 256x192
// depth pixels wide but 14 colour pixels. Within a band of the outline between an object and the
// background, each pixel goes to the side whose mean colour around it (the object's drawn pixels
// within the window, and the background's) is nearer its own colour, where the two means differ
// enough; elsewhere, and where the window holds one side only, it stays as drawn. Between two
// objects (a food packet on a box, a bottle before a pillow) the outline moves the same way: a
// pixel the object gives up goes to the other object within the band, and one it takes may be
// the other's.
#pragma once

#include <opencv2/core.hpp>

#include "scenelabel/labels/frame_labeler.h"

namespace scenelabel {

struct ColourSnapOptions {
  int band_px = 3;     // how far from the outline a pixel may change sides (0: off)
  int radius_px = 12;  // the window the two mean colours are taken over: (2 r + 1)^2 pixels
  // The two means must be this far apart (RGB distance, colour in 0..1) for a pixel to move.
  double min_contrast = 0.1;
  // Whether outlines between two objects move too (else only object and background trade).
  bool between_objects = true;

  void Validate() const;  // throws OptionError naming the field
};

// Moves the objects' outlines in labels->instance onto the edges of `bgr` (CV_8UC3, the labels'
// size) and updates each box's visible pixels, visible box and visible fraction to match.
void SnapToColour(const cv::Mat& bgr, const ColourSnapOptions& options, FrameLabels* labels);

}  // namespace scenelabel
