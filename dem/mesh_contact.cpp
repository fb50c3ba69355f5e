// Particle–mesh-body contact of dem::Simulation (see dem/mesh_body.h for the model).
//
// List build: particles whose sphere, grown by the skin, meets the body's world bounding box are queried against
// the BVH in mesh coordinates; each keeps the candidate triangles within its radius plus the skin (CSR). The lists stay valid while the particle
// displacement plus a bound on the travel of any body point (|v| + |w| reach per step) stays below the skin.
// Per step: each candidate particle gets its exact, de-duplicated contacts from its own candidate triangles
// (geometry::collect_contacts_from_candidates), one Hertz–Mindlin contact per surface, with the body's velocity at
// the contact point. Candidates are independent, so the loop runs in parallel and each writes its own slots; the
// reaction is summed in candidate order afterwards, so results do not depend on the thread count.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dem/hertz_mindlin.h"
#include "dem/simulation.h"
#include "geometry/sphere_triangle.h"

namespace stalklab::dem {
namespace {

inline Eigen::Vector3d to_eigen(const Vec3& v) { return {v.x, v.y, v.z}; }
inline Vec3 to_vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Contacts with normals closer than this (cosine) are the same contact from one step to the next.
constexpr double kSameContactCosine = 0.7;

struct ThreadScratch {
  geometry::ContactScratch contact;
  std::vector<int> candidates;
  std::vector<geometry::MeshContact> hits;
};

MeshMotion motion_at(const MeshBody& b, double t) {
  if (b.motion) return b.motion(t);
  MeshMotion m;
  m.world_from_mesh = b.world_from_mesh;
  return m;
}

}  // namespace

void MeshBody::validate(int n_materials) const {
  if (!bvh) throw std::invalid_argument("mesh body '" + name + "': no mesh (bvh is empty)");
  if (material < 0 || material >= n_materials)
    throw std::invalid_argument("mesh body '" + name + "': material " + std::to_string(material) +
                                " is not one of the model's " + std::to_string(n_materials) + " materials");
  if (!(max_speed >= 0.0) || !std::isfinite(max_speed))
    throw std::invalid_argument("mesh body '" + name + "': max_speed must be finite and >= 0 m/s");
  if (!motion && !world_from_mesh.is_rigid(1e-9))
    throw std::invalid_argument("mesh body '" + name + "': world_from_mesh is not a rigid transform");
}

int Simulation::add_mesh_body(MeshBody body) {
  if (initialized_) throw std::logic_error("mesh bodies must be added before the first step");
  body.validate(model_->n_materials());
  MeshRuntime mr;
  mr.def = std::move(body);
  mr.motion = motion_at(mr.def, state_.time);
  if (!mr.motion.world_from_mesh.is_rigid(1e-9))
    throw std::invalid_argument("mesh body '" + mr.def.name + "': its motion gives a pose that is not rigid");
  for (const auto& v : mr.def.bvh->mesh().vertices()) mr.reach = std::max(mr.reach, v.norm());
  if (mr.def.max_speed == 0.0)
    mr.def.max_speed = mr.motion.velocity.norm() + mr.motion.angular_velocity.norm() * mr.reach;
  // A State from a checkpoint carries the body's contact history (sized at construction); a new body has none.
  if (state_.mesh_history.size() == meshes_.size())
    state_.mesh_history.emplace_back(static_cast<std::size_t>(model_->n_particles()) * kMaxMeshContactsPerParticle,
                                     MeshContactHistory{});
  meshes_.push_back(std::move(mr));
  return n_mesh_bodies() - 1;
}

Vec3 Simulation::mesh_torque(int k, const Vec3& about) const {
  const MeshRuntime& mr = meshes_[k];
  Vec3 t;
  for (std::size_t q = 0; q < mr.contrib.size(); ++q)
    if (mr.contrib_tri[q] >= 0) t += cross(mr.contrib_point[q] - about, -mr.contrib[q]);
  return t;
}

int Simulation::mesh_contact_count(int k) const {
  const MeshRuntime& mr = meshes_[k];
  return static_cast<int>(std::count_if(mr.contrib_tri.begin(), mr.contrib_tri.end(), [](int t) { return t >= 0; }));
}

void Simulation::mesh_triangle_forces(int k, std::vector<Vec3>& out) const {
  const MeshRuntime& mr = meshes_[k];
  out.assign(mr.def.bvh->mesh().num_triangles(), Vec3{});
  for (std::size_t q = 0; q < mr.contrib.size(); ++q)
    if (mr.contrib_tri[q] >= 0) out[mr.contrib_tri[q]] -= mr.contrib[q];
}

void Simulation::rebuild_mesh_lists(int k) {
  MeshRuntime& mr = meshes_[k];
  std::vector<MeshContactHistory>& history = state_.mesh_history[k];
  const Model& m = *model_;
  const int n = m.n_particles();
  const geometry::TriangleMesh& mesh = mr.def.bvh->mesh();
  const geometry::RigidTransform& wm = mr.motion.world_from_mesh;
  const geometry::RigidTransform mw = wm.inverse();
  // World bounding box of the mesh's box.
  const geometry::Aabb& local = mr.def.bvh->mesh().bounding_box();
  geometry::Aabb world;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner{(c & 1) ? local.max.x() : local.min.x(), (c & 2) ? local.max.y() : local.min.y(),
                                 (c & 4) ? local.max.z() : local.min.z()};
    world.expand(wm.apply_point(corner));
  }
  mr.candidates.clear();
  mr.tri_offsets.assign(1, 0);
  mr.tri_list.clear();
  std::vector<int> tris;
  for (int i = 0; i < n; ++i) {
    const double reach = m.radius[i] + skin_;
    const Vec3& x = state_.position[i];
    const bool near_box = x.x > world.min.x() - reach && x.x < world.max.x() + reach && x.y > world.min.y() - reach &&
                          x.y < world.max.y() + reach && x.z > world.min.z() - reach && x.z < world.max.z() + reach;
    if (near_box) {
      // The BVH's answer is conservative (box overlap); keep only the triangles truly within reach, so that each
      // step looks at a handful whatever the mesh resolution. Valid while the list is: the distance to a triangle
      // changes by no more than the relative displacement, which the staleness check keeps below the skin.
      const Eigen::Vector3d c = mw.apply_point(to_eigen(x));
      mr.def.bvh->query_sphere(c, reach, tris);
      const auto& verts = mesh.vertices();
      std::erase_if(tris, [&](int t) {
        const geometry::Triangle& tri = mesh.triangles()[t];
        return geometry::closest_point_on_triangle(c, verts[tri[0]], verts[tri[1]], verts[tri[2]]).offset.squaredNorm() >=
               reach * reach;
      });
    }
    if (!near_box || tris.empty()) {
      for (int s = 0; s < kMaxMeshContactsPerParticle; ++s) history[i * kMaxMeshContactsPerParticle + s] = {};
      continue;
    }
    mr.candidates.push_back(i);
    mr.tri_list.insert(mr.tri_list.end(), tris.begin(), tris.end());
    mr.tri_offsets.push_back(static_cast<int>(mr.tri_list.size()));
  }
  const std::size_t slots = mr.candidates.size() * kMaxMeshContactsPerParticle;
  mr.contrib.assign(slots, Vec3{});
  mr.contrib_point.assign(slots, Vec3{});
  mr.contrib_tri.assign(slots, -1);
  mr.displacement = 0.0;
}

// Mesh body k (part of the walls-and-meshes stage): positions, velocities, the body's motion, its contact history
// (State::mesh_history[k]) => the history, force and torque of its candidates (added), contributions, reaction,
// work.
void Simulation::mesh_forces(int k, double dt) {
  MeshRuntime& mr = meshes_[k];
  MeshContactHistory* history = state_.mesh_history[k].data();
  const Model& m = *model_;
  State& s = state_;
  const geometry::TriangleMesh& mesh = mr.def.bvh->mesh();
  const MeshMotion& mo = mr.motion;
  const geometry::RigidTransform mw = mo.world_from_mesh.inverse();
  const Eigen::Matrix3d& rot = mo.world_from_mesh.rotation;
  const int nc = static_cast<int>(mr.candidates.size());
  static thread_local ThreadScratch scratch;  // warm after the first steps: no allocation
#pragma omp parallel for schedule(static) if (nc >= kParallelMin / 4)
  for (int c = 0; c < nc; ++c) {
    ThreadScratch& ts = scratch;
    const int p = mr.candidates[c];
    ts.candidates.assign(mr.tri_list.begin() + mr.tri_offsets[c], mr.tri_list.begin() + mr.tri_offsets[c + 1]);
    const Eigen::Vector3d centre_mesh = mw.apply_point(to_eigen(s.position[p]));
    geometry::collect_contacts_from_candidates(mesh, ts.candidates, centre_mesh, m.radius[p], ts.contact, ts.hits);
    // Deepest contacts first, at most kMax of them (ties: triangle order, as collected).
    std::stable_sort(ts.hits.begin(), ts.hits.end(),
                     [](const geometry::MeshContact& a, const geometry::MeshContact& b) { return a.overlap > b.overlap; });
    const int nh = std::min<int>(static_cast<int>(ts.hits.size()), kMaxMeshContactsPerParticle);
    MeshContactHistory* slot = history + static_cast<std::size_t>(p) * kMaxMeshContactsPerParticle;
    // Match each contact to the slot whose normal it continues; the rest start with a fresh spring.
    MeshContactHistory next[kMaxMeshContactsPerParticle];
    bool taken[kMaxMeshContactsPerParticle] = {false, false, false, false};
    Vec3 f_total, t_total;
    const ContactCoefficients& cc = m.coefficients(m.material[p], mr.def.material);
    for (int h = 0; h < kMaxMeshContactsPerParticle; ++h) {
      const std::size_t q = static_cast<std::size_t>(c) * kMaxMeshContactsPerParticle + h;
      if (h >= nh) {
        mr.contrib[q] = Vec3{};
        mr.contrib_tri[q] = -1;
        next[h] = MeshContactHistory{};
        continue;
      }
      const geometry::MeshContact& hit = ts.hits[h];
      const Vec3 nrm = to_vec3(rot * hit.normal);  // unit, body -> particle centre
      int best = -1;
      double best_cos = kSameContactCosine;
      for (int q_old = 0; q_old < kMaxMeshContactsPerParticle; ++q_old) {
        if (taken[q_old] || norm2(slot[q_old].normal) == 0.0) continue;
        const double cs = dot(slot[q_old].normal, nrm);
        if (cs > best_cos) { best_cos = cs; best = q_old; }
      }
      Vec3 hist;
      if (best >= 0) { taken[best] = true; hist = slot[best].spring; }
      const double lp = m.radius[p] - 0.5 * hit.overlap;        // centre to contact point [m]
      const Vec3 point = s.position[p] - lp * nrm;
      const Vec3 v_tool = to_vec3(mo.point_velocity(to_eigen(point)));
      const Vec3 v_rel = (s.velocity[p] + cross(s.angular_velocity[p], (-lp) * nrm)) - v_tool;
      const ContactGeometry geo{nrm, hit.overlap, m.radius[p], m.mass[p]};
      const ContactForce cf = hertz_mindlin(cc, geo, v_rel, hist, dt);
      Vec3 t = (-lp) * cross(nrm, cf.force);
      if (cc.rolling_friction > 0.0 && dt > 0.0)
        t += edem_rolling_torque(cc.rolling_friction, cf.normal_force, lp, s.angular_velocity[p], m.inertia[p], 1.0 / dt);
      f_total += cf.force;
      t_total += t;
      mr.contrib[q] = cf.force;
      mr.contrib_point[q] = point;
      mr.contrib_tri[q] = hit.triangle;
      next[h] = MeshContactHistory{nrm, hist};
    }
    for (int q_old = 0; q_old < kMaxMeshContactsPerParticle; ++q_old) slot[q_old] = next[q_old];
    s.force[p] += f_total;
    s.torque[p] += t_total;
  }
  Vec3 on_particles;
  double power = 0.0;
  for (std::size_t q = 0; q < mr.contrib.size(); ++q) {
    if (mr.contrib_tri[q] < 0) continue;
    on_particles += mr.contrib[q];
    power += dot(mr.contrib[q], to_vec3(mo.point_velocity(to_eigen(mr.contrib_point[q]))));
  }
  mr.reaction = -on_particles;
  mr.work += power * dt;
}

void Simulation::advance_meshes(double dt) {
  for (auto& mr : meshes_) {
    if (!mr.def.motion) continue;
    const double old_speed = mr.motion.velocity.norm() + mr.motion.angular_velocity.norm() * mr.reach;
    mr.motion = mr.def.motion(state_.time);
    const double new_speed = mr.motion.velocity.norm() + mr.motion.angular_velocity.norm() * mr.reach;
    if (!mr.motion.world_from_mesh.is_rigid(1e-9))
      throw std::runtime_error("mesh body '" + mr.def.name + "': its motion gave a pose that is not rigid at t = " +
                               std::to_string(state_.time) + " s");
    mr.displacement += std::max(old_speed, new_speed) * dt;
  }
}

}  // namespace stalklab::dem
