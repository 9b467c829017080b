// An axis-aligned box of whole pixels (the 2D boxes of the label files).
#pragma once

namespace scenelabel {

// Pixel bounds, max exclusive; empty when x_max <= x_min.
struct PixelBox {
  int x_min = 0, y_min = 0, x_max = 0, y_max = 0;
  bool Empty() const { return x_max <= x_min || y_max <= y_min; }
  long long Area() const { return Empty() ? 0 : 1LL * (x_max - x_min) * (y_max - y_min); }
};

}  // namespace scenelabel
