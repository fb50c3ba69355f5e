// FNV-1a (Fowler–Noll–Vo, 64-bit) over values field by field, so that no struct padding enters: the fingerprints
// of checkpoints (lab/checkpoint.cpp) and of a pick's tool meshes and motions (lab/picking.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace stalklab {

struct Fnv1a {
  std::uint64_t h = 1469598103934665603ull;
  template <class T>
  void add(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const unsigned char*>(&v);
    for (std::size_t k = 0; k < sizeof(T); ++k) {
      h ^= p[k];
      h *= 1099511628211ull;
    }
  }
  // The count, then each element.
  template <class T>
  void add_all(const std::vector<T>& v) {
    add<std::uint64_t>(v.size());
    for (const T& x : v) add(x);
  }
};

}  // namespace stalklab
