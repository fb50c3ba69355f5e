#include "dem/cell_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace stalklab::dem {
namespace {
constexpr double kMaxCellsPerParticle = 16.0;
}

void CellGrid::build(const std::vector<Vec3>& position, double min_cell, bool bulk_box) {
  const int n = static_cast<int>(position.size());
  if (!(min_cell > 0.0)) throw std::invalid_argument("CellGrid: cell size must be > 0");
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
  Vec3 hi = -lo;
  for (const Vec3& p : position) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  if (n == 0) lo = hi = {};
  cell_ = min_cell;
  auto n_cells_for = [&](const Vec3& e) {
    return (std::floor(e.x / cell_) + 1) * (std::floor(e.y / cell_) + 1) * (std::floor(e.z / cell_) + 1);
  };
  // A few particles flung far from the rest (debris off a blade) would stretch the box until the cells, grown to
  // fit the cap below, held most particles each, and every list build became quadratic. Then the box is that of
  // the bulk (0.5 % and 99.5 % quantiles per axis): particles outside it go to the border cells (coordinates are
  // clamped, a monotone map that keeps neighbours in the same or adjacent cells), so no pair is missed.
  if (bulk_box && n > 0 && n_cells_for(hi - lo) > std::max(64.0, kMaxCellsPerParticle * n)) {
    std::vector<double> c(n);
    const auto k_lo = static_cast<std::ptrdiff_t>(0.005 * (n - 1)), k_hi = static_cast<std::ptrdiff_t>(0.995 * (n - 1));
    auto bulk = [&](double Vec3::*axis, double& a, double& b) {
      for (int i = 0; i < n; ++i) c[i] = position[i].*axis;
      std::nth_element(c.begin(), c.begin() + k_lo, c.end());
      a = c[k_lo];
      std::nth_element(c.begin(), c.begin() + k_hi, c.end());
      b = c[k_hi];
    };
    bulk(&Vec3::x, lo.x, hi.x);
    bulk(&Vec3::y, lo.y, hi.y);
    bulk(&Vec3::z, lo.z, hi.z);
  }
  const Vec3 ext = hi - lo;
  for (;;) {
    if (n_cells_for(ext) <= std::max(64.0, kMaxCellsPerParticle * n)) break;
    cell_ *= 1.5;
  }
  inv_cell_ = 1.0 / cell_;
  lo_ = lo;
  nx_ = static_cast<int>(ext.x * inv_cell_) + 1;
  ny_ = static_cast<int>(ext.y * inv_cell_) + 1;
  nz_ = static_cast<int>(ext.z * inv_cell_) + 1;
  const int n_cells = nx_ * ny_ * nz_;
  cell_start_.assign(static_cast<std::size_t>(n_cells) + 1, 0);
  cell_of_.resize(n);
  for (int i = 0; i < n; ++i) {
    const Vec3& p = position[i];
    const int cx = std::clamp(coord(p.x, lo_.x), 0, nx_ - 1);
    const int cy = std::clamp(coord(p.y, lo_.y), 0, ny_ - 1);
    const int cz = std::clamp(coord(p.z, lo_.z), 0, nz_ - 1);
    cell_of_[i] = (cz * ny_ + cy) * nx_ + cx;
    ++cell_start_[cell_of_[i] + 1];
  }
  for (int c = 0; c < n_cells; ++c) cell_start_[c + 1] += cell_start_[c];
  sorted_.resize(n);
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (int i = 0; i < n; ++i) sorted_[fill[cell_of_[i]]++] = i;  // ascending i within each cell
}

}  // namespace stalklab::dem
