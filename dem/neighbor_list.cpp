#include "dem/neighbor_list.h"

#include "dem/constants.h"

#include <algorithm>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace stalklab::dem {

void NeighborList::build(const std::vector<Vec3>& position, const std::vector<double>& radius, double skin,
                         const std::vector<int>* excluded_offsets, const std::vector<int>* excluded_partners) {
  const int n = static_cast<int>(position.size());
  pair_i.clear();
  pair_j.clear();
  offsets.assign(static_cast<std::size_t>(n) + 1, 0);
  if (n == 0) { incidence.clear(); return; }

  // Cells of edge r_min + r_max + skin, each particle scanning the box of its own reach r_i + r_max + skin: with
  // one radius that is the usual 2-3 cells a side; in a packing with a fine zone the fine particles scan about a
  // third of the volume of the 27 cells sized for the largest pair.
  const auto [r_min_it, r_max_it] = std::minmax_element(radius.begin(), radius.end());
  const double r_min = *r_min_it, r_max = *r_max_it;
  grid_.build(position, r_min + r_max + skin, /*bulk_box=*/true);
  auto excluded = [&](int i, int j) {
    if (!excluded_offsets) return false;
    const int* first = excluded_partners->data() + (*excluded_offsets)[i];
    const int* last = excluded_partners->data() + (*excluded_offsets)[i + 1];
    return std::binary_search(first, last, j);
  };

  // One pass: each thread takes a contiguous range of i and appends, per i, its partners j > i sorted by j to
  // its own buffer. The buffers, joined in thread order, are the list in (i, j) order for any thread count.
  int threads = 1;
#ifdef _OPENMP
  if (n >= kParallelMin) threads = omp_get_max_threads();
#endif
  if (static_cast<int>(thread_j_.size()) < threads) thread_j_.resize(threads);
  chunk_.assign(static_cast<std::size_t>(threads) + 1, n);  // threads that do not start own an empty range
  chunk_[0] = 0;
  for (auto& buf : thread_j_) buf.clear();
  count_.assign(static_cast<std::size_t>(n) + 1, 0);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    int t = 0, nt = 1;
#ifdef _OPENMP
    t = omp_get_thread_num();
    nt = omp_get_num_threads();
#endif
    const int i0 = static_cast<int>(static_cast<long long>(n) * t / nt);
    const int i1 = static_cast<int>(static_cast<long long>(n) * (t + 1) / nt);
    chunk_[t + 1] = i1;
    std::vector<int>& buf = thread_j_[t];
    for (int i = i0; i < i1; ++i) {
      const std::size_t first = buf.size();
      const Vec3 pi = position[i];
      const double ri = radius[i];
      grid_.for_each_within(pi, ri + r_max + skin, [&](int j) {
        if (j <= i) return;
        const double cut = ri + radius[j] + skin;
        if (norm2(position[j] - pi) <= cut * cut && !excluded(i, j)) buf.push_back(j);
      });
      std::sort(buf.begin() + static_cast<std::ptrdiff_t>(first), buf.end());
      count_[i + 1] = static_cast<int>(buf.size() - first);
    }
  }
  for (int i = 0; i < n; ++i) count_[i + 1] += count_[i];
  const int np = count_[n];
  pair_i.resize(np);
  pair_j.resize(np);
  for (int t = 0; t < threads; ++t)
    std::copy(thread_j_[t].begin(), thread_j_[t].end(), pair_j.begin() + count_[chunk_[t]]);
  for (int i = 0; i < n; ++i) std::fill(pair_i.begin() + count_[i], pair_i.begin() + count_[i + 1], i);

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

void carry_pair_history(const std::vector<int>& from_i, const std::vector<int>& from_j, const std::vector<Vec3>& from,
                        const std::vector<int>& to_i, const std::vector<int>& to_j, std::vector<Vec3>& to) {
  const int np = static_cast<int>(to_i.size());
  to.assign(np, Vec3{});
  std::size_t a = 0;
  const std::size_t na = from_i.size();
  for (int k = 0; k < np && a < na; ++k) {
    while (a < na && (from_i[a] < to_i[k] || (from_i[a] == to_i[k] && from_j[a] < to_j[k]))) ++a;
    if (a < na && from_i[a] == to_i[k] && from_j[a] == to_j[k]) to[k] = from[a];
  }
}

}  // namespace stalklab::dem
