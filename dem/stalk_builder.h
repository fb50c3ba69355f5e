// Builds the bonded kiwifruit-stalk model: a cylinder of bonded spheres along x (x in [0, L], centred on y = z = 0).
// Defaults are the source paper's calibrated stalk (DESIGN.md "Lab protocols"); particle radius and packing are not
// in the paper: r = 0.2 mm (keeps the paper's R_B = 0.164 mm below r, and near the upper Table 3
// levels up to 0.215 mm) on a face-centred cubic lattice: the same stalk as the peer benchmark.
#pragma once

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
  double real_mass = 0.0;                // [kg] rho pi D^2/4 L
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

// Closed-form Young's modulus along a cube axis of a bonded FCC lattice under affine strain (see the derivation
// in dem/stalk_builder.cpp): C11 = sqrt(2)(k_n+k_t)/b, C12 = (k_n-k_t)/(sqrt(2) b), E = (C11-C12)(C11+2C12)/(C11+C12),
// with k_n = k_n A, k_t = k_t A [N/m] and b the neighbour distance [m].
double fcc_youngs_modulus(double kn_area, double kt_area, double neighbour_distance);

}  // namespace stalklab::dem
