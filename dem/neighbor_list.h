// Verlet neighbour list over a cell grid: all pairs (i < j) whose surfaces are within the skin, in (i, j) order
// (independent of the cell traversal and the thread count), and a per-particle CSR incidence for deterministic
// force gathers. The pairs' tangential contact history lives in the State (State::pair_history), keyed by pair;
// carry_pair_history moves it from one list's pairs to the next's.
#pragma once

#include <vector>

#include "dem/cell_grid.h"
#include "dem/vec3.h"

namespace stalklab::dem {

class NeighborList {
 public:
  // Pairs listed in `excluded` (CSR: the partners of particle i, ascending, in excluded_partners[
  // excluded_offsets[i] .. excluded_offsets[i+1]]) are left out; both may be null.
  void build(const std::vector<Vec3>& position, const std::vector<double>& radius, double skin,
             const std::vector<int>* excluded_offsets = nullptr, const std::vector<int>* excluded_partners = nullptr);
  int n_pairs() const { return static_cast<int>(pair_i.size()); }

  std::vector<int> pair_i, pair_j;   // (n_pairs), sorted by (i, j), i < j
  std::vector<int> offsets;          // (n_particles + 1) CSR offsets into incidence
  std::vector<int> incidence;        // pair * 2 + (0: particle is pair_i, 1: pair_j), ascending pair index

 private:
  CellGrid grid_;
  std::vector<int> count_;           // scratch, reused
  std::vector<std::vector<int>> thread_j_;  // per-thread partner buffers of one build, reused
  std::vector<int> chunk_;           // (threads + 1) the first i of each thread's range
};

// The per-pair values `from` of the pairs (from_i, from_j) carried over to the pairs (to_i, to_j): a pair in both
// keeps its value, a new one gets zero; `to` is resized to to_i.size(). Both key lists sorted by (i, j): one merge.
void carry_pair_history(const std::vector<int>& from_i, const std::vector<int>& from_j, const std::vector<Vec3>& from,
                        const std::vector<int>& to_i, const std::vector<int>& to_j, std::vector<Vec3>& to);

}  // namespace stalklab::dem
