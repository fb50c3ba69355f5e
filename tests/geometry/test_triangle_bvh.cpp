#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

// The test's own view of Bullet's precision (the define comes from the PUBLIC PkgConfig::BULLET64 link).
#include <LinearMath/btScalar.h>

#include "geometry/mesh_generators.h"
#include "geometry/sphere_triangle.h"
#include "geometry/triangle_bvh.h"

// Counts every operator-new allocation in this test binary, so that "no allocation once warm" is checked
// directly (Bullet's own btAlignedAlloc uses malloc and is not counted; its tree walk is stackless).
namespace {
std::atomic<long> g_new_calls{0};
}  // namespace

// Replacements: every new takes from malloc, every delete gives back to free (GCC cannot see that they pair up).
// The nothrow and array forms too: a delete that frees what a form left to the library allocated is a mismatch
// (std::stable_sort's buffer comes from the nothrow new; the sanitizer build found the throwing one replaced alone).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_new_calls.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new(std::size_t n) {
  if (void* p = operator new(n, std::nothrow)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return operator new(n, std::nothrow); }
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace stalklab::geometry {
namespace {

TEST(TriangleBvh, BulletIsTheDoubleBuildOnBothSides) {
  EXPECT_EQ(sizeof(btScalar), 8u);  // what this translation unit was compiled for
  EXPECT_EQ(bullet_scalar_size(), 8);  // what the adapter was compiled for
  EXPECT_EQ(bullet_scalar_size(), static_cast<int>(sizeof(btScalar)));
}

// Random small triangles in a 20 mm cube.
std::shared_ptr<const TriangleMesh> random_mesh(int n_triangles, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> where(-10e-3, 10e-3);
  std::uniform_real_distribution<double> offset(-1.5e-3, 1.5e-3);
  std::vector<Eigen::Vector3d> v;
  std::vector<Triangle> t;
  for (int i = 0; i < n_triangles; ++i) {
    const Eigen::Vector3d c(where(rng), where(rng), where(rng));
    for (int k = 0; k < 3; ++k) v.push_back(c + Eigen::Vector3d(offset(rng), offset(rng), offset(rng)));
    t.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  return std::make_shared<const TriangleMesh>(std::move(v), std::move(t), "random");
}

bool contains(const std::vector<int>& sorted, int x) { return std::binary_search(sorted.begin(), sorted.end(), x); }

TEST(TriangleBvh, QueryIsASupersetOfBruteForce) {
  const auto mesh = random_mesh(600, 7);
  const TriangleBvh bvh(mesh);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> where(-11e-3, 11e-3);
  std::uniform_real_distribution<double> radius_of(0.1e-3, 2e-3);
  std::vector<int> candidates;
  long total_candidates = 0, total_exact = 0;
  const int n_queries = 2000;
  for (int q = 0; q < n_queries; ++q) {
    const Eigen::Vector3d c(where(rng), where(rng), where(rng));
    const double r = radius_of(rng);
    bvh.query_sphere(c, r, candidates);
    std::vector<int> sorted = candidates;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) << "duplicate candidate";
    for (int t = 0; t < mesh->num_triangles(); ++t) {
      // Exact: the triangle comes within r of the centre.
      const ClosestPoint cp = closest_point_on_triangle(c, mesh->vertex(t, 0), mesh->vertex(t, 1), mesh->vertex(t, 2));
      const bool touches = (cp.point - c).squaredNorm() < r * r;
      // What the BVH promises: the triangle's AABB overlaps the sphere's AABB.
      Aabb box;
      for (int k = 0; k < 3; ++k) box.expand(mesh->vertex(t, k));
      const bool aabb_overlap = ((box.min.array() <= (c.array() + r)) && (box.max.array() >= (c.array() - r))).all();
      if (touches) {
        ++total_exact;
        EXPECT_TRUE(contains(sorted, t)) << "query " << q << " misses touching triangle " << t;
      }
      if (aabb_overlap) {
        EXPECT_TRUE(contains(sorted, t)) << "query " << q << " misses AABB-overlapping triangle " << t;
      }
    }
    total_candidates += static_cast<long>(candidates.size());
  }
  // The check means something only if spheres do touch triangles, and if the BVH actually prunes.
  EXPECT_GT(total_exact, n_queries / 4);
  EXPECT_LT(total_candidates, static_cast<long>(n_queries) * mesh->num_triangles() / 10);
}

TEST(TriangleBvh, WarmQueriesDoNotAllocate) {
  const auto mesh = std::make_shared<const TriangleMesh>(make_flat_grid(20e-3, 20e-3, 40, 40));
  const TriangleBvh bvh(mesh);
  std::vector<int> candidates;
  ContactScratch scratch;
  std::vector<MeshContact> contacts;
  const double r = 1e-3;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> where(-9e-3, 9e-3);
  std::vector<Eigen::Vector3d> centers;
  for (int i = 0; i < 500; ++i) centers.emplace_back(where(rng), where(rng), 0.8 * r);
  // Warm-up: every query once, so the vectors reach the largest size any of them needs.
  for (const Eigen::Vector3d& c : centers) {
    bvh.query_sphere(c, r, candidates);
    collect_contacts(*mesh, bvh, c, r, scratch, contacts);
  }
  const std::size_t cap = candidates.capacity();
  const int* data = candidates.data();
  const std::size_t cap_hits = scratch.hits.capacity();
  const std::size_t cap_contacts = contacts.capacity();
  const long before = g_new_calls.load();
  for (int pass = 0; pass < 3; ++pass) {
    for (const Eigen::Vector3d& c : centers) {
      bvh.query_sphere(c, r, candidates);
      ASSERT_FALSE(candidates.empty());
      collect_contacts(*mesh, bvh, c, r, scratch, contacts);
      ASSERT_EQ(contacts.size(), 1u);
    }
  }
  EXPECT_EQ(g_new_calls.load() - before, 0) << "allocations during warm queries";
  EXPECT_EQ(candidates.capacity(), cap);
  EXPECT_EQ(candidates.data(), data);
  EXPECT_EQ(scratch.hits.capacity(), cap_hits);
  EXPECT_EQ(contacts.capacity(), cap_contacts);
  EXPECT_GT(g_new_calls.load(), 0) << "the allocation counter is not hooked";
}

TEST(TriangleBvh, ThinTrianglesAreNotWidenedToMillimetres) {
  // Bullet's quantised BVH widens triangle AABBs thinner than 0.002 units to 0.002 units; in metres that would
  // put a vertical sheet's triangles within 1 mm of every sphere beside it. A sphere 0.5 mm from the sheet
  // (radius 0.1 mm) must get no candidates, and one touching it a handful.
  TriangleMesh sheet = make_flat_grid(20e-3, 20e-3, 20, 20);
  sheet.transform(RigidTransform::from_axis_angle(Eigen::Vector3d::UnitY(), std::numbers::pi / 2));  // plane x = 0
  const auto mesh = std::make_shared<const TriangleMesh>(std::move(sheet));
  ASSERT_LT(mesh->bounding_box().extent().x(), 1e-12);
  const TriangleBvh bvh(mesh);
  std::vector<int> out;
  bvh.query_sphere({0.5e-3, 0.3e-3, 0.2e-3}, 0.1e-3, out);
  EXPECT_TRUE(out.empty()) << out.size() << " candidates";
  bvh.query_sphere({0.05e-3, 0.3e-3, 0.2e-3}, 0.1e-3, out);
  EXPECT_FALSE(out.empty());
  EXPECT_LE(out.size(), 8u);
}

TEST(TriangleBvh, KeepsTheMeshAlive) {
  auto mesh = std::make_shared<const TriangleMesh>(make_box({0, 0, 0}, {1e-3, 1e-3, 1e-3}));
  const std::weak_ptr<const TriangleMesh> watch = mesh;
  TriangleBvh bvh(mesh);
  mesh.reset();
  EXPECT_FALSE(watch.expired());
  std::vector<int> out;
  bvh.query_sphere({0.5e-3, 0.5e-3, 1.1e-3}, 0.2e-3, out);
  EXPECT_FALSE(out.empty());
  TriangleBvh moved = std::move(bvh);
  moved.query_sphere({0.5e-3, 0.5e-3, 1.1e-3}, 0.2e-3, out);
  EXPECT_FALSE(out.empty());
  EXPECT_EQ(&moved.mesh(), watch.lock().get());
}

TEST(TriangleBvh, FarQueryFindsNothingAndEmptyMeshIsRefused) {
  const auto mesh = std::make_shared<const TriangleMesh>(make_box({0, 0, 0}, {1e-3, 1e-3, 1e-3}));
  const TriangleBvh bvh(mesh);
  std::vector<int> out{1, 2, 3};
  bvh.query_sphere({0.5, 0.5, 0.5}, 1e-3, out);
  EXPECT_TRUE(out.empty());  // cleared, nothing found
  EXPECT_THROW(TriangleBvh(std::make_shared<const TriangleMesh>()), MeshError);
  EXPECT_THROW(TriangleBvh(nullptr), MeshError);
}

TEST(TriangleBvh, MeshFarFromOriginStillPrunesAndFinds) {
  auto grid = make_flat_grid(20e-3, 20e-3, 20, 20);
  grid.transform(RigidTransform::from_translation({1.0, 1.0, 1.0}));
  const auto mesh = std::make_shared<const TriangleMesh>(std::move(grid));
  const TriangleBvh bvh(mesh);
  std::vector<int> out;
  bvh.query_sphere({1.0 + 0.25e-3, 1.0 + 0.25e-3, 1.0 + 0.1e-3}, 0.2e-3, out);
  EXPECT_FALSE(out.empty());
  EXPECT_LT(out.size(), 40u);
}

}  // namespace
}  // namespace stalklab::geometry
