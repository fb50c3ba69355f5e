#include "geometry/blade_generators.h"

#include <algorithm>
#include <cmath>
#include <locale>
#include <sstream>
#include <string>
#include <utility>
#include <vector>
#include "common/units.h"

namespace stalklab::geometry {
namespace {

using Profile = std::vector<Eigen::Vector2d>;  // [m] (x, z) points of a convex section, counter-clockwise

constexpr double kMaxSlidingAngle = units::radians(75.0);  // [rad] steeper edges are mostly slope
// Most teeth a serrated blade may have (width / pitch): a bound on the mesh size against a mistyped pitch.
constexpr double kMaxTeeth = 10000.0;

std::string format_number(double v) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << v;
  return s.str();
}

void require(bool ok, const char* generator, const char* parameter, double value, const std::string& valid) {
  if (ok) return;
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << generator << ": " << parameter << " = " << value << "; valid is " << valid;
  throw MeshError(s.str());
}

bool finite_positive(double v) { return v > 0.0 && std::isfinite(v); }
bool finite_non_negative(double v) { return v >= 0.0 && std::isfinite(v); }

ShearBladeParams shear_params(const BladeProfileParams& p) {
  ShearBladeParams s;
  s.width = p.width;
  s.height = p.height;
  s.thickness = p.thickness;
  s.wedge_angle = p.wedge_angle;
  s.edge_radius = p.edge_radius;
  s.edge_segments = p.edge_segments;
  s.width_segments = p.width_segments;
  return s;
}

// The checks shared by every blade, for `generator`; the bevel itself is checked by the caller.
void check_common(const BladeProfileParams& p, const char* generator) {
  require(finite_positive(p.width), generator, "width", p.width, "finite, > 0 [m]");
  require(finite_positive(p.thickness), generator, "thickness", p.thickness, "finite, > 0 [m]");
  require(finite_non_negative(p.edge_radius), generator, "edge_radius", p.edge_radius, "finite, >= 0 [m]");
  require(p.edge_radius == 0.0 || p.edge_segments >= 1, generator, "edge_segments", p.edge_segments, ">= 1");
  require(p.width_segments >= 1, generator, "width_segments", p.width_segments, ">= 1");
}

// What make_shear_blade checks, named for `generator`, with the top above the edge's rise `rise` [m] + the bevel.
void check_symmetric_profile(const BladeProfileParams& p, const char* generator, double rise) {
  check_common(p, generator);
  require(p.wedge_angle > 0.0 && p.wedge_angle < std::numbers::pi, generator, "wedge_angle", p.wedge_angle,
          "in (0, pi) [rad]");
  require(p.edge_radius * std::cos(0.5 * p.wedge_angle) < 0.5 * p.thickness, generator, "edge_radius",
          p.edge_radius, "< thickness / (2 cos(wedge_angle / 2)) [m] (larger arcs leave no bevel face)");
  const double bevel = blade_bevel_height(p);
  const std::string valid =
      rise > 0.0 ? "finite, > " + format_number(rise + bevel) + " [m] (the edge's rise " + format_number(rise) +
                       " + the bevel height " + format_number(bevel) + ")"
                 : "finite, > the bevel height " + format_number(bevel) + " [m]";
  require(std::isfinite(p.height) && p.height > rise + bevel, generator, "height", p.height, valid);
}

struct Slice {
  double y;     // [m]
  double rise;  // [m] the edge's height above z = 0 here
};

// Slices along y over [-width/2, width/2]: the ends, `width_segments` uniform steps and the edge's kinks (with
// their exact rises). Slices within a hair of each other merge (no sliver facets): an end keeps its place, a
// kink its rise.
template <class Rise>
std::vector<Slice> make_slices(double width, int width_segments, const std::vector<Slice>& kinks, Rise rise) {
  struct Candidate {
    Slice slice;
    int priority;  // for the position: ends 2, kinks 1, uniform steps 0
    bool exact;    // the rise is exact (a kink's)
  };
  const double y0 = -0.5 * width, y1 = 0.5 * width;
  std::vector<Candidate> c{{{y0, rise(y0)}, 2, false}, {{y1, rise(y1)}, 2, false}};
  for (int k = 1; k < width_segments; ++k) {
    const double y = y0 + (y1 - y0) * static_cast<double>(k) / width_segments;
    c.push_back({{y, rise(y)}, 0, false});
  }
  for (const Slice& s : kinks) c.push_back({s, 1, true});
  std::stable_sort(c.begin(), c.end(), [](const Candidate& a, const Candidate& b) { return a.slice.y < b.slice.y; });
  const double tolerance = 1e-9 * width;  // [m]
  std::vector<Candidate> kept;
  for (const Candidate& x : c) {
    if (x.slice.y < y0 - tolerance || x.slice.y > y1 + tolerance) continue;  // a kink beyond the ends
    if (!kept.empty() && x.slice.y - kept.back().slice.y < tolerance) {
      Candidate& k = kept.back();
      if (x.priority > k.priority) {
        k.slice.y = x.slice.y;
        k.priority = x.priority;
        if (!k.exact) k.slice.rise = x.slice.rise;
      }
      if (x.exact) k.slice.rise = x.slice.rise;
      k.exact = k.exact || x.exact;
      continue;
    }
    kept.push_back(x);
  }
  std::vector<Slice> out;
  out.reserve(kept.size());
  for (const Candidate& x : kept) out.push_back(x.slice);
  return out;
}

// Extrudes a counter-clockwise (x, z) section through `slices` (increasing y), lifting every point but the
// first and last (the top corners, kept at z = top) by the slice's rise. Lifting keeps each section convex and
// every side quad planar (the bevel quads are parallelograms, the flat sides and the top planes), so the volume
// is exact. Winding by construction (the solid need not be convex): sides split along one diagonal, caps fans
// from the first point.
TriangleMesh extrude_blade(const Profile& section, const std::vector<Slice>& slices, double top, std::string source) {
  const int m = static_cast<int>(section.size());
  const int n = static_cast<int>(slices.size()) - 1;
  std::vector<Eigen::Vector3d> vertices;
  vertices.reserve(static_cast<std::size_t>(m) * (n + 1));
  for (const Slice& s : slices) {
    for (int i = 0; i < m; ++i) {
      const bool top_corner = i == 0 || i == m - 1;
      vertices.emplace_back(section[i].x(), s.y, top_corner ? top : section[i].y() + s.rise);
    }
  }
  std::vector<Triangle> triangles;
  triangles.reserve(2 * static_cast<std::size_t>(m) * n + 2 * (m - 2));
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < m; ++i) {
      const int i1 = (i + 1) % m;
      const int a = k * m + i, b = k * m + i1, c = (k + 1) * m + i1, d = (k + 1) * m + i;
      // A counter-clockwise section seen from +y: (a, c, b) faces away from the section's inside.
      triangles.push_back({a, c, b});
      triangles.push_back({a, d, c});
    }
  }
  for (int i = 1; i + 1 < m; ++i) {
    triangles.push_back({0, i, i + 1});                  // y = min end, normal -y
    triangles.push_back({n * m, n * m + i + 1, n * m + i});  // y = max end, normal +y
  }
  return TriangleMesh(std::move(vertices), std::move(triangles), std::move(source));
}

// A profiled blade (straight section lifted by the edge's rise): checked by the caller.
template <class Rise>
TriangleMesh make_profiled_blade(const BladeProfileParams& p, const std::vector<Slice>& kinks, Rise rise,
                                 std::string source) {
  const Profile section = shear_blade_section(shear_params(p));
  return extrude_blade(section, make_slices(p.width, p.width_segments, kinks, rise), p.height, std::move(source));
}

// The upper scissor blade's section, closed pose, counter-clockwise, x measured from its inner face (the blade in
// [0, thickness]): the inner face down to the edge, the edge arc (tangent to the inner face and the bevel) or the
// sharp apex, the bevel up to (thickness, thickness / tan(wedge_angle)), the outer face up to the top. The lowest
// point is moved to z = 0, the top corners at z = height. Checks the scissor's parameters.
Profile scissor_section(const ScissorParams& p) {
  constexpr const char* kName = "make_scissor_blade";
  check_common(p, kName);
  require(p.wedge_angle > 0.0 && p.wedge_angle <= 0.5 * std::numbers::pi, kName, "wedge_angle", p.wedge_angle,
          "in (0, pi/2] [rad] (a single bevel: the angle between the inner face and the bevel)");
  const double w = p.wedge_angle, r = p.edge_radius, t = p.thickness;
  require(r * (1.0 + std::cos(w)) < t, kName, "edge_radius", r,
          "< thickness / (1 + cos(wedge_angle)) [m] (larger arcs leave no bevel face)");
  require(finite_non_negative(p.gap), kName, "gap", p.gap, "finite, >= 0 [m]");
  require(p.opening_angle >= 0.0 && p.opening_angle <= 0.5 * std::numbers::pi, kName, "opening_angle",
          p.opening_angle, "in [0, pi/2] [rad]");
  require(finite_non_negative(p.pivot_offset), kName, "pivot_offset", p.pivot_offset, "finite, >= 0 [m]");
  Profile lower;  // everything but the top corners
  if (r > 0.0) {
    // The circle tangent to the inner face (x = 0) and the bevel (through the apex at the origin, at w to +z).
    const Eigen::Vector2d c(r, r / std::tan(0.5 * w));
    for (int i = 0; i <= p.edge_segments; ++i) {
      const double phi = std::numbers::pi + (std::numbers::pi - w) * static_cast<double>(i) / p.edge_segments;
      lower.emplace_back(c.x() + r * std::cos(phi), c.y() + r * std::sin(phi));
    }
    lower.front().x() = 0.0;  // exactly on the inner face
  } else {
    lower.emplace_back(0.0, 0.0);  // sharp apex
  }
  lower.emplace_back(t, t / std::tan(w));
  double lowest = lower.front().y(), highest = lower.front().y();
  for (const Eigen::Vector2d& q : lower) {
    lowest = std::min(lowest, q.y());
    highest = std::max(highest, q.y());
  }
  require(std::isfinite(p.height) && p.height > highest - lowest, kName, "height", p.height,
          "finite, > the bevel and edge-arc height " + format_number(highest - lowest) + " [m]");
  Profile section{{0.0, p.height}};
  for (const Eigen::Vector2d& q : lower) section.emplace_back(q.x(), q.y() - lowest);
  section.emplace_back(t, p.height);
  return section;
}

// Turns `mesh` by `angle` about +x through `pivot`.
void turn_about_pivot(TriangleMesh& mesh, const Eigen::Vector3d& pivot, double angle) {
  if (angle == 0.0) return;
  RigidTransform world_from_closed = RigidTransform::from_axis_angle(Eigen::Vector3d::UnitX(), angle);
  world_from_closed.translation = pivot - world_from_closed.rotation * pivot;
  mesh.transform(world_from_closed);
}

}  // namespace

double blade_bevel_height(const BladeProfileParams& p) { return shear_blade_bevel_height(shear_params(p)); }

TriangleMesh make_straight_blade(const BladeProfileParams& p) {
  check_symmetric_profile(p, "make_straight_blade", 0.0);
  TriangleMesh mesh = make_shear_blade(shear_params(p));
  mesh.set_source("generated:straight_blade");
  return mesh;
}

double blade_edge_z(const InclinedBladeParams& p, double y) {
  return (y + 0.5 * p.width) * std::tan(p.sliding_angle);
}

double blade_edge_z(const VNotchBladeParams& p, double y) { return std::abs(y) / std::tan(0.5 * p.notch_angle); }

double blade_edge_z(const SerratedBladeParams& p, double y) {
  const double from_tip = std::abs(y - p.serration_pitch * std::round(y / p.serration_pitch));  // [m]
  return p.serration_depth * from_tip / (0.5 * p.serration_pitch);
}

TriangleMesh make_inclined_blade(const InclinedBladeParams& p) {
  constexpr const char* kName = "make_inclined_blade";
  require(p.sliding_angle >= 0.0 && p.sliding_angle <= kMaxSlidingAngle, kName, "sliding_angle", p.sliding_angle,
          "in [0, 75 deg] = [0, " + format_number(kMaxSlidingAngle) + "] [rad]");
  check_symmetric_profile(p, kName, p.width * std::tan(p.sliding_angle));
  return make_profiled_blade(
      p, {}, [&p](double y) { return blade_edge_z(p, y); }, "generated:inclined_blade");
}

TriangleMesh make_vnotch_blade(const VNotchBladeParams& p) {
  constexpr const char* kName = "make_vnotch_blade";
  require(p.notch_angle > 0.0 && p.notch_angle < std::numbers::pi, kName, "notch_angle", p.notch_angle,
          "in (0, pi) [rad]");
  check_symmetric_profile(p, kName, 0.5 * p.width / std::tan(0.5 * p.notch_angle));
  return make_profiled_blade(
      p, {{0.0, 0.0}}, [&p](double y) { return blade_edge_z(p, y); }, "generated:vnotch_blade");
}

TriangleMesh make_serrated_blade(const SerratedBladeParams& p) {
  constexpr const char* kName = "make_serrated_blade";
  require(finite_positive(p.width), kName, "width", p.width, "finite, > 0 [m]");
  require(p.serration_pitch <= p.width && p.serration_pitch >= p.width / kMaxTeeth, kName, "serration_pitch",
          p.serration_pitch, "in [width / 10000, width] = [" + format_number(p.width / kMaxTeeth) + ", " +
                                 format_number(p.width) + "] [m] (one tooth to 10000)");
  require(finite_positive(p.serration_depth), kName, "serration_depth", p.serration_depth, "finite, > 0 [m]");
  check_symmetric_profile(p, kName, p.serration_depth);
  // Kinks every half pitch: tips (even j) at z = 0, gullets (odd j) at the depth.
  const double half = 0.5 * p.serration_pitch;
  const auto j_max = static_cast<long long>(std::floor(p.width / p.serration_pitch + 1e-9));  // ends included
  std::vector<Slice> kinks;
  for (long long j = -j_max; j <= j_max; ++j) {
    kinks.push_back({static_cast<double>(j) * half, j % 2 == 0 ? 0.0 : p.serration_depth});
  }
  return make_profiled_blade(
      p, kinks, [&p](double y) { return blade_edge_z(p, y); }, "generated:serrated_blade");
}

Eigen::Vector3d scissor_pivot(const ScissorParams& p) { return {0.0, -0.5 * p.width - p.pivot_offset, 0.0}; }

TriangleMesh make_scissor_blade(const ScissorParams& p, ScissorSide side) {
  const Profile section = scissor_section(p);
  std::vector<Slice> slices;
  for (int k = 0; k <= p.width_segments; ++k) {
    slices.push_back({-0.5 * p.width + p.width * static_cast<double>(k) / p.width_segments, 0.0});
  }
  const bool upper = side == ScissorSide::kUpper;
  TriangleMesh mesh =
      extrude_blade(section, slices, p.height, upper ? "generated:scissor_upper" : "generated:scissor_lower");
  // Closed pose: the inner face at x = gap/2 (upper); the lower blade is the upper turned half a turn about y.
  RigidTransform closed_from_section = RigidTransform::from_translation({0.5 * p.gap, 0.0, 0.0});
  if (!upper) {
    RigidTransform half_turn;
    half_turn.rotation = Eigen::Vector3d(-1.0, 1.0, -1.0).asDiagonal();
    closed_from_section = half_turn * closed_from_section;
  }
  mesh.transform(closed_from_section);
  turn_about_pivot(mesh, scissor_pivot(p), (upper ? 0.5 : -0.5) * p.opening_angle);
  return mesh;
}

ScissorBlades make_scissor_blades(const ScissorParams& p) {
  return {make_scissor_blade(p, ScissorSide::kLower), make_scissor_blade(p, ScissorSide::kUpper), scissor_pivot(p)};
}

TriangleMesh make_anvil(const AnvilParams& p) {
  constexpr const char* kName = "make_anvil";
  require(finite_positive(p.length), kName, "length", p.length, "finite, > 0 [m]");
  require(finite_positive(p.width), kName, "width", p.width, "finite, > 0 [m]");
  require(finite_positive(p.thickness), kName, "thickness", p.thickness, "finite, > 0 [m]");
  require(std::isfinite(p.top_z), kName, "top_z", p.top_z, "finite [m]");
  TriangleMesh mesh = make_box({-0.5 * p.length, -0.5 * p.width, p.top_z - p.thickness},
                               {0.5 * p.length, 0.5 * p.width, p.top_z});
  mesh.set_source("generated:anvil");
  return mesh;
}

BladeAndAnvil make_blade_and_anvil(const BladeAnvilParams& p) {
  constexpr const char* kName = "make_blade_and_anvil";
  TriangleMesh blade = make_straight_blade(p.blade);
  require(p.anvil.top_z < 0.0, kName, "anvil.top_z", p.anvil.top_z, "< 0 [m] (below the edge)");
  require(p.anvil.width >= p.blade.width, kName, "anvil.width", p.anvil.width,
          ">= blade.width = " + format_number(p.blade.width) + " [m] (under the whole edge)");
  require(p.anvil.length >= p.blade.thickness, kName, "anvil.length", p.anvil.length,
          ">= blade.thickness = " + format_number(p.blade.thickness) + " [m]");
  return {std::move(blade), make_anvil(p.anvil)};
}

}  // namespace stalklab::geometry
