// The fruit as a Bullet rigid body coupled to the stalk particles (see fruit.h for the scheme).
#include "effectors/fruit.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Geometry>
#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <btBulletDynamicsCommon.h>

#include "dem/state_io.h"

namespace stalklab::effectors {
namespace {

// Collision margin of the fruit shape as a fraction of its smallest semi-axis. GJK works on the core ellipsoid
// (semi-axes shrunk by the margin) swept by a sphere of the margin, which keeps the true semi-axes along the axes
// and bulges out of the true ellipsoid by at most ~margin * (1 - b/a) elsewhere (about 1 um for the default
// fruit); the contact points and distances are then moved onto the true ellipsoid (exact_contact_points).
// Bullet's default margin (0.04 m) would exceed the fruit.
constexpr double kMarginFraction = 0.01;
// A Bullet step is due when the accumulated DEM time reaches substep within this relative rounding allowance
// (sums of dt drift by a few ulps).
constexpr double kSubstepRoundoff = 1e-9;
// Bodies the broadphase has room for: the fruit and its kinematic meshes (gripper pads).
constexpr int kMaxBulletBodies = 64;

btVector3 to_bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d to_eigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d to_eigen(const dem::Vec3& v) { return {v.x, v.y, v.z}; }
dem::Vec3 to_vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

btTransform to_bt(const geometry::RigidTransform& x) {
  const Eigen::Matrix3d& r = x.rotation;
  btMatrix3x3 basis(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2));
  return btTransform(basis, to_bt(x.translation));
}

geometry::RigidTransform to_rigid(const btTransform& t) {
  geometry::RigidTransform x;
  const btMatrix3x3& b = t.getBasis();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) x.rotation(i, j) = b[i][j];
  x.translation = to_eigen(t.getOrigin());
  return x;
}

// Exact rotation exp([w] tau) as a matrix.
Eigen::Matrix3d rotation_exp(const Eigen::Vector3d& w, double tau) {
  const double angle = w.norm() * tau;
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w.normalized()).toRotationMatrix();
}

// A solid ellipsoid {x : sum (x_i / a_i)^2 <= 1} for Bullet's GJK/EPA. btMultiSphereShape with non-uniform local
// scaling is not one: its support point in direction d is S d r, which lies on the ellipsoid but is not the
// extreme point S^2 d / |S d| unless d is along an axis. The shape is the core ellipsoid (semi-axes a_i - margin)
// swept by a sphere of the margin, as Bullet's convex shapes are.
ATTRIBUTE_ALIGNED16(class) EllipsoidShape : public btConvexInternalShape {
 public:
  BT_DECLARE_ALIGNED_ALLOCATOR();

  EllipsoidShape(const btVector3& semi_axes, btScalar margin) : semi_axes_(semi_axes) {
    m_shapeType = CUSTOM_CONVEX_SHAPE_TYPE;
    core_ = semi_axes - btVector3(margin, margin, margin);
    m_implicitShapeDimensions = core_;
    m_collisionMargin = margin;
  }

  // Support of the core: argmax_x d.x over the ellipsoid = A^2 d / |A d| (A = diag(core)).
  btVector3 localGetSupportingVertexWithoutMargin(const btVector3& d) const override {
    const btVector3 ad = d * core_;  // component-wise
    const btScalar n = ad.length();
    if (n < SIMD_EPSILON) return btVector3(core_.x(), 0, 0);
    return (core_ * ad) / n;
  }

  void batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* vectors, btVector3* out,
                                                         int n) const override {
    for (int i = 0; i < n; ++i) out[i] = localGetSupportingVertexWithoutMargin(vectors[i]);
  }

  // AABB of the shape GJK sees, the core swept by the margin: the core ellipsoid's exact extent along world axis j,
  // sqrt(sum_i (R_ji core_i)^2), plus the margin. (Not the true ellipsoid's: the swept core bulges out of it by up
  // to ~margin (1 - b/a) off the axes, and a box that misses the bulge misses contacts.)
  void getAabb(const btTransform& t, btVector3& aabb_min, btVector3& aabb_max) const override {
    const btMatrix3x3& r = t.getBasis();
    btVector3 half;
    for (int j = 0; j < 3; ++j) half[j] = (r[j] * core_).length() + m_collisionMargin;
    aabb_min = t.getOrigin() - half;
    aabb_max = t.getOrigin() + half;
  }

  void calculateLocalInertia(btScalar mass, btVector3& inertia) const override {
    inertia = to_bt(ellipsoid_inertia(mass, to_eigen(semi_axes_)));
  }

  // Scaling would break the exact ellipsoid; the shape is built at its size and ignores it.
  void setLocalScaling(const btVector3&) override {}

  const char* getName() const override { return "StalkLabEllipsoid"; }

  // The point of the true ellipsoid (full semi-axes) whose outward normal is along u: S^2 u / |S u|.
  btVector3 true_support(const btVector3& u) const {
    const btVector3 au = u * semi_axes_;
    const btScalar n = au.length();
    if (n < SIMD_EPSILON) return btVector3(semi_axes_.x(), 0, 0);
    return (semi_axes_ * au) / n;
  }

 private:
  btVector3 semi_axes_;  // [m] full semi-axes (core + margin)
  btVector3 core_;       // [m] semi-axes of the core
};

// The dynamics world with one hook: the fruit's contact points are made exact before the solver reads them.
// GJK's witness points on a smooth shape lie up to ~0.1 mm off the true contact (its distance converges much
// faster than its witness points), which on a 24 mm fruit resting on a plate is a spurious torque that rolls it
// away. Given Bullet's contact normal n (accurate), the fruit's contact point is the point of the true ellipsoid
// whose outward normal is -n (fruit = body A) or n (fruit = body B); the signed distance is measured from it to
// the plane through the other body's witness point (exact for a face contact, where that witness may slide
// within the face), and the other point is the fruit's point moved by that distance along n.
class FruitWorld : public btDiscreteDynamicsWorld {
 public:
  using Hook = void (*)(void* user);
  FruitWorld(btDispatcher* d, btBroadphaseInterface* b, btConstraintSolver* s, btCollisionConfiguration* c)
      : btDiscreteDynamicsWorld(d, b, s, c) {}
  void set_before_solve(Hook hook, void* user) {
    hook_ = hook;
    user_ = user;
  }
  void solveConstraints(btContactSolverInfo& info) override {
    if (hook_) hook_(user_);
    btDiscreteDynamicsWorld::solveConstraints(info);
  }

 private:
  Hook hook_ = nullptr;
  void* user_ = nullptr;
};

struct KinematicMesh {
  std::shared_ptr<const geometry::TriangleMesh> mesh;  // owns the arrays Bullet reads (declared first)
  std::unique_ptr<btTriangleIndexVertexArray> arrays;  // views mesh's vertices and triangles, no copy
  std::unique_ptr<btBvhTriangleMeshShape> shape;
  std::unique_ptr<btRigidBody> body;
  dem::MeshMotionFn motion;
  dem::MeshMotion now;                                 // at the start of the current Bullet step
  Eigen::Vector3d impulse_on_body = Eigen::Vector3d::Zero();  // [N s] from the fruit over the last Bullet step
  int n_points = 0;
};

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

[[noreturn]] void bad(const std::string& key, const std::string& value, const std::string& range) {
  throw std::invalid_argument("FruitSpec." + key + " = " + value + ": must be " + range);
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

std::string fmt(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

}  // namespace

Eigen::Vector3d ellipsoid_inertia(double mass, const Eigen::Vector3d& semi_axes) {
  const Eigen::Vector3d s2 = semi_axes.cwiseProduct(semi_axes);
  return (mass / 5.0) * Eigen::Vector3d(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y());
}

void FruitSpec::validate() const {
  if (!(std::isfinite(mass) && mass > 0.0)) bad("mass", fmt(mass), "> 0 [kg]");
  if (!finite(semi_axes) || !(semi_axes.minCoeff() > 0.0))
    bad("semi_axes", fmt(semi_axes), "all > 0 and finite [m]");
  if (!world_from_fruit.translation.allFinite() || !world_from_fruit.rotation.allFinite() ||
      !world_from_fruit.is_rigid(1e-9))
    bad("world_from_fruit", "(rotation/translation)", "a finite rigid transform (orthonormal rotation, det +1)");
  if (!finite(velocity)) bad("velocity", fmt(velocity), "finite [m/s]");
  if (!finite(angular_velocity)) bad("angular_velocity", fmt(angular_velocity), "finite [rad/s]");
  if (!finite(gravity)) bad("gravity", fmt(gravity), "finite [m/s^2]");
  if (!(std::isfinite(attach_stiffness) && attach_stiffness >= 0.0))
    bad("attach_stiffness", fmt(attach_stiffness), ">= 0 [N/m] (> 0 when particles are attached)");
  if (!(std::isfinite(attach_damping_ratio) && attach_damping_ratio >= 0.0))
    bad("attach_damping_ratio", fmt(attach_damping_ratio), ">= 0 [-]");
  if (!(std::isfinite(substep) && substep > 0.0)) bad("substep", fmt(substep), "> 0 [s]");
  if (!(std::isfinite(friction) && friction >= 0.0)) bad("friction", fmt(friction), ">= 0 [-]");
  if (!(std::isfinite(restitution) && restitution >= 0.0 && restitution <= 1.0))
    bad("restitution", fmt(restitution), "in [0, 1] [-]");
  if (!(std::isfinite(contact_stiffness) && contact_stiffness >= 0.0))
    bad("contact_stiffness", fmt(contact_stiffness), ">= 0 [N/m] (0: rigid)");
  if (!(std::isfinite(contact_damping_ratio) && contact_damping_ratio >= 0.0))
    bad("contact_damping_ratio", fmt(contact_damping_ratio), ">= 0 [-]");
}

struct FruitBody::Impl {
  FruitSpec spec;

  // Bullet world; destroyed in reverse order (world before solver, broadphase, dispatcher, configuration).
  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btSimpleBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<FruitWorld> world;
  std::unique_ptr<EllipsoidShape> shape;
  std::unique_ptr<btRigidBody> body;
  std::vector<std::unique_ptr<KinematicMesh>> meshes;

  // Fruit state at the last Bullet step (t_b), read back from Bullet.
  Eigen::Vector3d x_b, v_b, w_b;
  Eigen::Matrix3d r_b;
  double t_b = 0.0;
  double time = 0.0;            // [s] of the last apply
  bool started = false;         // apply has been called
  std::int64_t steps = 0;

  // Attachment.
  std::vector<int> particles;
  std::vector<Eigen::Vector3d> anchor_local;  // [m] anchors in the fruit frame (particles)

  // Accumulation over the current Bullet interval (trapezoidal rule).
  double elapsed = 0.0;                                      // [s] DEM time since the last Bullet step
  Eigen::Vector3d impulse = Eigen::Vector3d::Zero();         // [N s] on the fruit
  Eigen::Vector3d angular_impulse = Eigen::Vector3d::Zero(); // [N m s] about the centre
  Eigen::Vector3d force_now = Eigen::Vector3d::Zero();       // [N] on the fruit, last evaluation
  Eigen::Vector3d torque_now = Eigen::Vector3d::Zero();      // [N m] about the centre, last evaluation
  double last_step_length = 0.0;                             // [s] H of the last Bullet step

  ~Impl() {
    if (!world) return;
    for (auto& m : meshes) world->removeRigidBody(m->body.get());
    if (body) world->removeRigidBody(body.get());
  }

  void read_back() {
    const btTransform& t = body->getCenterOfMassTransform();
    const geometry::RigidTransform x = to_rigid(t);
    x_b = x.translation;
    r_b = x.rotation;
    v_b = to_eigen(body->getLinearVelocity());
    w_b = to_eigen(body->getAngularVelocity());
  }

  geometry::RigidTransform pose_at(double t) const {
    const double tau = t - t_b;
    geometry::RigidTransform x;
    x.rotation = rotation_exp(w_b, tau) * r_b;
    x.translation = x_b + tau * v_b;
    return x;
  }

  void place_meshes(double t) {
    for (auto& m : meshes) {
      m->now = m->motion(t);
      const btTransform tr = to_bt(m->now.world_from_mesh);
      m->body->setWorldTransform(tr);
      m->body->setInterpolationWorldTransform(tr);
      m->body->setLinearVelocity(to_bt(m->now.velocity));
      m->body->setAngularVelocity(to_bt(m->now.angular_velocity));
    }
  }

  // Bullet sets a kinematic body's velocity from the change of its transform since the last step
  // (btRigidBody::saveKinematicState); this runs after that, at the start of the internal step.
  static void pre_tick(btDynamicsWorld* world, btScalar) {
    auto* self = static_cast<Impl*>(world->getWorldUserInfo());
    for (auto& m : self->meshes) {
      m->body->setLinearVelocity(to_bt(m->now.velocity));
      m->body->setAngularVelocity(to_bt(m->now.angular_velocity));
    }
  }

  static void exact_contact_points(void* user) {
    auto* self = static_cast<Impl*>(user);
    const btTransform& tf = self->body->getWorldTransform();
    const int n = self->dispatcher->getNumManifolds();
    for (int k = 0; k < n; ++k) {
      btPersistentManifold* man = self->dispatcher->getManifoldByIndexInternal(k);
      const bool fruit_is_a = man->getBody0() == self->body.get();
      if (!fruit_is_a && man->getBody1() != self->body.get()) continue;
      const btTransform& to = (fruit_is_a ? man->getBody1() : man->getBody0())->getWorldTransform();
      for (int p = 0; p < man->getNumContacts(); ++p) {
        btManifoldPoint& pt = man->getContactPoint(p);
        const btVector3 normal = pt.m_normalWorldOnB;  // from B towards A
        const btVector3 outward = fruit_is_a ? -normal : normal;
        const btVector3 on_fruit = tf(self->shape->true_support(tf.getBasis().transpose() * outward));
        if (fruit_is_a) {
          const btScalar distance = (on_fruit - pt.m_positionWorldOnB).dot(normal);
          pt.m_positionWorldOnA = on_fruit;
          pt.m_positionWorldOnB = on_fruit - distance * normal;
          pt.m_distance1 = distance;
          pt.m_localPointA = tf.invXform(pt.m_positionWorldOnA);
          pt.m_localPointB = to.invXform(pt.m_positionWorldOnB);
        } else {
          const btScalar distance = (pt.m_positionWorldOnA - on_fruit).dot(normal);
          pt.m_positionWorldOnB = on_fruit;
          pt.m_positionWorldOnA = on_fruit + distance * normal;
          pt.m_distance1 = distance;
          pt.m_localPointA = to.invXform(pt.m_positionWorldOnA);
          pt.m_localPointB = tf.invXform(pt.m_positionWorldOnB);
        }
      }
    }
  }

  void step_bullet() {
    const double h = elapsed;
    body->applyCentralForce(to_bt(impulse / h));
    body->applyTorque(to_bt(angular_impulse / h));
    place_meshes(t_b);
    world->stepSimulation(h, 0);  // maxSubSteps = 0: one internal step of exactly h
    t_b = time;                   // = t_b + h up to rounding; keeps Bullet on the DEM clock
    ++steps;
    last_step_length = h;
    elapsed = 0.0;
    impulse.setZero();
    angular_impulse.setZero();
    read_back();
    collect_contacts();
  }

  // Contact impulses of the last step, per kinematic body. Bullet's solver applies, on body A of a manifold,
  // m_appliedImpulse along m_normalWorldOnB and the lateral impulses along m_lateralFrictionDir1/2; body B gets
  // the opposite.
  void collect_contacts() {
    for (auto& m : meshes) {
      m->impulse_on_body.setZero();
      m->n_points = 0;
    }
    const int n = dispatcher->getNumManifolds();
    for (int k = 0; k < n; ++k) {
      const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(k);
      const btCollisionObject* a = man->getBody0();
      const btCollisionObject* b = man->getBody1();
      const bool fruit_is_a = a == body.get();
      if (!fruit_is_a && b != body.get()) continue;
      const btCollisionObject* other = fruit_is_a ? b : a;
      for (auto& m : meshes) {
        if (m->body.get() != other) continue;
        for (int p = 0; p < man->getNumContacts(); ++p) {
          const btManifoldPoint& pt = man->getContactPoint(p);
          const btVector3 on_a = pt.m_normalWorldOnB * pt.getAppliedImpulse() +
                                 pt.m_lateralFrictionDir1 * pt.m_appliedImpulseLateral1 +
                                 pt.m_lateralFrictionDir2 * pt.m_appliedImpulseLateral2;
          // impulse on the mesh = -(impulse on the fruit)
          m->impulse_on_body += fruit_is_a ? -to_eigen(on_a) : to_eigen(on_a);
          ++m->n_points;
        }
      }
    }
  }
};

FruitBody::FruitBody(FruitSpec spec) : impl_(std::make_unique<Impl>()) {
  spec.validate();
  Impl& m = *impl_;
  m.spec = std::move(spec);
  const FruitSpec& s = m.spec;

  m.config = std::make_unique<btDefaultCollisionConfiguration>();
  m.dispatcher = std::make_unique<btCollisionDispatcher>(m.config.get());
  m.broadphase = std::make_unique<btSimpleBroadphase>(kMaxBulletBodies);
  m.solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  m.world = std::make_unique<FruitWorld>(m.dispatcher.get(), m.broadphase.get(), m.solver.get(),
                                                      m.config.get());
  m.world->setGravity(to_bt(s.gravity));
  // Isotropic friction: without this flag Bullet adds one friction direction per contact point.
  m.world->getSolverInfo().m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  // A rigid contact's penetration is always removed by split impulses (a positional correction that adds no
  // velocity). Bullet's default corrects penetrations shallower than 4 cm through the velocity (Baumgarte,
  // erp / h): at h = 10 us a micrometre of overlap became a bounce of centimetres per second, whatever the
  // restitution. A soft contact (contact_stiffness > 0) must not split: its spring is the penetration term of
  // the velocity solve (erp = h k / (h k + c), cfm = 1 / (h k + c) per unit step, the implicit spring-damper of
  // the ODE manual's "Soft constraint and constraint force mixing", btSequentialImpulseConstraintSolver::
  // setupContactConstraint), and split off into the positional push it gives no force at all: the contact was a
  // damper c v, and a pad held at a set force crept into the fruit (tests/lab/test_picking.cpp).
  m.world->getSolverInfo().m_splitImpulse = s.contact_stiffness > 0.0 ? 0 : 1;
  m.world->getSolverInfo().m_splitImpulsePenetrationThreshold = BT_LARGE_FLOAT;
  m.world->setInternalTickCallback(&Impl::pre_tick, &m, /*isPreTick=*/true);
  m.world->set_before_solve(&Impl::exact_contact_points, &m);

  const double margin = kMarginFraction * s.semi_axes.minCoeff();
  m.shape = std::make_unique<EllipsoidShape>(to_bt(s.semi_axes), margin);
  const Eigen::Vector3d inertia = ellipsoid_inertia(s.mass, s.semi_axes);
  btRigidBody::btRigidBodyConstructionInfo info(s.mass, nullptr, m.shape.get(), to_bt(inertia));
  info.m_startWorldTransform = to_bt(s.world_from_fruit);
  info.m_friction = s.friction;
  info.m_restitution = s.restitution;
  info.m_linearDamping = 0.0;
  info.m_angularDamping = 0.0;
  m.body = std::make_unique<btRigidBody>(info);
  m.body->setActivationState(DISABLE_DEACTIVATION);
  if (s.contact_stiffness > 0.0)
    m.body->setContactStiffnessAndDamping(s.contact_stiffness,
                                          2.0 * s.contact_damping_ratio * std::sqrt(s.contact_stiffness * s.mass));
  m.body->setLinearVelocity(to_bt(s.velocity));
  m.body->setAngularVelocity(to_bt(s.angular_velocity));
  m.world->addRigidBody(m.body.get());
  m.read_back();
  // Exactly the spec's pose (Bullet's basis round trip is exact, but the spec is the reference).
  m.x_b = s.world_from_fruit.translation;
  m.r_b = s.world_from_fruit.rotation;
}

FruitBody::~FruitBody() = default;

void FruitBody::attach_particles(const std::vector<int>& particles, const dem::State& s) {
  Impl& m = *impl_;
  if (!(m.spec.attach_stiffness > 0.0))
    throw std::invalid_argument("FruitBody::attach_particles: FruitSpec.attach_stiffness = " +
                                fmt(m.spec.attach_stiffness) + ": must be > 0 [N/m] when particles are attached");
  std::vector<int> all = m.particles;
  for (int p : particles) {
    if (p < 0 || p >= s.n_particles())
      throw std::invalid_argument("FruitBody::attach_particles: particle " + std::to_string(p) +
                                  " outside [0, " + std::to_string(s.n_particles()) + ")");
    if (std::find(all.begin(), all.end(), p) != all.end())
      throw std::invalid_argument("FruitBody::attach_particles: particle " + std::to_string(p) +
                                  " attached twice");
    all.push_back(p);
  }
  const geometry::RigidTransform fruit_from_world = m.pose_at(m.time).inverse();
  for (int p : particles) {
    m.particles.push_back(p);
    m.anchor_local.push_back(fruit_from_world.apply_point(to_eigen(s.position[p])));
  }
}

int FruitBody::add_kinematic_mesh(std::shared_ptr<const geometry::TriangleMesh> mesh, dem::MeshMotionFn motion) {
  if (!mesh || mesh->empty())
    throw std::invalid_argument("FruitBody::add_kinematic_mesh: mesh is null or has no triangles");
  if (!motion)
    throw std::invalid_argument("FruitBody::add_kinematic_mesh: motion is empty (pass a function returning a "
                                "constant MeshMotion for a fixed body)");
  Impl& m = *impl_;
  if (static_cast<int>(m.meshes.size()) + 1 >= kMaxBulletBodies)
    throw std::invalid_argument("FruitBody::add_kinematic_mesh: at most " + std::to_string(kMaxBulletBodies - 1) +
                                " kinematic meshes");
  auto km = std::make_unique<KinematicMesh>();
  km->mesh = std::move(mesh);
  km->motion = std::move(motion);
  km->arrays = std::make_unique<btTriangleIndexVertexArray>();
  btIndexedMesh part;
  part.m_numTriangles = km->mesh->num_triangles();
  part.m_triangleIndexBase = reinterpret_cast<const unsigned char*>(km->mesh->triangles().data());
  part.m_triangleIndexStride = static_cast<int>(sizeof(geometry::Triangle));
  part.m_indexType = PHY_INTEGER;
  part.m_numVertices = km->mesh->num_vertices();
  part.m_vertexBase = reinterpret_cast<const unsigned char*>(km->mesh->vertices().data());
  part.m_vertexStride = static_cast<int>(sizeof(Eigen::Vector3d));
  part.m_vertexType = PHY_DOUBLE;
  km->arrays->addIndexedMesh(part, PHY_INTEGER);
  km->shape = std::make_unique<btBvhTriangleMeshShape>(km->arrays.get(), /*useQuantizedAabbCompression=*/true);

  km->now = km->motion(m.time);
  btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, km->shape.get(), btVector3(0, 0, 0));
  info.m_startWorldTransform = to_bt(km->now.world_from_mesh);
  info.m_friction = 1.0;     // combined = fruit's friction * 1
  info.m_restitution = 1.0;  // combined = fruit's restitution * 1
  km->body = std::make_unique<btRigidBody>(info);
  km->body->setCollisionFlags(km->body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  km->body->setActivationState(DISABLE_DEACTIVATION);
  m.world->addRigidBody(km->body.get());
  m.meshes.push_back(std::move(km));
  m.place_meshes(m.t_b);
  return static_cast<int>(m.meshes.size()) - 1;
}

int FruitBody::n_kinematic_meshes() const { return static_cast<int>(impl_->meshes.size()); }

void FruitBody::apply(const dem::Model& model, dem::State& s, double dt) {
  Impl& m = *impl_;
  if (!m.started) {
    m.started = true;
    m.t_b = s.time - dt;  // the spec's pose is the pose before this step
  }
  m.time = s.time;

  // Forces at s.time on the attached particles, from the extrapolated fruit pose.
  const geometry::RigidTransform pose = m.pose_at(s.time);
  const double k = m.spec.attach_stiffness;
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
  for (std::size_t j = 0; j < m.particles.size(); ++j) {
    const int i = m.particles[j];
    const Eigen::Vector3d arm = pose.rotation * m.anchor_local[j];  // anchor - centre
    const Eigen::Vector3d anchor = pose.translation + arm;
    const Eigen::Vector3d anchor_velocity = m.v_b + m.w_b.cross(arm);
    const double c = 2.0 * m.spec.attach_damping_ratio * std::sqrt(k * model.mass[i]);
    const Eigen::Vector3d f =
        -k * (to_eigen(s.position[i]) - anchor) - c * (to_eigen(s.velocity[i]) - anchor_velocity);
    s.force[i] += to_vec3(f);
    force -= f;
    torque += arm.cross(-f);
  }

  // Trapezoidal impulse of this DEM step: what velocity Verlet's two half kicks give the particles.
  if (dt > 0.0) {
    m.impulse += 0.5 * dt * (m.force_now + force);
    m.angular_impulse += 0.5 * dt * (m.torque_now + torque);
    m.elapsed += dt;
  }
  m.force_now = force;
  m.torque_now = torque;

  if (m.elapsed > 0.0 && m.elapsed >= m.spec.substep * (1.0 - kSubstepRoundoff)) m.step_bullet();
}

Eigen::Vector3d FruitBody::position() const { return impl_->pose_at(impl_->time).translation; }
Eigen::Vector3d FruitBody::velocity() const { return impl_->v_b; }
Eigen::Vector3d FruitBody::angular_velocity() const { return impl_->w_b; }
geometry::RigidTransform FruitBody::world_from_fruit() const { return impl_->pose_at(impl_->time); }
Eigen::Vector3d FruitBody::anchor_position(int k) const {
  return world_from_fruit().apply_point(impl_->anchor_local.at(static_cast<std::size_t>(k)));
}
Eigen::Vector3d FruitBody::stalk_force() const { return impl_->force_now; }
Eigen::Vector3d FruitBody::stalk_torque() const { return impl_->torque_now; }

Eigen::Vector3d FruitBody::contact_force(int body) const {
  const Impl& m = *impl_;
  const auto& km = m.meshes.at(static_cast<std::size_t>(body));
  if (m.last_step_length <= 0.0) return Eigen::Vector3d::Zero();
  return km->impulse_on_body / m.last_step_length;
}
Eigen::Vector3d FruitBody::kinematic_body_force_on(int body) const { return -contact_force(body); }
int FruitBody::contact_points(int body) const { return impl_->meshes.at(static_cast<std::size_t>(body))->n_points; }

int FruitBody::n_attached() const { return static_cast<int>(impl_->particles.size()); }
const std::vector<int>& FruitBody::attached_particles() const { return impl_->particles; }
const FruitSpec& FruitBody::spec() const { return impl_->spec; }
double FruitBody::time() const { return impl_->time; }
double FruitBody::bullet_time() const { return impl_->t_b; }
std::int64_t FruitBody::bullet_steps() const { return impl_->steps; }

// ---- checkpoint and restart ----

namespace {

// Bump when the layout below changes: a checkpoint of another layout is refused, not misread.
constexpr std::uint32_t kFruitRecordVersion = 1;

void put(dem::ByteWriter& w, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) w.value(v[i]);
}
void put(dem::ByteWriter& w, const Eigen::Matrix3d& m) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) w.value(m(i, j));
}
void put(dem::ByteWriter& w, const geometry::RigidTransform& x) {
  put(w, x.rotation);
  put(w, x.translation);
}
void put(dem::ByteWriter& w, const btVector3& v) {
  for (int i = 0; i < 3; ++i) w.value<double>(v[i]);
}
void put(dem::ByteWriter& w, const btTransform& t) {
  for (int i = 0; i < 3; ++i) put(w, t.getBasis()[i]);
  put(w, t.getOrigin());
}

Eigen::Vector3d get_vector(dem::ByteReader& r, const char* what) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = r.value<double>(what);
  return v;
}
Eigen::Matrix3d get_matrix(dem::ByteReader& r, const char* what) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r.value<double>(what);
  return m;
}
geometry::RigidTransform get_rigid(dem::ByteReader& r, const char* what) {
  geometry::RigidTransform x;
  x.rotation = get_matrix(r, what);
  x.translation = get_vector(r, what);
  return x;
}
btVector3 get_bt_vector(dem::ByteReader& r, const char* what) {
  const double x = r.value<double>(what), y = r.value<double>(what), z = r.value<double>(what);
  return btVector3(x, y, z);
}
btTransform get_bt_transform(dem::ByteReader& r, const char* what) {
  btMatrix3x3 b;
  for (int i = 0; i < 3; ++i) b[i] = get_bt_vector(r, what);
  const btVector3 o = get_bt_vector(r, what);
  return btTransform(b, o);
}

// Every field of a contact point but m_userPersistentData (always null here: no contact callbacks).
void put(dem::ByteWriter& w, const btManifoldPoint& p) {
  put(w, p.m_localPointA);
  put(w, p.m_localPointB);
  put(w, p.m_positionWorldOnB);
  put(w, p.m_positionWorldOnA);
  put(w, p.m_normalWorldOnB);
  for (const double v : {p.m_distance1, p.m_combinedFriction, p.m_combinedRollingFriction,
                         p.m_combinedSpinningFriction, p.m_combinedRestitution})
    w.value(v);
  for (const int v : {p.m_partId0, p.m_partId1, p.m_index0, p.m_index1, p.m_contactPointFlags})
    w.value<std::int32_t>(v);
  for (const double v : {p.m_appliedImpulse, p.m_prevRHS, p.m_appliedImpulseLateral1, p.m_appliedImpulseLateral2,
                         p.m_contactMotion1, p.m_contactMotion2, p.m_contactCFM, p.m_contactERP, p.m_frictionCFM})
    w.value(v);
  w.value<std::int32_t>(p.m_lifeTime);
  put(w, p.m_lateralFrictionDir1);
  put(w, p.m_lateralFrictionDir2);
}

void get_point(dem::ByteReader& r, btManifoldPoint& p) {
  const char* what = "a Bullet contact point";
  p = btManifoldPoint();
  p.m_localPointA = get_bt_vector(r, what);
  p.m_localPointB = get_bt_vector(r, what);
  p.m_positionWorldOnB = get_bt_vector(r, what);
  p.m_positionWorldOnA = get_bt_vector(r, what);
  p.m_normalWorldOnB = get_bt_vector(r, what);
  for (btScalar* v : {&p.m_distance1, &p.m_combinedFriction, &p.m_combinedRollingFriction,
                      &p.m_combinedSpinningFriction, &p.m_combinedRestitution})
    *v = r.value<double>(what);
  for (int* v : {&p.m_partId0, &p.m_partId1, &p.m_index0, &p.m_index1, &p.m_contactPointFlags})
    *v = r.value<std::int32_t>(what);
  for (btScalar* v : {&p.m_appliedImpulse, &p.m_prevRHS, &p.m_appliedImpulseLateral1, &p.m_appliedImpulseLateral2,
                      &p.m_contactMotion1, &p.m_contactMotion2, &p.m_contactCFM, &p.m_contactERP, &p.m_frictionCFM})
    *v = r.value<double>(what);
  p.m_lifeTime = r.value<std::int32_t>(what);
  p.m_lateralFrictionDir1 = get_bt_vector(r, what);
  p.m_lateralFrictionDir2 = get_bt_vector(r, what);
}

// A rigid body's state between steps (the fruit, or a kinematic mesh).
void put_body(dem::ByteWriter& w, const btRigidBody& b) {
  put(w, b.getWorldTransform());
  put(w, b.getInterpolationWorldTransform());
  put(w, b.getLinearVelocity());
  put(w, b.getAngularVelocity());
  put(w, b.getInterpolationLinearVelocity());
  put(w, b.getInterpolationAngularVelocity());
  put(w, b.getPushVelocity());
  put(w, b.getTurnVelocity());
  w.value<double>(b.getDeactivationTime());
  w.value<double>(b.getHitFraction());
}

void get_body(dem::ByteReader& r, btRigidBody& b) {
  const char* what = "a Bullet body";
  const btTransform world = get_bt_transform(r, what);
  const btTransform interpolation = get_bt_transform(r, what);
  const btVector3 v = get_bt_vector(r, what), w = get_bt_vector(r, what);
  const btVector3 iv = get_bt_vector(r, what), iw = get_bt_vector(r, what);
  const btVector3 push = get_bt_vector(r, what), turn = get_bt_vector(r, what);
  const double deactivation = r.value<double>(what), hit = r.value<double>(what);
  b.setLinearVelocity(v);
  b.setAngularVelocity(w);
  // As Bullet's integrator ends a step (proceedToTransform): the pose and, from it, the world inertia tensor.
  if (b.isKinematicObject()) b.setWorldTransform(world);
  else b.setCenterOfMassTransform(world);
  b.setInterpolationWorldTransform(interpolation);
  b.setInterpolationLinearVelocity(iv);
  b.setInterpolationAngularVelocity(iw);
  b.setPushVelocity(push);
  b.setTurnVelocity(turn);
  b.setDeactivationTime(deactivation);
  b.setHitFraction(hit);
}

}  // namespace

std::string FruitBody::checkpoint() const {
  const Impl& m = *impl_;
  dem::ByteWriter w;
  w.value(kFruitRecordVersion);
  w.value<std::uint64_t>(m.meshes.size());
  w.vector(m.particles);
  w.value<std::uint64_t>(m.anchor_local.size());
  for (const auto& a : m.anchor_local) put(w, a);
  put(w, m.x_b);
  put(w, m.v_b);
  put(w, m.w_b);
  put(w, m.r_b);
  w.value(m.t_b);
  w.value(m.time);
  w.value<std::uint8_t>(m.started ? 1 : 0);
  w.value(m.steps);
  w.value(m.elapsed);
  put(w, m.impulse);
  put(w, m.angular_impulse);
  put(w, m.force_now);
  put(w, m.torque_now);
  w.value(m.last_step_length);
  for (const auto& km : m.meshes) {
    put(w, km->now.world_from_mesh);
    put(w, km->now.velocity);
    put(w, km->now.angular_velocity);
    put(w, km->impulse_on_body);
    w.value<std::int32_t>(km->n_points);
  }
  // Bullet: the bodies (the fruit first, then the meshes: their order in the world), the pairs, the manifolds.
  put_body(w, *m.body);
  for (const auto& km : m.meshes) put_body(w, *km->body);
  btOverlappingPairCache* cache = m.broadphase->getOverlappingPairCache();
  const btBroadphasePairArray& pairs = cache->getOverlappingPairArray();
  w.value<std::uint64_t>(pairs.size());
  for (int k = 0; k < pairs.size(); ++k) {
    const btBroadphasePair& p = pairs[k];
    w.value<std::int32_t>(static_cast<const btCollisionObject*>(p.m_pProxy0->m_clientObject)->getWorldArrayIndex());
    w.value<std::int32_t>(static_cast<const btCollisionObject*>(p.m_pProxy1->m_clientObject)->getWorldArrayIndex());
    w.value<std::uint8_t>(p.m_algorithm ? 1 : 0);
  }
  const int n_manifolds = m.dispatcher->getNumManifolds();
  w.value<std::uint64_t>(n_manifolds);
  for (int k = 0; k < n_manifolds; ++k) {
    const btPersistentManifold* man = m.dispatcher->getManifoldByIndexInternal(k);
    w.value<std::int32_t>(man->getBody0()->getWorldArrayIndex());
    w.value<std::int32_t>(man->getBody1()->getWorldArrayIndex());
    w.value<std::int32_t>(man->m_companionIdA);
    w.value<std::int32_t>(man->m_companionIdB);
    w.value<double>(man->getContactBreakingThreshold());
    w.value<double>(man->getContactProcessingThreshold());
    w.value<std::int32_t>(man->getNumContacts());
    for (int p = 0; p < man->getNumContacts(); ++p) put(w, man->getContactPoint(p));
  }
  return w.bytes();
}

void FruitBody::restore(std::string_view bytes, const std::string& source) {
  Impl& m = *impl_;
  dem::ByteReader r(bytes, source + " (fruit)");
  if (m.started || !m.particles.empty() || m.broadphase->getOverlappingPairCache()->getNumOverlappingPairs() != 0 ||
      m.dispatcher->getNumManifolds() != 0)
    throw std::logic_error("FruitBody::restore: the fruit has already been attached or applied");
  const auto version = r.value<std::uint32_t>("the fruit record's version");
  if (version != kFruitRecordVersion)
    r.fail("a fruit record of layout " + std::to_string(version) + ", this build reads " +
           std::to_string(kFruitRecordVersion));
  const auto n_meshes = r.value<std::uint64_t>("the kinematic mesh count");
  if (n_meshes != m.meshes.size())
    r.fail("the checkpoint's fruit touches " + std::to_string(n_meshes) + " kinematic meshes, this one " +
           std::to_string(m.meshes.size()));
  m.particles = r.vector<int>("the attached particles");
  const auto n_anchors = r.value<std::uint64_t>("the anchor count");
  if (n_anchors != m.particles.size()) r.fail("damaged: the anchors and attached particles disagree");
  m.anchor_local.clear();
  for (std::uint64_t k = 0; k < n_anchors; ++k) m.anchor_local.push_back(get_vector(r, "an anchor"));
  m.x_b = get_vector(r, "the fruit's pose");
  m.v_b = get_vector(r, "the fruit's velocity");
  m.w_b = get_vector(r, "the fruit's angular velocity");
  m.r_b = get_matrix(r, "the fruit's orientation");
  m.t_b = r.value<double>("the Bullet time");
  m.time = r.value<double>("the fruit's time");
  m.started = r.value<std::uint8_t>("the fruit's start flag") != 0;
  m.steps = r.value<std::int64_t>("the Bullet step count");
  m.elapsed = r.value<double>("the interval accumulators");
  m.impulse = get_vector(r, "the interval accumulators");
  m.angular_impulse = get_vector(r, "the interval accumulators");
  m.force_now = get_vector(r, "the stalk force");
  m.torque_now = get_vector(r, "the stalk torque");
  m.last_step_length = r.value<double>("the last Bullet step");
  for (auto& km : m.meshes) {
    km->now.world_from_mesh = get_rigid(r, "a kinematic mesh's pose");
    km->now.velocity = get_vector(r, "a kinematic mesh's velocity");
    km->now.angular_velocity = get_vector(r, "a kinematic mesh's velocity");
    km->impulse_on_body = get_vector(r, "a kinematic mesh's contact impulse");
    km->n_points = r.value<std::int32_t>("a kinematic mesh's contact points");
  }
  get_body(r, *m.body);
  for (auto& km : m.meshes) get_body(r, *km->body);

  // The pairs, in their order, each with its collision algorithm made as the dispatcher makes it
  // (btCollisionDispatcher::defaultNearCallback); the algorithms make the manifolds, in the pairs' order.
  btCollisionObjectArray& objects = m.world->getCollisionObjectArray();
  auto object = [&](std::int32_t index) -> btCollisionObject* {
    if (index < 0 || index >= objects.size()) r.fail("damaged: a Bullet body index " + std::to_string(index));
    return objects[index];
  };
  btOverlappingPairCache* cache = m.broadphase->getOverlappingPairCache();
  const auto n_pairs = r.value<std::uint64_t>("the overlapping pair count");
  if (n_pairs > r.remaining()) r.fail("damaged: " + std::to_string(n_pairs) + " overlapping pairs");
  std::vector<bool> with_algorithm;
  for (std::uint64_t k = 0; k < n_pairs; ++k) {
    btCollisionObject* a = object(r.value<std::int32_t>("an overlapping pair"));
    btCollisionObject* b = object(r.value<std::int32_t>("an overlapping pair"));
    with_algorithm.push_back(r.value<std::uint8_t>("an overlapping pair") != 0);
    const btBroadphasePair* p = cache->addOverlappingPair(a->getBroadphaseHandle(), b->getBroadphaseHandle());
    btBroadphasePairArray& all = cache->getOverlappingPairArray();
    if (!p || all.size() != static_cast<int>(k + 1) || all[static_cast<int>(k)].m_pProxy0->m_clientObject != a ||
        all[static_cast<int>(k)].m_pProxy1->m_clientObject != b)
      r.fail("damaged: an overlapping pair that Bullet does not make in this order");
  }
  btBroadphasePairArray& all = cache->getOverlappingPairArray();
  for (int k = 0; k < all.size(); ++k) {
    if (!with_algorithm[static_cast<std::size_t>(k)]) continue;
    btBroadphasePair& p = all[k];
    const auto* a = static_cast<btCollisionObject*>(p.m_pProxy0->m_clientObject);
    const auto* b = static_cast<btCollisionObject*>(p.m_pProxy1->m_clientObject);
    const btCollisionObjectWrapper wa(nullptr, a->getCollisionShape(), a, a->getWorldTransform(), -1, -1);
    const btCollisionObjectWrapper wb(nullptr, b->getCollisionShape(), b, b->getWorldTransform(), -1, -1);
    p.m_algorithm = m.dispatcher->findAlgorithm(&wa, &wb, nullptr, BT_CONTACT_POINT_ALGORITHMS);
  }
  // The manifolds in the checkpoint's order (the creation order of the run that wrote it, with Bullet's
  // swap-with-last on release), matched by their bodies; then their points.
  const auto n_manifolds = r.value<std::uint64_t>("the manifold count");
  if (n_manifolds != static_cast<std::uint64_t>(m.dispatcher->getNumManifolds()))
    r.fail("damaged: " + std::to_string(n_manifolds) + " contact manifolds for " +
           std::to_string(m.dispatcher->getNumManifolds()) + " colliding pairs");
  btPersistentManifold** manifolds = m.dispatcher->getInternalManifoldPointer();
  for (int k = 0; k < static_cast<int>(n_manifolds); ++k) {
    const btCollisionObject* a = object(r.value<std::int32_t>("a manifold's body"));
    const btCollisionObject* b = object(r.value<std::int32_t>("a manifold's body"));
    int at = k;
    while (at < static_cast<int>(n_manifolds) && !(manifolds[at]->getBody0() == a && manifolds[at]->getBody1() == b))
      ++at;
    if (at == static_cast<int>(n_manifolds)) r.fail("damaged: a contact manifold of a pair that does not collide");
    std::swap(manifolds[k], manifolds[at]);
    manifolds[k]->m_index1a = k;
    manifolds[at]->m_index1a = at;
    btPersistentManifold* man = manifolds[k];
    man->m_companionIdA = r.value<std::int32_t>("a manifold");
    man->m_companionIdB = r.value<std::int32_t>("a manifold");
    man->setContactBreakingThreshold(r.value<double>("a manifold"));
    man->setContactProcessingThreshold(r.value<double>("a manifold"));
    const auto points = r.value<std::int32_t>("a manifold's point count");
    if (points < 0 || points > MANIFOLD_CACHE_SIZE)
      r.fail("damaged: a manifold of " + std::to_string(points) + " points");
    man->setNumContacts(points);
    for (int p = 0; p < points; ++p) get_point(r, man->getContactPoint(p));
  }
  if (r.remaining() != 0) r.fail("damaged: " + std::to_string(r.remaining()) + " bytes after the fruit's state");
}

}  // namespace stalklab::effectors
