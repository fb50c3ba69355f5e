#include "dem/stalk_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>

#include "dem/cell_grid.h"
#include "dem/constants.h"
#include "dem/strength_scatter.h"

namespace stalklab::dem {
namespace {

[[noreturn]] void fail(const std::string& key, double v, const std::string& valid) {
  std::ostringstream os;
  os << "stalk." << key << " = " << v << " is invalid (valid: " << valid << ")";
  throw std::invalid_argument(os.str());
}

// Uniform double in [0, 1) from the top 53 bits (portable, unlike std::uniform_real_distribution).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// A point of a cross-section's surface and the signed distance to it.
struct SurfacePoint {
  double y = 0.0, z = 0.0;  // closest point of the ellipse [m]
  double depth = 0.0;       // distance, > 0 inside [m]
};

// Closest point of the ellipse (y/a)^2 + (z/b)^2 = 1, a >= b > 0, to (y, z): Eberly 2013, "Distance from a point
// to an ellipse, an ellipsoid, or a hyperellipsoid", sec. 2. In the first quadrant the closest point is
// (r0 y/(s + r0), z/(s + 1)) with r0 = (a/b)^2 and s the root of
//   G(s) = (r0 u0/(s + r0))^2 + (u1/(s + 1))^2 - 1,   u0 = y/a, u1 = z/b,
// which is monotone on (u1 - 1, hypot(r0 u0, u1) - 1): bisected to the last bit. Points on the major axis have a
// closed form; the other quadrants follow by symmetry.
SurfacePoint closest_on_ellipse(double a, double b, double y, double z) {
  constexpr int kMaxBisections = 160;  // far more than the bits of a double's interval need
  const double y0 = std::abs(y), z0 = std::abs(z);
  double x0 = a, x1 = 0.0;
  if (z0 > 0.0) {
    if (y0 > 0.0) {
      const double u0 = y0 / a, u1 = z0 / b, g = u0 * u0 + u1 * u1 - 1.0;
      if (g != 0.0) {
        const double r0 = (a / b) * (a / b), n0 = r0 * u0;
        double s0 = u1 - 1.0, s1 = g < 0.0 ? 0.0 : std::hypot(n0, u1) - 1.0, sm = 0.0;
        for (int it = 0; it < kMaxBisections; ++it) {
          sm = 0.5 * (s0 + s1);
          if (sm == s0 || sm == s1) break;
          const double q0 = n0 / (sm + r0), q1 = u1 / (sm + 1.0);
          const double gs = q0 * q0 + q1 * q1 - 1.0;
          if (gs > 0.0) s0 = sm;
          else if (gs < 0.0) s1 = sm;
          else break;
        }
        x0 = r0 * y0 / (sm + r0);
        x1 = z0 / (sm + 1.0);
      } else {
        x0 = y0;
        x1 = z0;
      }
    } else {
      x0 = 0.0;
      x1 = b;
    }
  } else {
    const double numer = a * y0, denom = a * a - b * b;
    if (numer < denom) {
      const double q = numer / denom;
      x0 = a * q;
      x1 = b * std::sqrt(1.0 - q * q);
    }
  }
  const bool inside = (y0 / a) * (y0 / a) + (z0 / b) * (z0 / b) <= 1.0;
  const double d = std::hypot(x0 - y0, x1 - z0);
  return {std::copysign(x0, y), std::copysign(x1, z), inside ? d : -d};
}

// Moves a sphere of radius r at p into the stalk's section at p.x (StalkSpec::has_shape): x into [r, L - r],
// then (y, z) onto the set of centres at depth >= r (for an ellipse: along the inward normal of the closest
// surface point, exact while r stays below the smallest radius of curvature b^2/a).
void confine_to_section(const StalkSpec& s, double r, Vec3& p) {
  p.x = std::clamp(p.x, r, s.length - r);
  const double a = s.half_width_y(p.x), b = s.half_width_z(p.x);
  if (a == b) {
    const double rc = a - r;
    const double rho = std::sqrt(p.y * p.y + p.z * p.z);
    if (rho > rc) { p.y *= rc / rho; p.z *= rc / rho; }
    return;
  }
  // Inside the ellipse scaled by q < 1 a point lies at least (1 - q) b from the surface (the support functions of
  // the two ellipses differ by at least that): most particles need no closest point.
  const double q = std::sqrt((p.y / a) * (p.y / a) + (p.z / b) * (p.z / b));
  if (q < 1.0 && (1.0 - q) * b >= r) return;
  const SurfacePoint c = closest_on_ellipse(a, b, p.y, p.z);
  if (c.depth >= r) return;
  const double ny = c.y / (a * a), nz = c.z / (b * b), len = std::hypot(ny, nz);  // outward normal at c
  p.y = c.y - r * ny / len;
  p.z = c.z - r * nz / len;
}

// x in [x0, x1] with density proportional to the tapered section's area, (D(x)/D)^2 = f(x)^2 (f linear in x):
// the inverse of the cumulative f^3 - f(x0)^3, from u in [0, 1).
double tapered_x(const StalkSpec& s, double x0, double x1, double u) {
  const double f0 = s.diameter_at(x0) / s.diameter, f1 = s.diameter_at(x1) / s.diameter;
  const double f = std::cbrt(f0 * f0 * f0 + u * (f1 * f1 * f1 - f0 * f0 * f0));
  return x0 + (x1 - x0) * (f - f0) / (f1 - f0);
}

std::vector<Vec3> fcc_centres(const StalkSpec& s, std::vector<double>& radius) {
  const double r = s.particle_radius;
  const double a = 2.0 * std::sqrt(2.0) * r;  // cube edge; nearest-neighbour distance 2r
  const double rc = 0.5 * s.diameter - r;
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const int nx = static_cast<int>(std::ceil(s.length / a)) + 2;
  // The widest extent: D, or with a shape 2 a(x) at the thick end (a >= b).
  const double width = s.has_shape() ? 2.0 * std::max(s.half_width_y(0.0), s.half_width_y(s.length)) : s.diameter;
  const int ny = static_cast<int>(std::ceil(width / a)) + 2;
  constexpr double kTol = 1e-12;
  // A sphere lies in the stalk when its centre is at least r deep in the section at its x.
  auto inside = [&](const Vec3& q) {
    return s.has_shape() ? section_depth(s, q.x, q.y, q.z) >= r - kTol : q.y * q.y + q.z * q.z <= rc * rc + kTol * kTol;
  };
  std::vector<Vec3> p;
  for (int i = -1; i < nx; ++i)
    for (int j = -ny; j <= ny; ++j)
      for (int k = -ny; k <= ny; ++k)
        for (const Vec3& b : basis) {
          const Vec3 q{(i + b.x) * a + r, (j + b.y) * a, (k + b.z) * a};
          if (q.x >= r - kTol && q.x <= s.length - r + kTol && inside(q))
            p.push_back(q);
        }
  std::sort(p.begin(), p.end(), [](const Vec3& u, const Vec3& v) {
    return u.x != v.x ? u.x < v.x : (u.y != v.y ? u.y < v.y : u.z < v.z);
  });
  radius.assign(p.size(), r);
  return p;
}

// Random dense packing: random centres in the cylinder, then overlap relaxation (Jacobi pushes, confined to the
// cylinder) until the largest overlap is small; finally each radius is reduced by its remaining overlap, so the
// packing starts exactly stress-free. Deterministic for a seed. With a shape (taper, ovality) the counts follow
// the local section's area, x is drawn with that density, the disc draw is stretched onto the local ellipse and
// the relaxation confines to it.
std::vector<Vec3> random_centres(const StalkSpec& s, std::vector<double>& radius, std::vector<double>& scale) {
  std::mt19937_64 rng(s.seed);
  const double R = 0.5 * s.diameter, L = s.length, r0 = s.particle_radius;
  // Segments along x with their mean radius: the whole stalk at r0, or with a fine zone coarse | graded steps |
  // fine | graded steps | coarse (fine_zone_segments).
  const std::vector<StalkSegment> seg = s.has_fine_zone() ? fine_zone_segments(s) : std::vector<StalkSegment>{{0.0, L, r0}};
  const double spread2 = 1.0 + s.radius_spread * s.radius_spread;  // E[r^3] / r^3 of the uniform radii
  std::vector<int> first(seg.size() + 1, 0);
  for (std::size_t k = 0; k < seg.size(); ++k) {
    const double r = seg[k].mean_radius;
    double len = seg[k].x1 - seg[k].x0;
    if (s.taper != 0.0) {  // the volume pi R^2 \int f^2 dx of the segment, f = D(x)/D linear: len (f0^2 + f0 f1 + f1^2)/3
      const double f0 = s.diameter_at(seg[k].x0) / s.diameter, f1 = s.diameter_at(seg[k].x1) / s.diameter;
      len *= (f0 * f0 + f0 * f1 + f1 * f1) / 3.0;
    }
    first[k + 1] = first[k] +
                   static_cast<int>(s.solid_fraction * kPi * R * R * len / ((4.0 / 3.0) * kPi * r * r * r * spread2));
  }
  const int n = first.back();
  std::vector<Vec3> p(n);
  radius.resize(n);
  scale.assign(n, 1.0);
  std::size_t k = 0;
  for (int i = 0; i < n; ++i) {
    while (i >= first[k + 1]) ++k;
    const double rm = seg[k].mean_radius;
    scale[i] = rm / r0;
    radius[i] = rm * (1.0 + s.radius_spread * (2.0 * uniform01(rng) - 1.0));
    const double rc = R - radius[i];
    double y, z;
    do {
      y = (2.0 * uniform01(rng) - 1.0) * rc;
      z = (2.0 * uniform01(rng) - 1.0) * rc;
    } while (y * y + z * z > rc * rc);
    double x;
    if (seg.size() == 1) {  // the plain packing (its random stream is that of every earlier version)
      x = s.taper != 0.0 ? tapered_x(s, radius[i], L - radius[i], uniform01(rng))
                         : radius[i] + uniform01(rng) * (L - 2.0 * radius[i]);
    } else {
      x = s.taper != 0.0 ? tapered_x(s, seg[k].x0, seg[k].x1, uniform01(rng))
                         : seg[k].x0 + uniform01(rng) * (seg[k].x1 - seg[k].x0);
      x = std::clamp(x, radius[i], L - radius[i]);
    }
    if (s.has_shape()) {  // the disc of radius rc stretched onto the section at x (confined exactly below)
      y *= (s.half_width_y(x) - radius[i]) / rc;
      z *= (s.half_width_z(x) - radius[i]) / rc;
    }
    p[i] = {x, y, z};
  }
  auto confine = [&](int i) {
    if (s.has_shape()) return confine_to_section(s, radius[i], p[i]);
    const double rc = R - radius[i];
    const double rho = std::sqrt(p[i].y * p[i].y + p[i].z * p[i].z);
    if (rho > rc) { p[i].y *= rc / rho; p[i].z *= rc / rho; }
    p[i].x = std::clamp(p[i].x, radius[i], L - radius[i]);
  };
  std::vector<Vec3> push(n);
  CellGrid grid;
  const double r_max = *std::max_element(radius.begin(), radius.end());
  constexpr int kMaxIterations = 4000;
  constexpr double kOverlapTolerance = 2e-3;  // relative to the smallest mean radius
  const double r_tol = s.has_fine_zone() ? s.fine_radius : r0;
  for (int it = 0; it < kMaxIterations; ++it) {
    grid.build(p, 2.0 * r_max);
    std::fill(push.begin(), push.end(), Vec3{});
    double worst = 0.0;
    for (int i = 0; i < n; ++i)
      grid.for_each_near(p[i], [&](int j) {
        if (j <= i) return;
        const Vec3 d = p[j] - p[i];
        const double dist = norm(d), rsum = radius[i] + radius[j];
        if (dist >= rsum || dist == 0.0) return;
        const double ov = rsum - dist;
        worst = std::max(worst, ov);
        const Vec3 u = (0.5 * ov / dist) * d;
        push[i] -= u;
        push[j] += u;
      });
    for (int i = 0; i < n; ++i) {
      p[i] += 1.05 * push[i];  // slight over-relaxation
      confine(i);
    }
    if (worst < kOverlapTolerance * r_tol) break;
  }
  // Remove the residual overlaps by shrinking radii.
  grid.build(p, 2.0 * r_max);
  std::vector<double> shrink(n, 0.0);
  for (int i = 0; i < n; ++i)
    grid.for_each_near(p[i], [&](int j) {
      if (j == i) return;
      const double ov = radius[i] + radius[j] - norm(p[j] - p[i]);
      if (ov > 0.0) shrink[i] = std::max(shrink[i], 0.5 * ov * 1.000001);
    });
  for (int i = 0; i < n; ++i) radius[i] -= shrink[i];
  return p;
}

}  // namespace

std::vector<StalkSegment> fine_zone_segments(const StalkSpec& s) {
  const double L = s.length, r0 = s.particle_radius, lf = s.fine_radius / r0;
  const double a = s.fine_zone_centre() - 0.5 * s.fine_width, b = s.fine_zone_centre() + 0.5 * s.fine_width;
  const int steps = s.fine_transition > 0.0 ? kFineTransitionSteps : 0;
  const double g = s.fine_transition / std::max(1, steps);
  std::vector<StalkSegment> seg;
  auto add = [&](double x0, double x1, double r) {
    x0 = std::clamp(x0, 0.0, L), x1 = std::clamp(x1, 0.0, L);
    if (x1 > x0) seg.push_back({x0, x1, r});
  };
  // Geometric steps from r0 to fine_radius: neighbouring segments differ by lf^(1/(steps+1)) in radius.
  auto step_radius = [&](int k) { return r0 * std::pow(lf, static_cast<double>(k) / (steps + 1)); };
  add(0.0, a - steps * g, r0);
  for (int k = 1; k <= steps; ++k) add(a - (steps - k + 1) * g, a - (steps - k) * g, step_radius(k));
  add(a, b, s.fine_radius);
  for (int k = steps; k >= 1; --k) add(b + (steps - k) * g, b + (steps - k + 1) * g, step_radius(k));
  add(b + steps * g, L, r0);
  return seg;
}

const char* to_string(Packing p) { return p == Packing::kFcc ? "fcc" : "random"; }

double StalkSpec::envelope_volume() const {
  const double R = 0.5 * diameter;
  return kPi * R * R * length * (1.0 + taper * taper / 12.0);
}

double section_depth(const StalkSpec& spec, double x, double y, double z) {
  const double a = spec.half_width_y(x), b = spec.half_width_z(x);
  if (a == b) return a - std::sqrt(y * y + z * z);
  return closest_on_ellipse(a, b, y, z).depth;
}

void StalkSpec::validate() const {
  if (!(diameter > 0.0)) fail("diameter", diameter, "> 0 m");
  if (!(length > 0.0)) fail("length", length, "> 0 m");
  if (!(particle_radius > 0.0)) fail("particle_radius", particle_radius, "> 0 m");
  if (!(2.0 * particle_radius < diameter)) fail("particle_radius", particle_radius, "< diameter / 2");
  if (!(radius_spread >= 0.0 && radius_spread < 0.5)) fail("radius_spread", radius_spread, "0 <= spread < 0.5");
  if (!(solid_fraction > 0.2 && solid_fraction <= 0.64)) fail("solid_fraction", solid_fraction, "0.2 < phi <= 0.64");
  if (contact_radius_scale != 0.0 && !(contact_radius_scale >= 1.0 && contact_radius_scale < 2.0))
    fail("contact_radius_scale", contact_radius_scale, "0 (packing default) or 1 <= scale < 2");
  if (rind_thickness < 0.0) fail("rind_thickness", rind_thickness, ">= 0 m");
  if (!(density_scale >= 1.0)) fail("density_scale", density_scale, ">= 1");
  if (!(fine_mass_scaling >= 0.0 && fine_mass_scaling <= 1.0))
    fail("fine_mass_scaling", fine_mass_scaling, "0 (none) to 1 (the zone's time step equals the coarse body's)");
  if (fine_mass_scaling > 0.0 && fine_radius == 0.0)
    fail("fine_mass_scaling", fine_mass_scaling, "0 without a fine zone (it scales the fine zone's particles)");
  if (fine_radius != 0.0) {
    if (!(fine_radius > 0.0 && fine_radius < particle_radius))
      fail("fine_radius", fine_radius, "0 (no fine zone) or 0 < fine_radius < particle_radius");
    if (packing != Packing::kRandomDense)
      fail("fine_radius", fine_radius, "0 with the fcc packing (a fine zone needs packing = random)");
    if (!(fine_width > 2.0 * particle_radius && fine_width <= length))
      fail("fine_width", fine_width, "2 particle_radius < width <= length");
    if (!(fine_transition >= 0.0 && fine_width + 2.0 * fine_transition <= length))
      fail("fine_transition", fine_transition, ">= 0 m, with width + 2 transition <= length");
    if (!(fine_zone_centre() >= 0.0 && fine_zone_centre() <= length))
      fail("fine_centre", fine_centre, "negative (mid-length) or 0 <= centre <= length");
  }
  if (!(rind_stiffness_factor > 0.0 && rind_stiffness_factor < 1e3))
    fail("rind_stiffness_factor", rind_stiffness_factor, "0 < factor < 1000");
  if (!(rind_strength_factor > 0.0 && rind_strength_factor < 1e3))
    fail("rind_strength_factor", rind_strength_factor, "0 < factor < 1000");
  if (!(axial_bond_angle == 0.0 || (axial_bond_angle > 0.0 && axial_bond_angle < 0.5 * kPi)))
    fail("axial_bond_angle", axial_bond_angle, "0 (none) or in (0, pi/2) rad");
  if (!(axial_normal_stiffness_factor > 0.0 && axial_normal_stiffness_factor < 1e3))
    fail("axial_normal_stiffness_factor", axial_normal_stiffness_factor, "0 < factor < 1000");
  if (!(axial_tensile_strength_factor > 0.0 && axial_tensile_strength_factor < 1e3))
    fail("axial_tensile_strength_factor", axial_tensile_strength_factor, "0 < factor < 1000");
  // The weakest of N bonds gets about lambda N^(-1/m): at m = 0.5 and 4e4 bonds already 3e-10 of the mean.
  if (!(strength_weibull_modulus == 0.0 || (strength_weibull_modulus >= 0.5 && strength_weibull_modulus <= 1e3)))
    fail("strength_weibull_modulus", strength_weibull_modulus,
         "0 (no scatter) or 0.5 <= m <= 1000 (strength CV 2.2 to 0.001)");
  if (!(std::abs(taper) < 1.0)) fail("taper", taper, "-1 < t < 1 (0: none; D(x) = D (1 + t (x/L - 1/2)))");
  if (!(ovality >= 0.0 && ovality < 0.5)) fail("ovality", ovality, "0 <= e < 0.5 (0: round)");
  if (has_shape()) {
    // The narrowest width, 2 b at the thin end, must hold the largest particle.
    const double narrowest = 2.0 * std::min(half_width_z(0.0), half_width_z(length));
    const double largest = particle_radius * (packing == Packing::kRandomDense ? 1.0 + radius_spread : 1.0);
    if (!(2.0 * largest < narrowest)) {
      std::ostringstream os;
      os << "a narrowest stalk width D (1 - |t|/2) sqrt((1 - e)/(1 + e)) = " << narrowest * 1e3
         << " mm above the largest particle diameter " << 2.0 * largest * 1e3 << " mm";
      if (taper != 0.0) fail("taper", taper, os.str());
      fail("ovality", ovality, os.str());
    }
  }
  material.validate();
  tool.validate();
  self.validate();
  stalk_tool.validate();
  bond.validate();
}

BondParams StalkSpec::rind_bond() const {
  BondParams b = bond;
  b.normal_stiffness *= rind_stiffness_factor;
  b.shear_stiffness *= rind_stiffness_factor;
  b.tensile_strength *= rind_strength_factor;
  b.shear_strength *= rind_strength_factor;
  return b;
}

BondParams StalkSpec::axial_bond(const BondParams& from) const {
  BondParams b = from;
  b.normal_stiffness *= axial_normal_stiffness_factor;
  b.tensile_strength *= axial_tensile_strength_factor;
  return b;
}

std::string StalkStats::describe() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%d particles, %d bonds, mean coordination %.2f, solid fraction %.3f, model mass %.3f g "
                "(real stalk %.3f g)",
                particles, bonds, mean_coordination, solid_fraction, model_mass * 1e3, real_mass * 1e3);
  std::string out = buf;
  if (fine_particles > 0)
    out += ", " + std::to_string(fine_particles) + " of them in the fine zone";
  if (strength_factor_cv > 0.0) {
    std::snprintf(buf, sizeof buf, "; bond strength factors mean %.4f, CV %.4f", strength_factor_mean,
                  strength_factor_cv);
    out += buf;
  }
  if (scaled_mass > model_mass * (1.0 + 1e-12)) {
    std::snprintf(buf, sizeof buf, "; mass scaling: %.3f g scaled (x%.2f overall, up to x%.2f per particle)",
                  scaled_mass * 1e3, scaled_mass / model_mass, max_mass_factor);
    out += buf;
  }
  return out;
}

StalkModel build_stalk(const StalkSpec& spec) {
  spec.validate();
  std::vector<double> radius;
  std::vector<double> scale;
  std::vector<Vec3> centre =
      spec.packing == Packing::kFcc ? fcc_centres(spec, radius) : random_centres(spec, radius, scale);
  if (centre.empty()) throw std::invalid_argument("stalk: no particle fits (particle_radius too large for the diameter)");

  ModelBuilder b;
  StalkModel out;
  out.spec = spec;
  out.stalk_material = b.add_material(spec.material);
  out.tool_material = b.add_material(spec.tool);
  b.set_interaction(out.stalk_material, out.stalk_material, spec.self);
  b.set_interaction(out.stalk_material, out.tool_material, spec.stalk_tool);
  b.set_interaction(out.tool_material, out.tool_material, spec.stalk_tool);
  for (const auto& extra : spec.extra_tools) {
    const MaterialIndex k = b.add_material(extra.material);
    b.set_interaction(out.stalk_material, k, extra.stalk_contact);
    b.set_interaction(out.tool_material, k, extra.stalk_contact);  // tools never touch each other in the engine
    b.set_interaction(k, k, extra.stalk_contact);
    for (MaterialIndex e : out.extra_tool_materials) b.set_interaction(e, k, extra.stalk_contact);
    out.extra_tool_materials.push_back(k);
  }
  const auto pith = b.add_group("pith");
  const auto rind = b.add_group("rind");
  const double R = 0.5 * spec.diameter;
  for (std::size_t i = 0; i < centre.size(); ++i) {
    const Vec3& c = centre[i];
    const double rho = std::sqrt(c.y * c.y + c.z * c.z);
    // Rind: the particles whose surface reaches within rind_thickness of the stalk's (local) surface.
    const bool in_rind = spec.has_shape() ? section_depth(spec, c.x, c.y, c.z) - radius[i] <= spec.rind_thickness
                                          : rho + radius[i] >= R - spec.rind_thickness;
    const ParticleIndex k = b.add_particle(c, radius[i], out.stalk_material, in_rind ? rind : pith);
    if (!scale.empty() && scale[i] != 1.0) {
      b.set_bond_scale(k, scale[i]);
      ++out.stats.fine_particles;
      const double factor = spec.fine_mass_factor(scale[i]);
      if (factor != 1.0) b.set_mass_scale(k, factor);
      out.stats.max_mass_factor = std::max(out.stats.max_mass_factor, factor);
    }
  }
  BondParams bond = spec.bond;
  bond.contact_radius_scale = spec.contact_radius_scale > 0.0 ? spec.contact_radius_scale
                                                              : (spec.packing == Packing::kFcc ? 1.0 + 1e-6 : 1.05);
  b.bond_material(out.stalk_material, bond);
  if (spec.has_rind_bonds()) {
    BondParams rb = spec.rind_bond();
    rb.contact_radius_scale = bond.contact_radius_scale;
    b.bond_group(out.stalk_material, rind, rb);
  }
  if (spec.has_axial_bonds()) {
    const Vec3 axis{1.0, 0.0, 0.0};
    b.bond_direction(out.stalk_material, axis, spec.axial_bond_angle, spec.axial_bond(bond));
    if (spec.has_rind_bonds()) {
      BondParams rb = spec.axial_bond(spec.rind_bond());
      rb.contact_radius_scale = bond.contact_radius_scale;
      b.bond_direction(out.stalk_material, axis, spec.axial_bond_angle, rb, rind);
    }
  }
  if (spec.has_strength_scatter()) {
    const double m = spec.strength_weibull_modulus;
    const std::uint64_t seed = spec.strength_weibull_seed;
    b.set_bond_strength_factor([m, seed](ParticleIndex i, ParticleIndex j) { return weibull_strength_factor(m, seed, i, j); });
  }
  b.set_density_scale(spec.density_scale);
  out.model = b.build();

  const Model& m = *out.model;
  StalkStats& st = out.stats;
  st.particles = m.n_particles();
  st.bonds = m.n_bonds();
  st.mean_coordination = st.particles ? 2.0 * st.bonds / st.particles : 0.0;
  double vol = 0.0;
  for (double r : m.radius) vol += (4.0 / 3.0) * kPi * r * r * r;
  const double cyl = kPi * R * R * spec.length * (1.0 + spec.taper * spec.taper / 12.0);  // envelope_volume()
  st.solid_fraction = vol / cyl;
  st.model_mass = m.total_mass_unscaled();
  st.scaled_mass = m.total_mass();
  st.real_mass = spec.material.density * cyl;
  if (!m.bond_strength_factor.empty()) {
    double sum = 0.0, sum2 = 0.0;
    for (double w : m.bond_strength_factor) sum += w;
    st.strength_factor_mean = sum / m.n_bonds();
    for (double w : m.bond_strength_factor) sum2 += (w - st.strength_factor_mean) * (w - st.strength_factor_mean);
    st.strength_factor_cv = m.n_bonds() > 1 ? std::sqrt(sum2 / (m.n_bonds() - 1)) / st.strength_factor_mean : 0.0;
  }
  return out;
}

// Derivation (affine strain eps of an FCC lattice, cube axes x, y, z; neighbour vectors b = |b| (+-1, +-1, 0)/sqrt2
// and permutations; 6 pairs per particle; volume per particle V = |b|^3 / sqrt2). A bond's energy is
// 1/2 k_n (b^ . eps b)^2 + 1/2 k_t |(eps b)_perp|^2; particles do not rotate under a pure strain (the torques
// of opposite neighbours cancel by centrosymmetry and the symmetry of eps). Summing over the six pair directions
// for eps = diag(e1, e2, e3):  W V = |b|^2 sum_{planes ij} [k_n (e_i+e_j)^2/4 + k_t (e_i-e_j)^2/4], so
// C11 = |b|^2 (k_n + k_t) / V and C12 = |b|^2 (k_n - k_t) / (2V). Uniaxial stress along a cube axis gives
// E = (C11 - C12)(C11 + 2 C12)/(C11 + C12).
double fcc_youngs_modulus(double kn_area, double kt_area, double b) {
  const double c11 = std::sqrt(2.0) * (kn_area + kt_area) / b;
  const double c12 = (kn_area - kt_area) / (std::sqrt(2.0) * b);
  return (c11 - c12) * (c11 + 2.0 * c12) / (c11 + c12);
}

}  // namespace stalklab::dem
