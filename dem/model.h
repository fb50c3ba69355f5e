// The compiled, immutable model (cf. MuJoCo mjModel): particles, materials, interaction table, bond topology and
// rest frames. Many states (dem/state.h) can share one model: sweeps and calibration reuse it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dem/bond_law.h"
#include "dem/material.h"
#include "dem/vec3.h"

namespace stalklab::dem {

using ParticleIndex = int;
using BondIndex = int;
inline constexpr int kNone = -1;

// Definition of a bond population (EDEM "bond parameters"), validated once when the model is compiled.
struct BondParams {
  double normal_stiffness = 7.201e11;    // k_n [N/m^3] > 0
  double shear_stiffness = 2.379e11;     // k_t [N/m^3] >= 0
  double tensile_strength = 5.937e8;     // sigma_max [Pa] > 0
  double shear_strength = 2.354e9;       // tau_max [Pa] > 0
  double radius = 0.164e-3;              // R_B [m]; used when radius_scale == 0
  double radius_scale = 0.0;             // if > 0: R_B = radius_scale * min(Ri, Rj)
  // Formation: pairs whose surfaces lie within the contact radius, i.e. centre distance
  // <= contact_radius_scale * (Ri + Rj), at the formation time (EDEM "contact radius").
  double contact_radius_scale = 1.0 + 1e-6;
  ShearCriterion shear_criterion = ShearCriterion::kEdem;
  NormalCriterion normal_criterion = NormalCriterion::kSigned;  // kAxialMagnitude: EDEM's API example (bond_law.h)
  // EDEM keeps a bond while its contact exists, and the contact lives within the contact radius: with a scale
  // s >= 1 the bond is lost once its centre distance exceeds s (R_i + R_j) (break mode "separation"). 0: never
  // (PC2004: only stress breaks a bond).
  double separation_loss_scale = 0.0;
  void validate() const;
};

// A group names a set of particles (stalk rind, pith, node ...) so that they can later get their own material.
struct ParticleGroup {
  std::string name;
};

struct Model {
  // ---- particles (n_particles) ----
  std::vector<double> radius;            // [m]
  std::vector<double> mass;              // [kg] (mass scaling included: mass_scale times the real mass)
  std::vector<double> mass_scale;        // [-] >= 1: density_scale times the particle's own (selective) factor
  std::vector<double> inv_mass;          // [1/kg]
  std::vector<double> inertia;           // [kg m^2] sphere: 2/5 m r^2 (density scaling included)
  std::vector<double> inv_inertia;       // [1/(kg m^2)]
  std::vector<MaterialIndex> material;   // index into materials
  std::vector<std::uint16_t> group;      // index into groups
  std::vector<Vec3> initial_position;    // [m] positions at formation
  std::vector<ParticleGroup> groups;

  // ---- materials and the symmetric interaction table (n_materials^2, row-major) ----
  std::vector<Material> materials;
  std::vector<ContactCoefficients> pair;  // pair[a * n_materials + b]

  // ---- bonds (n_bonds) ----
  // Bonds of the same population and radius share one entry of bond_types (a small table that stays in cache),
  // so that the bond loop streams only the topology, the type and the rest length.
  std::vector<ParticleIndex> bond_i, bond_j;   // i < j
  std::vector<int> bond_type;                  // index into bond_types
  std::vector<double> bond_rest_length;        // centre distance at formation [m]
  std::vector<Vec3> bond_initial_normal;       // unit i -> j at formation
  std::vector<double> bond_r_eff;              // R* = Ri Rj / (Ri + Rj) of the pair's Hertz contact [m]
  std::vector<double> bond_m_eff;              // m* = mi mj / (mi + mj) [kg] (density scaling included)
  std::vector<BondConstants> bond_types;       // per type
  // Per-bond strength factor (bond-strength scatter, ModelBuilder::set_bond_strength_factor): bond b's sigma_max
  // and tau_max are its type's times bond_strength_factor[b]. Empty: every bond has its type's strengths (and the
  // bond loop reads no such array).
  std::vector<double> bond_strength_factor;    // [-] > 0 (n_bonds) or empty
  // Per-particle incident bonds in CSR form (fixed order: ascending bond index) for deterministic gathers.
  std::vector<int> bond_offsets;               // (n_particles + 1)
  std::vector<int> bond_incidence;             // bond index * 2 + (0 if the particle is bond_i, 1 if bond_j)
  // Bonded partners of each particle, ascending (CSR with bond_offsets): the neighbour list leaves these pairs
  // out, because a bond slot carries its pair's contact too.
  std::vector<int> bond_partners;

  int n_particles() const { return static_cast<int>(radius.size()); }
  int n_bonds() const { return static_cast<int>(bond_i.size()); }
  int n_materials() const { return static_cast<int>(materials.size()); }
  const ContactCoefficients& coefficients(MaterialIndex a, MaterialIndex b) const {
    return pair[static_cast<std::size_t>(a) * materials.size() + static_cast<std::size_t>(b)];
  }
  // The constants of bond b: its type's, with its own strengths where bond_strength_factor is set.
  BondConstants bond_constants(BondIndex b) const {
    BondConstants c = bond_types[bond_type[b]];
    if (!bond_strength_factor.empty()) {
      c.sigma_max *= bond_strength_factor[b];
      c.tau_max *= bond_strength_factor[b];
    }
    return c;
  }
  double strength_factor(BondIndex b) const { return bond_strength_factor.empty() ? 1.0 : bond_strength_factor[b]; }
  double total_mass_unscaled() const;               // [kg] without mass scaling
  double total_mass() const;                        // [kg] with mass scaling (what the dynamics feels)
  double max_radius() const;
  double min_radius() const;
};

// Collects particles, materials and bond populations, then compiles an immutable Model.
class ModelBuilder {
 public:
  MaterialIndex add_material(const Material& m);
  void set_interaction(MaterialIndex a, MaterialIndex b, const InteractionProperties& p);
  std::uint16_t add_group(const std::string& name);
  ParticleIndex add_particle(const Vec3& position, double radius, MaterialIndex material, std::uint16_t group = 0);
  // Bond size scale of a particle (default 1): a bond whose two ends have scales s_i, s_j gets R_B times
  // min(s_i, s_j) (when its population gives R_B as a radius, not as radius_scale, which already follows the
  // particles) and k_n, k_t times 2 / (s_i + s_j); the strengths stay. A parallel bond's stiffness per area is
  // its modulus over its length (Potyondy & Cundall 2004, k_n = E_c / (R_A + R_B)), and the length of a bond
  // between scaled particles is (s_i + s_j) r, so a region packed lambda times finer (s = lambda) keeps the
  // coarse region's modulus and bond strengths: the stalk's fine zone around a cut (StalkSpec::fine_radius).
  // Call after add_particle.
  void set_bond_scale(ParticleIndex i, double scale);
  // Bonds between particles of `material` (both ends) formed from the current positions (the formation time).
  void bond_material(MaterialIndex material, const BondParams& params);
  // A second bond population inside a bonded material: pairs whose two particles both belong to `group` get
  // `params` (stiffnesses, strengths, radius, criterion) instead of the material's; formation still follows the
  // material's contact radius, so the bond network is the same and only the constants of those bonds change.
  // Mixed pairs (one particle in the group) keep the material's set. Call after bond_material for `material`.
  void bond_group(MaterialIndex material, std::uint16_t group, const BondParams& params);
  // A bond population by direction (fibres along a stalk): pairs whose formation normal lies within
  // `max_angle` [rad] of +-`axis` get `params`; with `group` >= 0 only pairs of that group. Rules are applied in
  // the order given, the last match wins (so an axial rule for the rind group, given after the rind's group rule
  // and the axial rule, sets the rind's axial bonds).
  void bond_direction(MaterialIndex material, const Vec3& axis, double max_angle, const BondParams& params,
                      int group = -1);
  // Per-bond strength scatter: every bond formed between particles i < j gets sigma_max and tau_max times
  // factor(i, j) (> 0, finite) on top of its population's (Model::bond_strength_factor). The factor must depend
  // on the pair only, so that the model does not depend on the order of formation. Default: none.
  void set_bond_strength_factor(std::function<double(ParticleIndex i, ParticleIndex j)> factor);
  void set_density_scale(double s);
  // Selective mass scaling (as explicit FE codes scale small elements for quasi-static runs): particle i's
  // density times `factor` (>= 1) on top of the model's density_scale. Its weight stays the real one (gravity acts
  // on the unscaled mass). Call after add_particle.
  void set_mass_scale(ParticleIndex i, double factor);
  int n_particles() const { return static_cast<int>(radius_.size()); }
  const std::vector<Vec3>& positions() const { return position_; }
  std::shared_ptr<const Model> build() const;   // throws std::invalid_argument on bad input

 private:
  std::vector<Material> materials_;
  std::vector<std::pair<std::pair<int, int>, InteractionProperties>> interactions_;
  std::vector<ParticleGroup> groups_;
  std::vector<Vec3> position_;
  std::vector<double> radius_;
  std::vector<MaterialIndex> material_;
  std::vector<std::uint16_t> group_;
  std::vector<double> bond_scale_;
  std::vector<double> mass_scale_;
  std::vector<std::pair<MaterialIndex, BondParams>> bonded_;
  struct BondRule {
    MaterialIndex material;
    int group;            // -1: any
    Vec3 axis;            // unit; with cos_min > 0
    double cos_min;       // 0: any direction
    BondParams params;
  };
  std::vector<BondRule> bond_rules_;
  void check_bond_rule(MaterialIndex material, int group, const BondParams& params, const char* what) const;
  double density_scale_ = 1.0;
  std::function<double(ParticleIndex, ParticleIndex)> strength_factor_;
};

// Candidate pairs (i < j) with centre distance <= cutoff_scale * (Ri + Rj) + extra, sorted by (i, j).
// Cell-list search; used for bond formation and packing.
std::vector<std::pair<int, int>> find_close_pairs(const std::vector<Vec3>& position, const std::vector<double>& radius,
                                                  double cutoff_scale, double extra);

}  // namespace stalklab::dem
