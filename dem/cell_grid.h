// Uniform cell grid over particle centres (counting sort, deterministic). Shared by the Verlet neighbour list,
// bond formation and the packing generator.
#pragma once

#include <algorithm>

#include <vector>

#include "dem/vec3.h"

namespace stalklab::dem {

class CellGrid {
 public:
  // Bins `position` into cubic cells of edge >= min_cell [m]. The cell edge grows if the box would need more
  // than kMaxCellsPerParticle cells per particle (keeps memory bounded for sparse scenes).
  // `bulk_box`: when a few particles far from the rest would make the cells huge, bin over the bulk's box instead
  // (the neighbour list of a cut stalk whose debris flies off; see cell_grid.cpp).
  void build(const std::vector<Vec3>& position, double min_cell, bool bulk_box = false);

  // Calls f(j) for every particle j in the 27 cells around the cell of point p (including p's own cell),
  // in ascending cell order and, within a cell, ascending particle index.
  template <class F>
  void for_each_near(const Vec3& p, F&& f) const {
    // Points outside the box look in the border cells, where the particles outside it are stored (build clamps).
    const int cx = std::clamp(coord(p.x, lo_.x), 0, nx_ - 1), cy = std::clamp(coord(p.y, lo_.y), 0, ny_ - 1),
              cz = std::clamp(coord(p.z, lo_.z), 0, nz_ - 1);
    for (int z = cz - 1; z <= cz + 1; ++z) {
      if (z < 0 || z >= nz_) continue;
      for (int y = cy - 1; y <= cy + 1; ++y) {
        if (y < 0 || y >= ny_) continue;
        for (int x = cx - 1; x <= cx + 1; ++x) {
          if (x < 0 || x >= nx_) continue;
          const int c = (z * ny_ + y) * nx_ + x;
          for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) f(sorted_[k]);
        }
      }
    }
  }
  // Calls f(j) for every particle j in the cells that overlap the cube [p - reach, p + reach], in ascending cell
  // order. Every particle within `reach` of p is visited: a particle outside the box is binned in the border cell
  // that the clamped coordinate gives, and the clamp is monotone, so its cell lies in the clamped range. Unlike
  // for_each_near it does not need reach <= the cell edge, so a grid of small cells serves a polydisperse packing
  // (a fine zone's particles scan a box of their own reach instead of 27 cells sized for the largest pair).
  template <class F>
  void for_each_within(const Vec3& p, double reach, F&& f) const {
    auto cell = [this](double v, double lo, int n) { return std::clamp(coord(v, lo), 0, n - 1); };
    const int x0 = cell(p.x - reach, lo_.x, nx_), x1 = cell(p.x + reach, lo_.x, nx_);
    const int y0 = cell(p.y - reach, lo_.y, ny_), y1 = cell(p.y + reach, lo_.y, ny_);
    const int z0 = cell(p.z - reach, lo_.z, nz_), z1 = cell(p.z + reach, lo_.z, nz_);
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y) {
        const int row = (z * ny_ + y) * nx_;
        for (int k = cell_start_[row + x0]; k < cell_start_[row + x1 + 1]; ++k) f(sorted_[k]);
      }
  }
  double cell_size() const { return cell_; }

 private:
  int coord(double v, double lo) const {
    const double c = (v - lo) * inv_cell_;  // outside [0, n) for points outside the box; callers clamp
    return c < -1.0 ? -1 : c > 1e9 ? 1000000000 : static_cast<int>(c);
  }
  Vec3 lo_;
  double cell_ = 1.0, inv_cell_ = 1.0;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<int> cell_start_;  // (n_cells + 1)
  std::vector<int> sorted_;      // particle indices sorted by cell, ascending within a cell
  std::vector<int> cell_of_;     // (n_particles)
};

}  // namespace stalklab::dem
