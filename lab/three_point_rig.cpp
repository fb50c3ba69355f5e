#include "lab/three_point_rig.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "geometry/mesh_generators.h"

namespace stalklab::lab {
namespace {

// z of a cylinder axis (along y, at x = xc, radius rw) that just touches the particles: below or above them.
double touching_axis_z(const dem::Simulation& sim, const dem::State& start, double xc, double rw, bool below) {
  const auto& x = start.position;
  const auto& r = sim.model().radius;
  double best = below ? std::numeric_limits<double>::max() : -std::numeric_limits<double>::max();
  bool any = false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double dx = x[i].x - xc, reach = rw + r[i];
    if (std::abs(dx) >= reach) continue;
    const double h = std::sqrt(reach * reach - dx * dx);
    best = below ? std::min(best, x[i].z - h) : std::max(best, x[i].z + h);
    any = true;
  }
  if (!any) throw std::invalid_argument("three-point rig: no stalk particle under a support or the probe (span too long?)");
  return best;
}

}  // namespace

const char* to_string(RigGeometry g) { return g == RigGeometry::kMesh ? "mesh" : "walls"; }

ThreePointRig make_three_point_rig(dem::Simulation& sim, const ThreePointRigSpec& spec, const LoadProfile& profile,
                                   RigGeometry geometry) {
  return make_three_point_rig(sim, spec, profile, geometry, sim.state());
}

ThreePointRig make_three_point_rig(dem::Simulation& sim, const ThreePointRigSpec& spec, const LoadProfile& profile,
                                   RigGeometry geometry, const dem::State& start) {
  if (!(spec.span > 0.0) || !(spec.support_radius > 0.0) || !(spec.probe_radius > 0.0) || !(spec.width > 0.0))
    throw std::invalid_argument("three-point rig: span, radii and width must be > 0 m");
  const auto& x = start.position;
  double lo = std::numeric_limits<double>::max(), hi = -lo;
  for (const auto& p : x) { lo = std::min(lo, p.x); hi = std::max(hi, p.x); }
  ThreePointRig rig;
  rig.geometry = geometry;
  rig.x_mid = 0.5 * (lo + hi);
  if (spec.span >= hi - lo) throw std::invalid_argument("three-point rig: span must be shorter than the stalk");
  const double xa = rig.x_mid - 0.5 * spec.span, xb = rig.x_mid + 0.5 * spec.span;
  const double za = touching_axis_z(sim, start, xa, spec.support_radius, true);
  const double zb = touching_axis_z(sim, start, xb, spec.support_radius, true);
  const double zp = touching_axis_z(sim, start, rig.x_mid, spec.probe_radius, false);

  if (geometry == RigGeometry::kWalls) {
    auto cylinder = [&](const char* name, double xc, double z, double radius) {
      dem::Wall w;
      w.name = name;
      w.shape = dem::WallShape::kCylinder;
      w.point = {xc, 0.0, z};
      w.axis = {0.0, 1.0, 0.0};
      w.radius = radius;
      w.half_length = 0.5 * spec.width;
      w.material = spec.material;
      return sim.add_wall(w);
    };
    rig.support_a = cylinder("support_a", xa, za, spec.support_radius);
    rig.support_b = cylinder("support_b", xb, zb, spec.support_radius);
    rig.probe = cylinder("probe", rig.x_mid, zp, spec.probe_radius);
    const int probe = rig.probe;
    dem::Simulation* s = &sim;
    rig.driver.before_step = [s, probe, profile](double t_mid) {
      s->wall(probe).velocity = {0.0, 0.0, -profile.speed_at(t_mid)};
    };
    rig.driver.force = [s, probe] { return s->wall_force(probe).z; };
    rig.driver.work = [s, probe] { return s->wall_work(probe); };
    return rig;
  }

  // Meshes: cylinders with a polygon vertex on top (the contact line of the analytic cylinder) and a probe whose
  // fully rounded nose has the probe radius; each placed where the analytic one would be.
  auto support = [&](const char* name, double xc, double z) {
    geometry::CylinderParams c;
    c.axis = Eigen::Vector3d::UnitY();
    c.radius = spec.support_radius;
    c.length = spec.width;
    c.segments = kRigMeshSegments;
    dem::MeshBody body;
    body.name = name;
    body.bvh = std::make_shared<const geometry::TriangleBvh>(
        std::make_shared<const geometry::TriangleMesh>(geometry::make_cylinder(c)));
    body.material = spec.material;
    body.world_from_mesh = geometry::RigidTransform::from_translation({xc, 0.0, z});
    return sim.add_mesh_body(body);
  };
  rig.support_a = support("support_a", xa, za);
  rig.support_b = support("support_b", xb, zb);
  geometry::BendingIndenterParams ip;
  ip.nose_radius = spec.probe_radius;
  ip.thickness = 2.0 * spec.probe_radius;
  ip.width = spec.width;
  ip.height = 4.0 * spec.probe_radius;
  ip.nose_segments = kRigMeshSegments / 2;  // the half circle of the nose
  dem::MeshBody probe;
  probe.name = "probe";
  probe.bvh = std::make_shared<const geometry::TriangleBvh>(
      std::make_shared<const geometry::TriangleMesh>(geometry::make_bending_indenter(ip)));
  probe.material = spec.material;
  probe.motion = descending_motion(geometry::RigidTransform::from_translation({rig.x_mid, 0.0, zp - spec.probe_radius}),
                                   profile, start.time);
  probe.max_speed = profile.speed;
  rig.probe = sim.add_mesh_body(probe);
  const int k = rig.probe;
  dem::Simulation* s = &sim;
  rig.driver.force = [s, k] { return s->mesh_force(k).z; };
  rig.driver.work = [s, k] { return s->mesh_work(k); };
  return rig;
}

}  // namespace stalklab::lab
