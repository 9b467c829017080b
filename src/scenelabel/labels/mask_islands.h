// Specks in a frame's masks. Where the fused mesh is noisy (a crease, a rounded edge, a surface
// two objects nearly share), a few pixels of one object can show apart from the rest of it: a
// speck a few pixels across that stretches the object's 2D box far more than it moves its mask.
// Each object keeps its largest 8-connected piece and every piece of min_pixels or more (and, when
// min_fraction is set, of that share of its pixels or more); a smaller piece goes to whatever
// surrounds it (another object or the background), the label most common on the ring of pixels
// around it.
#pragma once

#include "scenelabel/labels/frame_labeler.h"

namespace scenelabel {

struct IslandOptions {
  // A piece is a speck when it is smaller than this many pixels (0: keep every piece) ...
  int min_pixels = 30;
  // ... or than this share of the object's visible pixels (0: the pixel bar alone). Off by
  // default: 0.5 % of a box covering much of the frame is thousands of pixels, real parts of it
  // seen between its neighbours.
  double min_fraction = 0.0;

  void Validate() const;  // throws OptionError naming the field
};

// Removes each object's specks from labels->instance and updates each box's visible pixels,
// visible box and visible fraction to match. Returns the number of pixels that changed label.
long long DropSpecks(const IslandOptions& options, FrameLabels* labels);

}  // namespace scenelabel
