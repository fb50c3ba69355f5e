// The stepper: one Model, one State, analytic walls, the neighbour list and the per-step buffers.
// Velocity Verlet (kick-drift-kick) for translation and rotation; spheres have isotropic inertia, so the
// rotational update needs no gyroscopic term and the orientation is advanced by the exact exponential map.
// Results do not depend on the thread count: every force is computed per pair/bond into its own slot and gathered
// per particle in a fixed order (CSR incidence lists), and all reductions run in a fixed order.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/health.h"
#include "dem/mesh_body.h"
#include "dem/model.h"
#include "dem/neighbor_list.h"
#include "dem/state.h"
#include "dem/time_step.h"
#include "dem/wall.h"

namespace stalklab::dem {

struct SimulationSettings {
  double dt = 0.0;                    // [s]; 0 = the automatic limit of TimeStepPolicy
  TimeStepPolicy time_step;
  Vec3 gravity;                       // [m/s^2]; acts on the unscaled mass (mass scaling does not add weight)
  // Damping (EDEM adds none to bonds: the default is none).
  double local_damping = 0.0;         // Cundall non-viscous local damping alpha in [0, 1): F -= alpha |F| sign(v)
  double bond_damping_ratio = 0.0;    // viscous bond damping ratio zeta >= 0: c = 2 zeta sqrt(m* k) per bond dof
  bool bond_torque_feedback = true;   // false: bond moments are not applied to the particles (EDEM internal bond)
  double skin = 0.0;                  // [m] Verlet skin; 0 = 0.25 * smallest radius
  // Use the vector bond kernel where the build has one (dem/bond_kernel.h: AVX-512 or AVX2); false: the scalar
  // law for every bond (the reference the kernel is tested against; same physics to rounding).
  bool vector_kernels = true;
  HealthSettings health;              // the per-step check that stops a run going unstable (dem/health.h)
  void validate() const;
};

struct BreakEvent {
  double time = 0.0;                  // [s]
  BondIndex bond = kNone;
  ParticleIndex i = kNone, j = kNone;
  Vec3 position;                      // contact point [m]
  BreakMode mode = BreakMode::kNone;
  double sigma = 0.0;                 // tension + bending stress at the break [Pa]
  double tau = 0.0;                   // shear + twist stress at the break [Pa]
};

struct Energies {
  double kinetic = 0.0;               // translational + rotational [J] (scaled masses)
  double bond = 0.0;                  // elastic energy stored in intact bonds [J] (their moments only with torque feedback)
  double contact = 0.0;               // Hertz normal elastic energy 8/15 E* sqrt(R*) d^2.5 of particle pairs [J]
  double wall_work = 0.0;             // work done on the particles by the moving walls and mesh bodies [J]
};

// A body outside the particle system that exerts forces on some particles: a fruit bonded to the stalk's end and
// integrated by its own rigid-body dynamics, a spring anchor. The engine calls `apply` once per force evaluation,
// from one thread, after the bond, contact, wall and mesh forces and before local damping, with the positions and
// velocities of the new time (s.time); it adds its forces and torques into s.force and s.torque (never overwrites
// them). dt is the step that led to s.time (0 at the initial evaluation). Its cost should scale with the particles
// it touches, not with all of them.
class ParticleCoupling {
 public:
  virtual ~ParticleCoupling() = default;
  virtual void apply(const Model& model, State& s, double dt) = 0;
};

class Simulation {
 public:
  Simulation(std::shared_ptr<const Model> model, SimulationSettings settings);
  // From a State: State::initial(model) edited, or a checkpoint (a copy of another Simulation's state() of the same
  // model). A checkpoint restarted with the same settings, the same walls (as they are now: sim.wall(w)) and mesh
  // bodies added in the same order, and dt fixed to the first run's dt() (an automatic step is chosen anew from
  // the walls and bodies as added), steps on bit-identically to the uninterrupted run. Wall and mesh reactions,
  // work and the break log start afresh (they are outputs, not state).
  Simulation(std::shared_ptr<const Model> model, SimulationSettings settings, State initial);

  // Before the first step; returns its index. The wall's tangential history is state().wall_history[index]:
  // zero for a new wall, kept when the State it started from carries one (a checkpoint).
  int add_wall(const Wall& wall);
  Wall& wall(int w) { return walls_[w].def; }
  const Wall& wall(int w) const { return walls_[w].def; }
  int n_walls() const { return static_cast<int>(walls_.size()); }
  Vec3 wall_force(int w) const { return walls_[w].reaction; }   // force of the particles on the wall [N]
  Vec3 wall_torque(int w, const Vec3& about) const;             // torque of the particles on the wall [N m]

  // Rigid triangle-mesh bodies (dem/mesh_body.h), before the first step; returns its index. Its contact history
  // is state().mesh_history[index], zero or carried from the State as for walls.
  int add_mesh_body(MeshBody body);
  int n_mesh_bodies() const { return static_cast<int>(meshes_.size()); }
  const MeshBody& mesh_body(int k) const { return meshes_[k].def; }
  const MeshMotion& mesh_motion(int k) const { return meshes_[k].motion; }   // pose and velocity now
  Vec3 mesh_force(int k) const { return meshes_[k].reaction; }               // force of the particles on it [N]
  Vec3 mesh_torque(int k, const Vec3& about) const;                           // torque of the particles on it [N m]
  double mesh_work(int k) const { return meshes_[k].work; }                   // work done by it on the particles [J]
  int mesh_contact_count(int k) const;                                        // particle contacts now
  // Force of the particles on each triangle of body k [N], (n_triangles); `out` is resized.
  void mesh_triangle_forces(int k, std::vector<Vec3>& out) const;

  // Couplings (ParticleCoupling above), before or between steps; applied in the order added.
  void add_coupling(std::shared_ptr<ParticleCoupling> coupling);
  int n_couplings() const { return static_cast<int>(couplings_.size()); }

  // Chooses dt (automatic or checked) and computes the initial forces. Called by the first step() if needed.
  // Throws std::invalid_argument when a user dt exceeds the limit, with the numbers.
  void initialize();
  void step();
  void run(std::int64_t steps);

  const Model& model() const { return *model_; }
  std::shared_ptr<const Model> model_ptr() const { return model_; }
  State& state() { return state_; }
  const State& state() const { return state_; }
  double dt() const { return dt_; }
  const TimeStepReport& time_step_report() const { return dt_report_; }
  const SimulationSettings& settings() const { return settings_; }
  const std::vector<BreakEvent>& breaks() const { return breaks_; }
  // The outputs a checkpoint carries beside the State, for a run restarted from it (lab/checkpoint.h): the break
  // log and the work done so far by each wall and mesh body (n_walls(), n_mesh_bodies() entries), so that the
  // restarted run's records continue those of the run that wrote it. After the walls and bodies are added.
  void restore_outputs(std::vector<BreakEvent> breaks, const std::vector<double>& wall_work,
                       const std::vector<double>& mesh_work);
  Energies energies() const;
  double kinetic_energy() const;      // translational + rotational [J]; cheaper than energies()
  double wall_work(int w) const { return walls_[w].work; }  // work done by wall w on the particles [J]
  const NeighborList& neighbors() const { return neighbors_; }
  std::int64_t neighbor_rebuilds() const { return rebuilds_; }
  double skin() const { return skin_; }  // [m] the Verlet skin now (it follows the fastest particle)
  // FNV-1a over the whole State: time, step, the particles' kinematics, inputs, forces and torques, the bond
  // memory, and every contact history (the pair springs by pair key and only where non-zero, so that the hash
  // does not depend on which extra pairs the neighbour list holds). Not the forces_evaluated flag.
  std::uint64_t state_hash() const;
  // Memory held by the neighbour list, the State's contact histories, the wall and mesh lists and the per-step
  // buffers [bytes].
  double engine_bytes() const;

 private:
  struct WallRuntime {
    Wall def;
    std::vector<int> candidates;      // particles within the skin of the wall at the last list build
    std::vector<Vec3> contrib;        // (candidates) force on each candidate [N]
    std::vector<Vec3> contrib_point;  // (candidates) contact point [m]
    Vec3 displacement;                // wall travel since the last list build [m]
    Vec3 reaction;                    // force of the particles on the wall [N]
    double work = 0.0;                // work done by the wall on the particles [J]
  };
  struct MeshRuntime {
    MeshBody def;
    MeshMotion motion;                // at the current time
    double reach = 0.0;               // [m] largest distance of a vertex from the mesh-frame origin
    std::vector<int> candidates;      // particles within the skin of the body at the last list build
    std::vector<int> tri_offsets;     // (candidates + 1) CSR into tri_list
    std::vector<int> tri_list;        // candidate triangles of each candidate particle
    std::vector<Vec3> contrib;        // (candidates * kMax) force of each contact on the particle [N]
    std::vector<Vec3> contrib_point;  // (candidates * kMax) contact point [m]
    std::vector<int> contrib_tri;     // (candidates * kMax) triangle of the contact, -1 = none
    double displacement = 0.0;        // [m] bound on the travel of any body point since the last list build
    Vec3 reaction;                    // force of the particles on the body [N]
    double work = 0.0;                // [J] work done by the body on the particles
  };
  // The force evaluation at the new time, as named stages in this order (each stage's definition heads it with
  // its inputs => outputs). dt is the step that led here (0 at the initial evaluation).
  void compute_forces(double dt);
  void bond_forces(double dt);
  void pair_forces(double dt);
  void gather_forces();
  void wall_and_mesh_forces(double dt);
  void wall_forces(int w, double dt);
  void mesh_forces(int k, double dt);
  void coupling_forces(double dt);
  void damp_forces();

  void rebuild_mesh_lists(int k);
  void advance_meshes(double dt);     // poses at the new time; travel bounds for the list check
  void rebuild_lists();
  bool lists_stale() const;
  void log_breaks();

  std::shared_ptr<const Model> model_;
  SimulationSettings settings_;
  State state_;
  std::vector<WallRuntime> walls_;
  std::vector<MeshRuntime> meshes_;
  std::vector<std::shared_ptr<ParticleCoupling>> couplings_;
  NeighborList neighbors_;
  TimeStepReport dt_report_;
  double dt_ = 0.0;
  double skin_ = 0.0;                 // [m] current Verlet skin (adapt_skin), >= base_skin_
  double base_skin_ = 0.0;            // [m] settings' skin or 0.25 of the smallest radius
  void adapt_skin();
  bool initialized_ = false;
  HealthDomain domain_;               // where the particles must stay (set by initialize)
  std::int64_t rebuilds_ = 0;
  std::vector<BreakEvent> breaks_;

  // Per-bond and per-pair output slots, gathered per particle.
  std::vector<Vec3> bond_force_;      // (n_bonds) force on j [N]
  std::vector<Vec3> bond_torque_;     // (2 n_bonds) torque on i at 2b, on j at 2b + 1 [N m]
  std::vector<std::uint8_t> bond_mode_;  // (n_bonds) 1 for a bond that broke in this step (not yet logged)
  std::vector<Vec3> bond_point_;      // (n_bonds) contact point of a bond breaking this step [m]
  // Unbonded neighbour pairs (bonded pairs carry their contact in their bond slot).
  std::vector<Vec3> pair_force_;      // (n_pairs) force on j [N]
  std::vector<Vec3> pair_torque_;     // (2 n_pairs) torque on i at 2k, on j at 2k + 1 [N m]
  std::vector<Vec3> carried_history_;  // (n_pairs) list rebuild scratch: the springs carried to the new pairs [m]
  std::vector<Vec3> position_at_build_;  // (n_particles) positions at the last list build [m]
  std::vector<BondDamping> damp_;     // (n_bonds) viscous bond damping; empty when off
};

inline void Simulation::restore_outputs(std::vector<BreakEvent> breaks, const std::vector<double>& wall_work,
                                        const std::vector<double>& mesh_work) {
  if (wall_work.size() != walls_.size() || mesh_work.size() != meshes_.size())
    throw std::invalid_argument("restore_outputs: the work of " + std::to_string(wall_work.size()) + " walls and " +
                                std::to_string(mesh_work.size()) + " mesh bodies for a simulation with " +
                                std::to_string(walls_.size()) + " and " + std::to_string(meshes_.size()));
  breaks_ = std::move(breaks);
  for (std::size_t w = 0; w < walls_.size(); ++w) walls_[w].work = wall_work[w];
  for (std::size_t k = 0; k < meshes_.size(); ++k) meshes_[k].work = mesh_work[k];
}

}  // namespace stalklab::dem
