// Builds the bonded kiwifruit-stalk model: a cylinder of bonded spheres along x (x in [0, L], centred on y = z = 0).
// Defaults are the source paper's calibrated stalk (DESIGN.md "Lab protocols"); particle radius and packing are not
// in the paper: r = 0.2 mm (keeps the paper's R_B = 0.164 mm below r, and near the upper Table 3
// levels up to 0.215 mm) on a face-centred cubic lattice: the same stalk as the peer benchmark.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dem/material.h"
#include "dem/model.h"

namespace stalklab::dem {

enum class Packing { kFcc, kRandomDense };
const char* to_string(Packing p);

struct StalkSpec {
  double diameter = 3.68e-3;             // [m] paper: mean of 100 stalks
  double length = 43.84e-3;              // [m] paper: mean of 100 stalks
  double particle_radius = 0.2e-3;       // [m] (random packing: mean radius)
  Packing packing = Packing::kFcc;
  std::uint64_t seed = 1;                // random packing only
  double radius_spread = 0.1;            // random packing: radii uniform in r (1 +- spread), [0, 0.5)
  double solid_fraction = 0.58;          // random packing: target solid fraction before relaxation, (0.2, 0.64]
  double contact_radius_scale = 0.0;     // bond formation; 0 = packing default (FCC 1 + 1e-6, random 1.05)
  double rind_thickness = 0.3e-3;        // [m] particles reaching this close to the surface form group "rind"
  // Rind–pith second bond population (DESIGN.md lists it among the unmodelled effects): bonds between two rind
  // particles get k_n, k_t times rind_stiffness_factor and sigma_max, tau_max times rind_strength_factor; the
  // others (pith, and rind–pith pairs) keep `bond`. Both 1: one homogeneous population (the paper's model).
  double rind_stiffness_factor = 1.0;
  double rind_strength_factor = 1.0;
  bool has_rind_bonds() const { return rind_stiffness_factor != 1.0 || rind_strength_factor != 1.0; }
  BondParams rind_bond() const;          // `bond` with the rind factors applied
  // Axial (fibre) bond population: plant stalks are fibre-reinforced along their axis (vascular bundles), an
  // anisotropy a random packing lacks. Bonds within axial_bond_angle of the stalk axis (x) get k_n times
  // axial_normal_stiffness_factor and sigma_max times axial_tensile_strength_factor (k_t and tau_max stay): stiff
  // and strong in tension along the fibres, as weak in shear as the rest. In the rind they apply on top of the
  // rind factors. Angle 0: none (the paper's isotropic model).
  double axial_bond_angle = 0.0;         // [rad], 0 or in (0, pi/2)
  double axial_normal_stiffness_factor = 1.0;
  double axial_tensile_strength_factor = 1.0;
  bool has_axial_bonds() const { return axial_bond_angle > 0.0; }
  BondParams axial_bond(const BondParams& from) const;  // `from` with the axial factors applied
  // Bond-strength scatter (DESIGN.md lists Weibull strength scatter among the unmodelled effects): each bond's
  // sigma_max and tau_max times one factor w, Weibull-distributed with modulus (shape) m and normalised to mean 1
  // (dem/strength_scatter.h): the mean strength stays and CV(w) = sqrt(Gamma(1+2/m)/Gamma(1+1/m)^2 - 1) (0.36 at
  // m = 3, 0.15 at m = 8). A bond's factor comes from a hash of the seed and its two particle indices, so it is
  // the same for any thread count and on every rebuild. The factor applies on top of the rind, axial and
  // fine-zone populations. m = 0: none (every bond its population's strengths, the paper's model).
  double strength_weibull_modulus = 0.0;  // [-], 0 or in [0.5, 1000]
  std::uint64_t strength_weibull_seed = 1;  // independent of the packing seed
  bool has_strength_scatter() const { return strength_weibull_modulus > 0.0; }
  // Cross-section shape (DESIGN.md lists taper among the unmodelled effects). The builder places particles, and
  // assigns the rind group, against the local surface: an ellipse at x with semi-axes
  //   a(x) = D(x)/2 sqrt((1 + e)/(1 - e))  along y,   b(x) = D(x)/2 sqrt((1 - e)/(1 + e))  along z,
  //   D(x) = D (1 + t (x/L - 1/2)),
  // so D is the mid-length diameter and t the relative difference of the end diameters (D(L) - D(0) = t D), and
  // a b = D(x)^2/4: ovality keeps the section's area (that of the circle of diameter D(x)) and changes its second
  // moments, I_y = pi a b^3 / 4 = (1 - e)/(1 + e) pi D^4/64 about y (bending under a probe along -z) and
  // I_z = (1 + e)/(1 - e) pi D^4/64. Both 0: a cylinder of diameter D (the paper's model).
  double taper = 0.0;                    // t [-], |t| < 1
  double ovality = 0.0;                  // e [-], in [0, 0.5)
  bool has_shape() const { return taper != 0.0 || ovality != 0.0; }
  double diameter_at(double x) const { return diameter * (1.0 + taper * (x / length - 0.5)); }  // D(x) [m]
  double half_width_y(double x) const { return 0.5 * diameter_at(x) * std::sqrt((1.0 + ovality) / (1.0 - ovality)); }
  double half_width_z(double x) const { return 0.5 * diameter_at(x) * std::sqrt((1.0 - ovality) / (1.0 + ovality)); }
  // Volume of the stalk's envelope: pi D^2/4 L (1 + t^2/12) (the mean of (D(x)/D)^2 over the length).
  double envelope_volume() const;        // [m^3]
  // Fine zone (random packing only): a slab across the stalk, fine_width long and centred at fine_centre along x
  // (negative: mid-length, where the bending probe and the shear blade load it), packed with mean radius
  // fine_radius instead of particle_radius, and graded to the coarse packing over fine_transition on each side
  // in kFineTransitionSteps geometric steps of the mean radius (a sharp change leaves a looser layer at the
  // faces, with about 25 % less bonded area per section: a weak plane). A particle of mean radius r_m gets the
  // bond scale lambda = r_m / particle_radius: bonds within a step get R_B times lambda, k_n and k_t over
  // lambda, the same strengths; bonds across steps follow ModelBuilder::set_bond_scale. So the zone keeps the
  // stalk's modulus while a cut through it is resolved finely. The blade force depends on the particle size and the bending strength does not
  // (docs/calibration/bond_ratio_study.md), so the zone resolves a cut at the cost of a slab. Checked at 0.12 mm
  // against the uniform 0.12 mm stalk (the study's "A fine zone"): the same blade force, and bending within the
  // packing scatter. 0: none.
  double fine_radius = 0.0;              // [m], 0 or in (0, particle_radius)
  double fine_width = 4e-3;              // [m], in (0, length]
  double fine_transition = 1.5e-3;       // [m] grading on each side, >= 0 (0: a sharp change)
  double fine_centre = -1.0;             // [m], negative = length / 2
  // Selective mass scaling of the fine zone, as a fraction f in [0, 1] of the full scaling: a particle of bond
  // scale lambda (its mean radius over particle_radius) gets its density times 1 + f (1/lambda^2 - 1). At f = 1
  // the zone's Rayleigh and bond time steps (both ~ r sqrt(rho)) equal the coarse body's, so the run's step is
  // the coarse one instead of lambda times it. Legitimate only where the run stays quasi-static (DESIGN.md):
  // every protocol reports it, and --check-mass-scaling reruns with f / 2 and states the change in F_max.
  double fine_mass_scaling = 0.0;
  // Which protocols build the zone: every one (false), or only those where a blade cuts (true: shear, pick,
  // compare, sweeps; bend and tensile then run the coarse body, unless their command line names a fine radius).
  // The calibrated stalk's zone is a cutting zone: its radius is fitted to the blade force, and neither the bending
  // strength nor the modulus depends on the particle size (docs/calibration/bond_ratio_study.md), so building it
  // under the bending probe would only cost (a 0.055 mm zone doubles a bending run's particle-steps).
  bool fine_zone_cutting_only = false;
  // Density factor of a particle of bond scale lambda (1 outside the fine zone).
  double fine_mass_factor(double lambda) const {
    return lambda < 1.0 ? 1.0 + fine_mass_scaling * (1.0 / (lambda * lambda) - 1.0) : 1.0;
  }
  bool has_fine_zone() const { return fine_radius > 0.0; }
  double fine_zone_centre() const { return fine_centre < 0.0 ? 0.5 * length : fine_centre; }
  double density_scale = 1.0;            // mass scaling (>= 1), reported by every protocol that uses it
  Material material{"stalk", 867.5, 3.25e8, 0.26};       // paper Table 2
  // Stalk–stalk contact is not in the paper: restitution 0.5 and friction 0.5 (generic plant tissue), and no
  // rolling friction, EDEM's default for an interaction whose rolling friction is not given.
  InteractionProperties self{0.5, 0.5, 0.0, RollingModel::kEdemStandard};
  BondParams bond;                       // paper's calibrated set (defaults of BondParams)
  Material tool{"steel", 7850.0, 2.06e11, 0.30};          // paper Table 2
  InteractionProperties stalk_tool{0.365, 0.268, 0.08, RollingModel::kEdemStandard};  // paper abstract/Table 2
  // More tool materials (gripper pads, anvils of other materials), each with its interaction with the stalk;
  // they become materials 2, 3, ... of the model (StalkModel::extra_tool_materials).
  struct ExtraToolMaterial {
    Material material;
    InteractionProperties stalk_contact;
  };
  std::vector<ExtraToolMaterial> extra_tools;
  void validate() const;                 // throws std::invalid_argument naming the field
};

inline constexpr int kFineTransitionSteps = 3;

// A length of the random packing with its mean particle radius.
struct StalkSegment {
  double x0 = 0.0, x1 = 0.0;             // [m]
  double mean_radius = 0.0;              // [m]
};
// The segments of a stalk with a fine zone, in order along x (coarse, steps, fine, steps, coarse; clipped to
// the stalk).
std::vector<StalkSegment> fine_zone_segments(const StalkSpec& spec);

struct StalkStats {
  int particles = 0;
  int bonds = 0;
  int fine_particles = 0;                // of the fine zone and its grading (StalkSpec::fine_radius)
  double mean_coordination = 0.0;        // 2 bonds / particles
  double solid_fraction = 0.0;           // particle volume / cylinder volume
  double model_mass = 0.0;               // [kg] unscaled
  double scaled_mass = 0.0;              // [kg] with mass scaling (density_scale, fine_mass_scaling)
  double max_mass_factor = 1.0;          // largest particle density factor of the selective scaling [-]
  double real_mass = 0.0;                // [kg] rho pi D^2/4 L (times 1 + t^2/12 with a taper)
  // Bond-strength scatter (StalkSpec::strength_weibull_modulus): mean and coefficient of variation of the
  // bonds' strength factors (1 and 0 without scatter).
  double strength_factor_mean = 1.0;     // [-]
  double strength_factor_cv = 0.0;       // [-]
  std::string describe() const;
};

struct StalkModel {
  std::shared_ptr<const Model> model;
  MaterialIndex stalk_material = 0;
  MaterialIndex tool_material = 1;
  std::vector<MaterialIndex> extra_tool_materials;  // of StalkSpec::extra_tools, in order
  StalkStats stats;
  StalkSpec spec;
};

StalkModel build_stalk(const StalkSpec& spec);

// Distance from (y, z) to the surface of the stalk's cross-section at x [m]: positive inside, negative outside
// (the ellipse of StalkSpec::half_width_y and half_width_z; exact, after Eberly 2013, "Distance from a point to an
// ellipse, an ellipsoid, or a hyperellipsoid"). The surface's tilt along x (taper) is left out: with |t| < 1 it
// changes it by a factor cos(atan(t D / 2L)), within 1e-3 of 1 for the paper's stalk (L / D = 12).
double section_depth(const StalkSpec& spec, double x, double y, double z);

// Closed-form Young's modulus along a cube axis of a bonded FCC lattice under affine strain (see the derivation
// in dem/stalk_builder.cpp): C11 = sqrt(2)(k_n+k_t)/b, C12 = (k_n-k_t)/(sqrt(2) b), E = (C11-C12)(C11+2C12)/(C11+C12),
// with k_n = k_n A, k_t = k_t A [N/m] and b the neighbour distance [m].
double fcc_youngs_modulus(double kn_area, double kt_area, double neighbour_distance);

}  // namespace stalklab::dem
