// The kiwifruit as a rigid ellipsoid integrated by Bullet's rigid-body dynamics (btDiscreteDynamicsWorld),
// bonded to the stalk's end particles by anchor springs, touching kinematic triangle meshes (gripper pads).
//
// Attachment. Each attached particle i gets an anchor point fixed in the fruit frame at its position when
// attached. Every DEM force evaluation adds to the particle
//   F_i = -k (x_i - X_a(t)) - c (v_i - V_a(t)),   c = 2 zeta sqrt(k m_i)
// (an isotropic Kelvin–Voigt spring; X_a, V_a the anchor's world position and velocity), and the opposite force,
// applied at the anchor (torque (X_a - x_c) x (-F_i) about the centre x_c), to the fruit. The spring is never
// removed: the fruit–stalk junction (the receptacle) is far stronger than the stalk's cut section, so the stalk
// breaks first (its bonds do that); breaking the junction is not modelled.
//
// Multi-rate coupling. Bullet steps the fruit with `substep` H, the DEM with its own dt <= H. Between two
// Bullet steps the DEM sees the fruit moving with its last velocities,
//   x_c(t) = x_b + v_b (t - t_b),   world_from_fruit(t) = exp([w_b] (t - t_b)) R_b,
// and the reaction on the fruit is integrated over the interval with the trapezoidal rule, 0.5 dt (F_k-1 + F_k)
// per DEM step: exactly the impulse the particles receive from velocity Verlet's two half kicks, so the total
// momentum of particles + fruit is conserved to rounding at the Bullet step times. Its mean, impulse / H, is
// applied as one constant force and torque in one Bullet step of length H (the time accumulated since the last
// one: H = substep when dt divides it, otherwise up to substep + dt). This is an impulse (r-RESPA-like) scheme
// with a velocity extrapolation; for a fruit on n springs of stiffness k, omega = sqrt(n k / m), it is stable
// for omega H < sqrt(2) and accurate for omega H << 1 (it behaves as a semi-implicit Euler step of the fruit
// with a numerical damping ratio of about omega H / 4, and a period error of order (omega H)^2). The particle
// side needs dt small for the spring with the particle's own mass, sqrt(k / m_i) dt << 1: the scenario's k is
// the bond's k_n pi R_B^2, which the DEM's bond time-step limit already resolves.
//
// Bullet. One world per fruit: the fruit (a custom exact-ellipsoid shape, closed-form principal inertia, sleeping
// disabled, no damping, Bullet's implicit gyroscopic term, i.e. Euler's equations) and the kinematic meshes
// (btBvhTriangleMeshShape, CF_KINEMATIC_OBJECT). Each Bullet step is stepSimulation(H, 0): maxSubSteps = 0
// takes one internal step of exactly H (variable time step, no interpolation). Before it every kinematic body is
// put at its pose at the step's start t_b, with the velocity of its motion function (set in Bullet's pre-tick
// callback, after Bullet's own finite-difference velocity for kinematic bodies). Gravity on the fruit is the
// world's gravity. Bullet's integrator is semi-implicit Euler, so a free fall is x0 + g t (t + H) / 2 at the step
// times (first order in H).
// Broadphase: btSimpleBroadphase (every pair of bodies tested each step; the world holds the fruit and a few
// kinematic meshes). Its overlapping pairs are those whose AABBs overlap now, a function of the bodies' poses,
// unlike btDbvtBroadphase's, which follow its tree's fattened, lazily updated boxes: so a checkpoint needs only the
// pairs' order, not the broadphase's internals (checkpoint() below).
// Contact: Bullet's sequential-impulse solver, two friction directions, combined friction and restitution the
// fruit's (the meshes carry 1 for both and Bullet multiplies them). A rigid contact's penetration is removed by
// split impulses (positional, no velocity: Bullet's default Baumgarte term turns a micrometre of overlap into a
// bounce at H = 10 us); a soft one (FruitSpec::contact_stiffness) is Bullet's implicit spring-damper, its
// penetration in the velocity solve through erp and cfm (split off, the spring would give no force: fruit.cpp).
// Before the solver runs, each fruit contact point is moved onto the true
// ellipsoid where its outward normal is Bullet's contact normal, and the distance is remeasured from there: GJK's
// witness points on a smooth body are up to ~0.1 mm off, which would roll a resting fruit away.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "dem/mesh_body.h"
#include "dem/model.h"
#include "dem/simulation.h"
#include "dem/state.h"
#include "geometry/rigid_transform.h"
#include "geometry/triangle_mesh.h"

namespace stalklab::effectors {

struct FruitSpec {
  double mass = 0.100;                                  // [kg] (> 0)
  Eigen::Vector3d semi_axes = {30e-3, 24e-3, 24e-3};    // [m] ellipsoid semi-axes in the fruit frame (all > 0)
  geometry::RigidTransform world_from_fruit;            // centre and orientation at the start (t = 0)
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // [m/s] of the centre at the start, world axes
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // [rad/s] at the start, world axes
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();    // [m/s^2] on the fruit (Bullet world gravity)
  // [N/m] per attached particle, isotropic spring to its anchor (>= 0; > 0 when particles are attached). The
  // scenario derives it from the bond: k_n * pi R_B^2.
  double attach_stiffness = 0.0;
  double attach_damping_ratio = 0.3;  // [-] zeta >= 0 of each anchor spring with its particle's mass
  double substep = 10e-6;             // [s] Bullet step H (> 0); see the multi-rate note above
  double friction = 0.8;              // [-] fruit-to-kinematic-body Coulomb friction (>= 0)
  double restitution = 0.0;           // [-] fruit-to-kinematic-body restitution in [0, 1]
  // [N/m] Compliance of the fruit's skin and flesh against a kinematic body (a gripper pad): Bullet's soft
  // contact (btCollisionObject::setContactStiffnessAndDamping, without split impulses), F = k d + c v with
  // c = 2 zeta sqrt(k m). A rigid
  // (impulse) contact gives a force loop only impulses m dv / H, hundreds of newtons for a pad closing at
  // 0.2 m/s; 2e4 N/m is a firm kiwifruit (0.25 mm under a 5 N pad; the picking scenario's default). 0: rigid
  // (Bullet's impulse contact).
  double contact_stiffness = 0.0;
  double contact_damping_ratio = 0.7;  // [-] zeta of that contact with the fruit's mass
  void validate() const;              // throws std::invalid_argument naming the key and valid range
};

class FruitBody : public dem::ParticleCoupling {
 public:
  explicit FruitBody(FruitSpec spec);  // validates the spec
  ~FruitBody() override;
  FruitBody(const FruitBody&) = delete;
  FruitBody& operator=(const FruitBody&) = delete;

  // Binds particles to the fruit: each gets an anchor at its current position (s.position) expressed in the fruit
  // frame at the fruit's current pose. Throws std::invalid_argument for an index outside [0, s.n_particles()),
  // a particle attached twice, or attach_stiffness == 0.
  void attach_particles(const std::vector<int>& particles, const dem::State& s);
  // A kinematic body (e.g. a gripper pad) the fruit can touch: a triangle mesh (mesh coordinates) moved by
  // `motion` (world_from_mesh and velocities at time t). Contact is Bullet's, between the convex ellipsoid and
  // the mesh's triangles. Throws std::invalid_argument for a null or empty mesh or an empty motion (pass a
  // function returning a constant MeshMotion for a fixed body). Returns its index.
  int add_kinematic_mesh(std::shared_ptr<const geometry::TriangleMesh> mesh, dem::MeshMotionFn motion);
  int n_kinematic_meshes() const;

  // ParticleCoupling: spring forces on the attached particles at s.time, their reaction accumulated on the
  // fruit, Bullet stepped when `substep` has elapsed since the last Bullet step. Any Model/State pair works
  // while no particle is attached (a free fruit advances with s.time). The first call sets the fruit's start
  // time to s.time - dt.
  void apply(const dem::Model& model, dem::State& s, double dt) override;

  // ---- results, world frame, at time(): the Bullet state extrapolated as the particles see it ----
  Eigen::Vector3d position() const;          // [m] centre
  Eigen::Vector3d velocity() const;          // [m/s] centre (the last Bullet step's)
  Eigen::Vector3d angular_velocity() const;  // [rad/s]
  geometry::RigidTransform world_from_fruit() const;
  Eigen::Vector3d anchor_position(int k) const;   // [m] anchor of the k-th attached particle (attach order)
  Eigen::Vector3d stalk_force() const;       // [N] force of the attached particles on the fruit, last evaluation
  Eigen::Vector3d stalk_torque() const;      // [N m] its torque about the centre, last evaluation
  // [N] force of the fruit ON kinematic body `body`, mean over the last Bullet step (contact impulse / H),
  // normal and friction parts.
  Eigen::Vector3d contact_force(int body) const;
  // [N] force of kinematic body `body` on the fruit over the last Bullet step: -contact_force(body).
  Eigen::Vector3d kinematic_body_force_on(int body) const;
  int contact_points(int body) const;        // Bullet contact points with `body` after the last Bullet step

  int n_attached() const;
  const std::vector<int>& attached_particles() const;
  const FruitSpec& spec() const;
  double time() const;                       // [s] s.time of the last apply (the start time before any)
  double bullet_time() const;                // [s] time of the fruit's Bullet state (t_b)
  std::int64_t bullet_steps() const;         // Bullet steps taken

  // ---- checkpoint and restart (lab/checkpoint.h) ----
  // The fruit's whole state between two engine steps, as bytes: its clock and the impulse accumulated over the
  // current Bullet interval, the attached particles and their anchors, each kinematic body's contact impulse of
  // the last Bullet step, and what Bullet keeps from one step to the next that changes the next step: the rigid
  // body (pose, velocities, their interpolation copies, push and turn velocities, deactivation time), the
  // kinematic bodies' poses and velocities, the broadphase's overlapping pairs in their order, and every
  // persistent contact manifold in the dispatcher's order (the order the solver sweeps them in) with its points:
  // local and world points, normal, distance, combined friction, restitution and contact stiffness and damping,
  // the applied normal and friction impulses that warm-start the next solve, the friction directions, lifetimes
  // and flags. Bullet's other caches are rebuilt every step (AABBs, islands, the solver's bodies and
  // constraints, the per-triangle collision algorithms) or hold no state (the broadphase, see above).
  std::string checkpoint() const;
  // Puts a checkpoint() back into a FruitBody built from the same spec, with the same kinematic meshes added in
  // the same order (the same motions), no particle attached and not yet applied; it then steps on bit-identically
  // to the fruit that wrote it (tests/effectors/test_fruit.cpp, FruitCheckpoint). Throws dem::StateFormatError
  // naming `source` for bytes that are damaged or of another fruit (another number of kinematic meshes).
  void restore(std::string_view bytes, const std::string& source);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Principal moments of inertia of a solid ellipsoid of uniform density, in its own axes [kg m^2] (3):
//   I_x = m (b^2 + c^2) / 5, I_y = m (a^2 + c^2) / 5, I_z = m (a^2 + b^2) / 5.
// Set on the btRigidBody directly (Bullet's calculateLocalInertia approximates most shapes by their bounding box).
Eigen::Vector3d ellipsoid_inertia(double mass, const Eigen::Vector3d& semi_axes);

}  // namespace stalklab::effectors
