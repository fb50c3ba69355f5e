#include "dem/stalk_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>

#include "dem/cell_grid.h"
#include "dem/constants.h"

namespace stalklab::dem {
namespace {

[[noreturn]] void fail(const std::string& key, double v, const char* valid) {
  std::ostringstream os;
  os << "stalk." << key << " = " << v << " is invalid (valid: " << valid << ")";
  throw std::invalid_argument(os.str());
}

// Uniform double in [0, 1) from the top 53 bits (portable, unlike std::uniform_real_distribution).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::vector<Vec3> fcc_centres(const StalkSpec& s, std::vector<double>& radius) {
  const double r = s.particle_radius;
  const double a = 2.0 * std::sqrt(2.0) * r;  // cube edge; nearest-neighbour distance 2r
  const double rc = 0.5 * s.diameter - r;
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const int nx = static_cast<int>(std::ceil(s.length / a)) + 2;
  const int ny = static_cast<int>(std::ceil(s.diameter / a)) + 2;
  constexpr double kTol = 1e-12;
  std::vector<Vec3> p;
  for (int i = -1; i < nx; ++i)
    for (int j = -ny; j <= ny; ++j)
      for (int k = -ny; k <= ny; ++k)
        for (const Vec3& b : basis) {
          const Vec3 q{(i + b.x) * a + r, (j + b.y) * a, (k + b.z) * a};
          if (q.x >= r - kTol && q.x <= s.length - r + kTol && q.y * q.y + q.z * q.z <= rc * rc + kTol * kTol)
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
// packing starts exactly stress-free. Deterministic for a seed.
std::vector<Vec3> random_centres(const StalkSpec& s, std::vector<double>& radius, std::vector<double>& scale) {
  std::mt19937_64 rng(s.seed);
  const double R = 0.5 * s.diameter, L = s.length, r0 = s.particle_radius;
  // Segments along x with their mean radius: the whole stalk at r0, or with a fine zone coarse | graded steps |
  // fine | graded steps | coarse (fine_zone_segments).
  const std::vector<StalkSegment> seg = s.has_fine_zone() ? fine_zone_segments(s) : std::vector<StalkSegment>{{0.0, L, r0}};
  const double spread2 = 1.0 + s.radius_spread * s.radius_spread;  // E[r^3] / r^3 of the uniform radii
  std::vector<int> first(seg.size() + 1, 0);
  for (std::size_t k = 0; k < seg.size(); ++k) {
    const double r = seg[k].mean_radius, len = seg[k].x1 - seg[k].x0;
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
    if (seg.size() == 1) {  // the plain packing (its random stream is that of every earlier version)
      p[i] = {radius[i] + uniform01(rng) * (L - 2.0 * radius[i]), y, z};
      continue;
    }
    const double x = seg[k].x0 + uniform01(rng) * (seg[k].x1 - seg[k].x0);
    p[i] = {std::clamp(x, radius[i], L - radius[i]), y, z};
  }
  auto confine = [&](int i) {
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
    const double rho = std::sqrt(centre[i].y * centre[i].y + centre[i].z * centre[i].z);
    const ParticleIndex k =
        b.add_particle(centre[i], radius[i], out.stalk_material, rho + radius[i] >= R - spec.rind_thickness ? rind : pith);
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
  b.set_density_scale(spec.density_scale);
  out.model = b.build();

  const Model& m = *out.model;
  StalkStats& st = out.stats;
  st.particles = m.n_particles();
  st.bonds = m.n_bonds();
  st.mean_coordination = st.particles ? 2.0 * st.bonds / st.particles : 0.0;
  double vol = 0.0;
  for (double r : m.radius) vol += (4.0 / 3.0) * kPi * r * r * r;
  const double cyl = kPi * R * R * spec.length;
  st.solid_fraction = vol / cyl;
  st.model_mass = m.total_mass_unscaled();
  st.scaled_mass = m.total_mass();
  st.real_mass = spec.material.density * cyl;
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
