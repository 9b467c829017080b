// A hash grid of points in cubic cells: which of them lie near a query point. The studio's fit
// grows regions through it and the label re-fusion finds the coarse owner nearest a fine triangle.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace scenelabel {

class PointGrid {
 public:
  explicit PointGrid(double cell_size) : cell_(cell_size) {}

  void Add(const Eigen::Vector3f& point, int index) { cells_[Key(Cell(point))].push_back(index); }

  // Calls visit(index) for every point added in the 27 cells around `p`: all those within one
  // cell size of it, and some farther (the caller checks the distance).
  template <typename Visit>
  void ForEachNear(const Eigen::Vector3f& p, Visit&& visit) const {
    const Eigen::Vector3i c = Cell(p);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = cells_.find(Key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (const int index : it->second) visit(index);
        }
  }

  // Every index added, cell by cell.
  template <typename Visit>
  void ForEach(Visit&& visit) const {
    for (const auto& [key, indices] : cells_)
      for (const int index : indices) visit(index);
  }

 private:
  Eigen::Vector3i Cell(const Eigen::Vector3f& p) const {
    return (p.cast<double>() / cell_).array().floor().cast<int>();
  }
  // 21 bits per axis: cells wrap after 2^21 of them (20 km at 1 cm), far beyond any scene.
  static uint64_t Key(const Eigen::Vector3i& c) {
    return (uint64_t(uint32_t(c.x()) & 0x1FFFFF) << 42) |
           (uint64_t(uint32_t(c.y()) & 0x1FFFFF) << 21) | uint64_t(uint32_t(c.z()) & 0x1FFFFF);
  }

  double cell_;
  std::unordered_map<uint64_t, std::vector<int>> cells_;
};

}  // namespace scenelabel
