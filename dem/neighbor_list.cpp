#include "dem/neighbor_list.h"

#include "dem/constants.h"

#include <algorithm>

namespace stalklab::dem {

void NeighborList::build(const std::vector<Vec3>& position, const std::vector<double>& radius, double skin,
                         const std::vector<int>* excluded_offsets, const std::vector<int>* excluded_partners) {
  const int n = static_cast<int>(position.size());
  old_i_.swap(pair_i);
  old_j_.swap(pair_j);
  old_history_.swap(history);
  pair_i.clear();
  pair_j.clear();
  history.clear();
  offsets.assign(static_cast<std::size_t>(n) + 1, 0);
  if (n == 0) { incidence.clear(); return; }

  const double r_max = *std::max_element(radius.begin(), radius.end());
  grid_.build(position, 2.0 * r_max + skin, /*bulk_box=*/true);
  auto excluded = [&](int i, int j) {
    if (!excluded_offsets) return false;
    const int* first = excluded_partners->data() + (*excluded_offsets)[i];
    const int* last = excluded_partners->data() + (*excluded_offsets)[i + 1];
    return std::binary_search(first, last, j);
  };

  // Pass 1: count partners j > i per particle (parallel, independent per i).
  count_.assign(static_cast<std::size_t>(n) + 1, 0);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int i = 0; i < n; ++i) {
    int c = 0;
    const Vec3 pi = position[i];
    grid_.for_each_near(pi, [&](int j) {
      if (j <= i) return;
      const double cut = radius[i] + radius[j] + skin;
      if (norm2(position[j] - pi) <= cut * cut && !excluded(i, j)) ++c;
    });
    count_[i + 1] = c;
  }
  for (int i = 0; i < n; ++i) count_[i + 1] += count_[i];
  const int np = count_[n];
  pair_i.resize(np);
  pair_j.resize(np);
  history.assign(np, Vec3{});

  // Pass 2: fill and sort each particle's partners by j.
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int i = 0; i < n; ++i) {
    int k = count_[i];
    const Vec3 pi = position[i];
    grid_.for_each_near(pi, [&](int j) {
      if (j <= i) return;
      const double cut = radius[i] + radius[j] + skin;
      if (norm2(position[j] - pi) <= cut * cut && !excluded(i, j)) {
        pair_i[k] = i;
        pair_j[k] = j;
        ++k;
      }
    });
    std::sort(pair_j.begin() + count_[i], pair_j.begin() + k);
  }

  // Carry the contact history over (both lists sorted by (i, j): one merge).
  {
    std::size_t a = 0;
    const std::size_t na = old_i_.size();
    for (int k = 0; k < np && a < na; ++k) {
      while (a < na && (old_i_[a] < pair_i[k] || (old_i_[a] == pair_i[k] && old_j_[a] < pair_j[k]))) ++a;
      if (a < na && old_i_[a] == pair_i[k] && old_j_[a] == pair_j[k]) history[k] = old_history_[a];
    }
  }

  // CSR incidence, ascending pair index per particle.
  for (int k = 0; k < np; ++k) {
    ++offsets[pair_i[k] + 1];
    ++offsets[pair_j[k] + 1];
  }
  for (int i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
  incidence.resize(static_cast<std::size_t>(2) * np);
  count_.assign(offsets.begin(), offsets.end() - 1);
  for (int k = 0; k < np; ++k) {
    incidence[count_[pair_i[k]]++] = 2 * k;
    incidence[count_[pair_j[k]]++] = 2 * k + 1;
  }
}

}  // namespace stalklab::dem
