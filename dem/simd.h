// A thin layer over std::experimental::simd (Parallelism TS v2, shipped by GCC's libstdc++) for the vector bond
// kernel: one register of doubles of the build's native width (8 with AVX-512, 4 with AVX2, 2 with SSE2), the
// three-vector of registers, and the loads and stores of the engine's arrays of Vec3. The kernel is written once
// over this width (dem/bond_kernel.h); -march picks it at build time.
//
// Arithmetic on simd<double> lowers to the vector instructions of the target; with -ffp-contract=fast the
// compiler fuses multiply-adds into FMAs as it does in the scalar law.
#pragma once

#include <experimental/simd>

#include <cstddef>
#include <cstdint>

#include "dem/vec3.h"

#if defined(__AVX2__)
#include <immintrin.h>
#endif

// Every helper is forced inline: GCC 12 otherwise keeps `select` out of line, passing registers through memory
// (9 % of a bonded step in a profile).
#define STALKLAB_SIMD_INLINE [[gnu::always_inline]] inline

namespace stalklab::dem::simd {

namespace stdx = std::experimental;

using D = stdx::native_simd<double>;  // one double per lane
using Mask = D::mask_type;            // one flag per lane
inline constexpr int kLanes = static_cast<int>(D::size());

// The vector kernel pays from four lanes on (AVX2); narrower builds (SSE2) take the scalar law for every bond, and
// so does the portable build (STALKLAB_PORTABLE), whose results must not depend on the vector width.
#if defined(STALKLAB_PORTABLE)
inline constexpr bool kHasVectorKernel = false;
#else
inline constexpr bool kHasVectorKernel = kLanes >= 4;
#endif

// Name of the instruction set the width comes from, for reports.
inline constexpr const char* kIsaName = kLanes >= 8 ? "AVX-512" : (kLanes == 4 ? "AVX2" : "SSE2");

struct D3 {
  D x, y, z;
};
STALKLAB_SIMD_INLINE D splat(double v) { return D(v); }
STALKLAB_SIMD_INLINE D3 operator+(const D3& a, const D3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
STALKLAB_SIMD_INLINE D3 operator-(const D3& a, const D3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
STALKLAB_SIMD_INLINE D3 operator*(const D& s, const D3& a) { return {s * a.x, s * a.y, s * a.z}; }
STALKLAB_SIMD_INLINE D dot(const D3& a, const D3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
STALKLAB_SIMD_INLINE D3 cross(const D3& a, const D3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// if_set where k holds, if_clear elsewhere.
STALKLAB_SIMD_INLINE D select(const Mask& k, D if_clear, const D& if_set) {
  stdx::where(k, if_clear) = if_set;
  return if_clear;
}
STALKLAB_SIMD_INLINE D3 select(const Mask& k, const D3& if_clear, const D3& if_set) {
  return {select(k, if_clear.x, if_set.x), select(k, if_clear.y, if_set.y), select(k, if_clear.z, if_set.z)};
}
STALKLAB_SIMD_INLINE D zero_unless(const Mask& k, const D& a) { return select(k, D(0.0), a); }
STALKLAB_SIMD_INLINE D3 zero_unless(const Mask& k, const D3& a) { return {zero_unless(k, a.x), zero_unless(k, a.y), zero_unless(k, a.z)}; }
STALKLAB_SIMD_INLINE bool any(const Mask& k) { return stdx::any_of(k); }

// ---- contiguous doubles ----
STALKLAB_SIMD_INLINE D load(const double* p) { return D(p, stdx::element_aligned); }
STALKLAB_SIMD_INLINE void store(double* p, const D& v) { v.copy_to(p, stdx::element_aligned); }
STALKLAB_SIMD_INLINE void store_where(const Mask& k, double* p, const D& v) { stdx::where(k, v).copy_to(p, stdx::element_aligned); }

// ---- kLanes consecutive Vec3 (x0 y0 z0 x1 ...) <-> three registers of x, y and z ----
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
#if defined(__AVX512F__)
// Eight lanes: three loads and two-source permutes (the generic form below compiles to 24 scalar moves).
static_assert(kLanes == 8, "AVX-512 builds are eight lanes wide");
STALKLAB_SIMD_INLINE D3 load3(const Vec3* p) {
  const double* d = &p->x;
  const __m512d a = _mm512_loadu_pd(d), b = _mm512_loadu_pd(d + 8), c = _mm512_loadu_pd(d + 16);
  // a = x0 y0 z0 x1 y1 z1 x2 y2 | b = z2 x3 y3 z3 x4 y4 z4 x5 | c = y5 z5 x6 y6 z6 x7 y7 z7
  const __m512i ax = _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), cx = _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13);
  const __m512i ay = _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), cy = _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14);
  const __m512i az = _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), cz = _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15);
  return {D(_mm512_permutex2var_pd(_mm512_permutex2var_pd(a, ax, b), cx, c)),
          D(_mm512_permutex2var_pd(_mm512_permutex2var_pd(a, ay, b), cy, c)),
          D(_mm512_permutex2var_pd(_mm512_permutex2var_pd(a, az, b), cz, c))};
}
STALKLAB_SIMD_INLINE void store3(Vec3* p, const D3& v) {
  double* d = &p->x;
  const __m512d x = static_cast<__m512d>(v.x), y = static_cast<__m512d>(v.y), z = static_cast<__m512d>(v.z);
  const __m512i a1 = _mm512_setr_epi64(0, 8, 0, 1, 9, 0, 2, 10), a2 = _mm512_setr_epi64(0, 1, 8, 3, 4, 9, 6, 7);
  const __m512i b1 = _mm512_setr_epi64(0, 3, 11, 0, 4, 12, 0, 5), b2 = _mm512_setr_epi64(10, 1, 2, 11, 4, 5, 12, 7);
  const __m512i c1 = _mm512_setr_epi64(13, 0, 6, 14, 0, 7, 15, 0), c2 = _mm512_setr_epi64(0, 13, 2, 3, 14, 5, 6, 15);
  _mm512_storeu_pd(d, _mm512_permutex2var_pd(_mm512_permutex2var_pd(x, a1, y), a2, z));
  _mm512_storeu_pd(d + 8, _mm512_permutex2var_pd(_mm512_permutex2var_pd(x, b1, y), b2, z));
  _mm512_storeu_pd(d + 16, _mm512_permutex2var_pd(_mm512_permutex2var_pd(x, c1, y), c2, z));
}
// Sixteen Vec3 ordered u0 v0 u1 v1 ... u7 v7 (the bond torque slots: on i at 2b, on j at 2b + 1).
STALKLAB_SIMD_INLINE void store3_pairs(Vec3* p, const D3& u, const D3& v) {
  const __m512i lo = _mm512_setr_epi64(0, 8, 1, 9, 2, 10, 3, 11), hi = _mm512_setr_epi64(4, 12, 5, 13, 6, 14, 7, 15);
  auto interleave = [](const D& a, const D& b, __m512i order) {
    return D(_mm512_permutex2var_pd(static_cast<__m512d>(a), order, static_cast<__m512d>(b)));
  };
  store3(p, {interleave(u.x, v.x, lo), interleave(u.y, v.y, lo), interleave(u.z, v.z, lo)});
  store3(p + kLanes, {interleave(u.x, v.x, hi), interleave(u.y, v.y, hi), interleave(u.z, v.z, hi)});
}
#elif defined(__AVX2__)
// Four lanes: three loads, lane permutes and blends (the generic form below moves the twelve doubles one by one).
// _mm256_permute4x64_pd's immediate picks source lanes for positions 0..3, two bits each.
#define STALKLAB_LANES(p0, p1, p2, p3) ((p0) | ((p1) << 2) | ((p2) << 4) | ((p3) << 6))
STALKLAB_SIMD_INLINE D3 load3(const Vec3* p) {
  const double* d = &p->x;
  const __m256d a = _mm256_loadu_pd(d), b = _mm256_loadu_pd(d + 4), c = _mm256_loadu_pd(d + 8);
  // a = x0 y0 z0 x1 | b = y1 z1 x2 y2 | c = z2 x3 y3 z3
  const __m256d x = _mm256_blend_pd(_mm256_blend_pd(_mm256_permute4x64_pd(a, STALKLAB_LANES(0, 3, 0, 0)), b, 0b0100),
                                    _mm256_permute4x64_pd(c, STALKLAB_LANES(0, 0, 0, 1)), 0b1000);
  const __m256d y = _mm256_blend_pd(_mm256_blend_pd(_mm256_permute4x64_pd(a, STALKLAB_LANES(1, 0, 0, 0)),
                                                    _mm256_permute4x64_pd(b, STALKLAB_LANES(0, 0, 3, 0)), 0b0110),
                                    _mm256_permute4x64_pd(c, STALKLAB_LANES(0, 0, 0, 2)), 0b1000);
  const __m256d z = _mm256_blend_pd(_mm256_blend_pd(_mm256_permute4x64_pd(a, STALKLAB_LANES(2, 0, 0, 0)), b, 0b0010),
                                    _mm256_permute4x64_pd(c, STALKLAB_LANES(0, 0, 0, 3)), 0b1100);
  return {D(x), D(y), D(z)};
}
STALKLAB_SIMD_INLINE void store3(Vec3* p, const D3& v) {
  double* d = &p->x;
  const __m256d x = static_cast<__m256d>(v.x), y = static_cast<__m256d>(v.y), z = static_cast<__m256d>(v.z);
  auto pick = [](__m256d from_x, __m256d from_y, __m256d from_z) {  // lane 0 and 3 of x, 1 of y, 2 of z
    return _mm256_blend_pd(_mm256_blend_pd(from_x, from_y, 0b0010), from_z, 0b0100);
  };
  // x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3
  _mm256_storeu_pd(d, pick(_mm256_permute4x64_pd(x, STALKLAB_LANES(0, 0, 0, 1)),
                           _mm256_permute4x64_pd(y, STALKLAB_LANES(0, 0, 0, 0)),
                           _mm256_permute4x64_pd(z, STALKLAB_LANES(0, 0, 0, 0))));
  _mm256_storeu_pd(d + 4, pick(_mm256_permute4x64_pd(y, STALKLAB_LANES(1, 0, 0, 2)),
                               _mm256_permute4x64_pd(z, STALKLAB_LANES(0, 1, 0, 0)),
                               _mm256_permute4x64_pd(x, STALKLAB_LANES(0, 0, 2, 0))));
  _mm256_storeu_pd(d + 8, pick(_mm256_permute4x64_pd(z, STALKLAB_LANES(2, 0, 0, 3)),
                               _mm256_permute4x64_pd(x, STALKLAB_LANES(0, 3, 0, 0)),
                               _mm256_permute4x64_pd(y, STALKLAB_LANES(0, 0, 3, 0))));
}
// Eight Vec3 ordered u0 v0 u1 v1 u2 v2 u3 v3 (the bond torque slots: on i at 2b, on j at 2b + 1).
STALKLAB_SIMD_INLINE void store3_pairs(Vec3* p, const D3& u, const D3& v) {
  auto lo = [](const D& a, const D& b) {  // a0 b0 a1 b1
    return D(_mm256_blend_pd(_mm256_permute4x64_pd(static_cast<__m256d>(a), STALKLAB_LANES(0, 0, 1, 1)),
                             _mm256_permute4x64_pd(static_cast<__m256d>(b), STALKLAB_LANES(0, 0, 1, 1)), 0b1010));
  };
  auto hi = [](const D& a, const D& b) {  // a2 b2 a3 b3
    return D(_mm256_blend_pd(_mm256_permute4x64_pd(static_cast<__m256d>(a), STALKLAB_LANES(2, 2, 3, 3)),
                             _mm256_permute4x64_pd(static_cast<__m256d>(b), STALKLAB_LANES(2, 2, 3, 3)), 0b1010));
  };
  store3(p, {lo(u.x, v.x), lo(u.y, v.y), lo(u.z, v.z)});
  store3(p + kLanes, {hi(u.x, v.x), hi(u.y, v.y), hi(u.z, v.z)});
}
#undef STALKLAB_LANES
#else
STALKLAB_SIMD_INLINE D3 load3(const Vec3* p) {
  return {D([&](auto k) { return p[k].x; }), D([&](auto k) { return p[k].y; }), D([&](auto k) { return p[k].z; })};
}
STALKLAB_SIMD_INLINE void store3(Vec3* p, const D3& v) {
  for (int k = 0; k < kLanes; ++k) p[k] = {v.x[k], v.y[k], v.z[k]};
}
// 2 kLanes Vec3 ordered u0 v0 u1 v1 ... (the bond torque slots: on i at 2b, on j at 2b + 1).
STALKLAB_SIMD_INLINE void store3_pairs(Vec3* p, const D3& u, const D3& v) {
  for (int k = 0; k < kLanes; ++k) {
    p[2 * k] = {u.x[k], u.y[k], u.z[k]};
    p[2 * k + 1] = {v.x[k], v.y[k], v.z[k]};
  }
}
#endif

// ---- gathers by index (hardware gathers where the target has them: twice as fast as lane-by-lane loads) ----
#if defined(__AVX512F__)
STALKLAB_SIMD_INLINE D gather(const double* base, const int* idx) {
  return D(_mm512_i32gather_pd(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx)), base, 8));
}
STALKLAB_SIMD_INLINE D3 gather3(const Vec3* base, const int* idx) {
  const __m256i i = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx));
  const __m256i i3 = _mm256_add_epi32(i, _mm256_add_epi32(i, i));
  const double* d = &base->x;
  return {D(_mm512_i32gather_pd(i3, d, 8)), D(_mm512_i32gather_pd(i3, d + 1, 8)), D(_mm512_i32gather_pd(i3, d + 2, 8))};
}
#elif defined(__AVX2__)
static_assert(kLanes == 4, "AVX2 builds are four lanes wide");
STALKLAB_SIMD_INLINE D gather(const double* base, const int* idx) {
  return D(_mm256_i32gather_pd(base, _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx)), 8));
}
STALKLAB_SIMD_INLINE D3 gather3(const Vec3* base, const int* idx) {
  const __m128i i = _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx));
  const __m128i i3 = _mm_add_epi32(i, _mm_add_epi32(i, i));
  const double* d = &base->x;
  return {D(_mm256_i32gather_pd(d, i3, 8)), D(_mm256_i32gather_pd(d + 1, i3, 8)), D(_mm256_i32gather_pd(d + 2, i3, 8))};
}
#else
STALKLAB_SIMD_INLINE D gather(const double* base, const int* idx) { return D([&](auto k) { return base[idx[k]]; }); }
STALKLAB_SIMD_INLINE D3 gather3(const Vec3* base, const int* idx) {
  return {D([&](auto k) { return base[idx[k]].x; }), D([&](auto k) { return base[idx[k]].y; }),
          D([&](auto k) { return base[idx[k]].z; })};
}
#endif
// All lanes equal?
STALKLAB_SIMD_INLINE bool uniform(const int* v) {
  for (int k = 1; k < kLanes; ++k)
    if (v[k] != v[0]) return false;
  return true;
}
// Field `member` of the rows table[idx[k]] (one broadcast when all lanes use the same row, the common case).
template <class T>
STALKLAB_SIMD_INLINE D field(const T* table, const int* idx, bool same, double T::*member) {
  if (same) return D(table[idx[0]].*member);
  return D([&](auto k) { return table[idx[k]].*member; });
}
// Lanes whose flag byte is zero.
STALKLAB_SIMD_INLINE Mask zero_flags(const std::uint8_t* flags) {
  return D([&](auto k) { return static_cast<double>(flags[k]); }) == D(0.0);
}

}  // namespace stalklab::dem::simd
