#include "lab/cutting_zone.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "effectors/kinematics.h"
#include "lab/shear_test.h"

namespace stalklab::lab {
namespace {

// A convex polygon of at most 3 + 6 vertices (a triangle clipped by six planes gains at most one vertex per plane).
struct Polygon {
  std::array<Eigen::Vector3d, 9> v;
  int n = 0;
};

// Keeps the part of `in` where s * p[axis] <= limit (Sutherland–Hodgman against one plane).
void clip(const Polygon& in, int axis, double s, double limit, Polygon& out) {
  out.n = 0;
  for (int i = 0; i < in.n; ++i) {
    const Eigen::Vector3d& a = in.v[i];
    const Eigen::Vector3d& b = in.v[(i + 1) % in.n];
    const double da = s * a[axis] - limit, db = s * b[axis] - limit;
    if (da <= 0.0) out.v[out.n++] = a;
    if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0)) out.v[out.n++] = a + (b - a) * (da / (da - db));
  }
}

}  // namespace

SweptExtent swept_extent(const effectors::Tool& tool, double half_width, double length, double t_end, double step) {
  SweptExtent e;
  const effectors::Kinematics& k = tool.spec.kinematics;
  const bool fixed = k.motion().kind() == effectors::Motion::Kind::kFixed;
  int n = 1;
  if (!fixed && t_end > 0.0) {
    const double path = effectors::max_point_speed(k, tool.reach, t_end) * t_end;
    n = static_cast<int>(std::clamp(std::ceil(path / step) + 1.0, 2.0, 20000.0));
  }
  const geometry::TriangleMesh& mesh = *tool.mesh;
  Polygon a, b;
  for (int q = 0; q < n; ++q) {
    const double t = n == 1 ? 0.0 : t_end * q / (n - 1);
    const geometry::RigidTransform world_from_mesh = k.at(t).world_from_tool * tool.spec.tool_from_mesh;
    for (int f = 0; f < mesh.num_triangles(); ++f) {
      a.n = 3;
      for (int c = 0; c < 3; ++c) a.v[c] = world_from_mesh.apply_point(mesh.vertex(f, c));
      clip(a, 1, 1.0, half_width, b);
      clip(b, 1, -1.0, half_width, a);
      clip(a, 2, 1.0, half_width, b);
      clip(b, 2, -1.0, half_width, a);
      clip(a, 0, 1.0, length, b);
      clip(b, 0, -1.0, 0.0, a);
      for (int i = 0; i < a.n; ++i) {
        const double x = a.v[i].x();
        if (!e.touches) {
          e.x_min = e.x_max = x;
          e.touches = true;
        }
        e.x_min = std::min(e.x_min, x);
        e.x_max = std::max(e.x_max, x);
      }
    }
  }
  e.poses = n;
  return e;
}

double protocol_blade_thickness() { return ShearRigSpec::default_blade().thickness; }

dem::StalkSpec place_cutting_zone(const dem::StalkSpec& stalk, const std::vector<effectors::Tool>& tools,
                                  double t_end, ZonePlacement& p) {
  p = ZonePlacement{};
  if (!stalk.has_fine_zone()) {
    p.note = "no fine zone";
    return stalk;
  }
  if (!stalk.fine_zone_cutting_only) {
    p.note = "the stalk's fine zone serves every protocol: kept where the stalk file puts it";
    return stalk;
  }
  if (stalk.fine_centre >= 0.0) {
    p.note = "the cutting zone's centre is given: kept";
    return stalk;
  }
  // The box the tools must enter: the stalk's largest half-width plus a coarse particle, the reach of a contact.
  // (Taper: D (1 + t (x/L - 1/2)) at most D (1 + |t|/2); ovality: the major half-axis D/2 sqrt((1+e)/(1-e)).)
  const double h = 0.5 * stalk.diameter * (1.0 + std::abs(stalk.taper) / 2.0) *
                       std::sqrt((1.0 + stalk.ovality) / (1.0 - stalk.ovality)) +
                   stalk.particle_radius;
  SweptExtent all;
  for (const effectors::Tool& t : tools) {
    if (t.spec.kinematics.motion().kind() == effectors::Motion::Kind::kFixed) continue;
    const SweptExtent e = swept_extent(t, h, stalk.length, t_end);
    if (!e.touches) continue;
    all.x_min = all.touches ? std::min(all.x_min, e.x_min) : e.x_min;
    all.x_max = all.touches ? std::max(all.x_max, e.x_max) : e.x_max;
    all.touches = true;
  }
  if (!all.touches) {
    p.note = "no moving tool reaches the stalk: the cutting zone stays at mid-length";
    return stalk;
  }
  dem::StalkSpec s = stalk;
  const double margin = std::max(0.0, stalk.fine_width - protocol_blade_thickness());
  const double room = stalk.length - 2.0 * stalk.fine_transition;  // width + 2 transition <= length
  p.x_min = all.x_min;
  p.x_max = all.x_max;
  p.width = std::min(room, (all.x_max - all.x_min) + margin);
  // Centred on the extent, moved inward where the zone and its grading would leave the stalk.
  const double half = 0.5 * p.width + stalk.fine_transition;
  p.centre = std::clamp(0.5 * (all.x_min + all.x_max), half, stalk.length - half);
  s.fine_width = p.width;
  s.fine_centre = p.centre;
  p.placed = true;
  char b[240];
  std::snprintf(b, sizeof b,
                "cutting zone placed along the moving tools' paths: x %.3f-%.3f mm swept, zone centred at %.3f mm, "
                "%.3f mm wide (+%.3f mm margin, the calibrated zone's around the protocol blade)",
                all.x_min * 1e3, all.x_max * 1e3, p.centre * 1e3, p.width * 1e3, margin * 1e3);
  p.note = b;
  return s;
}

}  // namespace stalklab::lab
