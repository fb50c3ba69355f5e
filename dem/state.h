// Mutable simulation state (cf. MuJoCo mjData): everything that changes while stepping one Model, grouped by the
// stage of Simulation::step that writes it (as mjData groups its fields). A copy of Simulation::state() is a
// checkpoint: Simulation(model, settings, copy), given the same walls and mesh bodies, steps on bit-identically.
#pragma once

#include <cstdint>
#include <vector>

#include "dem/model.h"
#include "dem/vec3.h"

namespace stalklab::dem {

// The tangential history of one contact of one particle with a mesh body (dem/mesh_body.h): contacts are matched
// from step to step by their normal, so the spring follows the particle across coplanar triangles.
struct MeshContactHistory {
  Vec3 normal;                               // unit contact normal at the last step (zero: free slot)
  Vec3 spring;                               // tangential spring [m]
};

struct State {
  // ---- integration (Simulation::step: kick, drift, kick) ----
  double time = 0.0;                         // [s]
  std::int64_t step = 0;                     // steps taken
  std::vector<Vec3> position;                // [m] (n_particles)
  std::vector<Quat> orientation;             // world_from_body, unit (n_particles)
  std::vector<Vec3> velocity;                // [m/s] (n_particles)
  std::vector<Vec3> angular_velocity;        // [rad/s], world frame (n_particles)

  // ---- inputs: set by the caller, read by the gather and the kicks ----
  std::vector<Vec3> external_force;          // [N] user-applied load, constant until changed (n_particles)
  std::vector<std::uint8_t> fixed;           // 1: velocity held at its current value (prescribed motion)

  // ---- bond stage (n_bonds); see BondMemory ----
  std::vector<double> bond_fn;               // [N] normal force on j along n (negative = tension)
  std::vector<Vec3> bond_ft;                 // [N] shear force on j
  std::vector<double> bond_mn;               // [N m] twisting moment on j
  std::vector<Vec3> bond_mt;                 // [N m] bending moment on j
  std::vector<Vec3> bond_normal;             // unit i -> j at the last update
  std::vector<std::uint8_t> bond_broken;     // 0 intact, 1 broken
  // Tangential spring of the bonded pair's Hertz–Mindlin contact where the spheres overlap [m]; kept in the
  // bond's slot for the whole run, broken or not (a bonded pair is never in the neighbour list).
  std::vector<Vec3> bond_contact_history;

  // ---- pair stage: the unbonded neighbour pairs ----
  // Tangential springs keyed by pair: the pairs of the neighbour list at its last build (i < j, sorted by (i, j)),
  // zero where they do not touch. A list rebuild carries each spring over to the same pair of the new list (a new
  // pair starts at zero); a Simulation started from this State does the same at its first build, so the springs
  // survive whatever list it builds (every touching pair is listed).
  std::vector<int> pair_i, pair_j;           // (n_pairs)
  std::vector<Vec3> pair_history;            // [m] (n_pairs)

  // ---- walls and mesh bodies stage (one entry per wall / body, in the order added to the Simulation) ----
  std::vector<std::vector<Vec3>> wall_history;  // [m] (n_walls, n_particles) tangential spring per particle
  // (n_mesh_bodies, n_particles * kMaxMeshContactsPerParticle): slots [i * kMax, (i + 1) * kMax) are particle i's
  std::vector<std::vector<MeshContactHistory>> mesh_history;

  // ---- the force evaluation's result (gather, walls and meshes, couplings, damping) ----
  std::vector<Vec3> force;                   // [N] total force at the last evaluation (damping included)
  std::vector<Vec3> torque;                  // [N m] (n_particles)
  // True once force, torque and the histories hold the evaluation at `time` (the Simulation sets it). A Simulation
  // started from such a State kicks its first step with these forces, as the run that wrote it would, instead of
  // evaluating anew at dt = 0 (with the end-of-step velocities, where the run used the half-step ones, and with a
  // second, zero-length update of the bond and contact springs). Clear it after editing positions or velocities
  // so that the edit is evaluated before the first kick.
  bool forces_evaluated = false;

  static State initial(const Model& model);  // at rest at the formation positions, bonds unloaded, no contacts
  int n_particles() const { return static_cast<int>(position.size()); }
  int n_intact_bonds() const;
};

}  // namespace stalklab::dem
