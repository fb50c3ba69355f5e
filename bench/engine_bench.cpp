#include "bench/engine_bench.h"

#include <omp.h>

#include <chrono>
#include <cstdio>

#include "dem/simd.h"
#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "lab/three_point_rig.h"

namespace stalklab::bench {
namespace {
template <class T>
double bytes(const std::vector<T>& v) { return static_cast<double>(v.capacity() * sizeof(T)); }
}  // namespace

std::string EngineBenchResult::to_json() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"particles\": %d, \"bonds\": %d, \"steps\": %lld, \"threads\": %d, \"wall_s\": %.4f, "
                "\"particle_steps_per_s\": %.4e, \"bytes_per_particle\": %.1f, \"neighbor_pairs\": %d, "
                "\"state_hash\": \"%016llx\", \"kernel\": \"%s\"}",
                particles, bonds, static_cast<long long>(steps), threads, wall_s, particle_steps_per_s,
                bytes_per_particle, neighbor_pairs, static_cast<unsigned long long>(state_hash), kernel.c_str());
  return buf;
}

EngineBenchResult run_engine_bench(const EngineBenchSpec& spec) {
  if (spec.threads > 0) omp_set_num_threads(spec.threads);
  dem::StalkSpec s;
  s.length = spec.length;
  s.diameter = spec.diameter;
  s.particle_radius = spec.particle_radius;
  const dem::StalkModel stalk = dem::build_stalk(s);
  dem::SimulationSettings set;
  set.dt = spec.dt;
  set.time_step.max_relative_speed = 0.05;
  set.vector_kernels = spec.vector_kernels;
  dem::Simulation sim(stalk.model, set);
  lab::ThreePointRigSpec rig;
  rig.material = stalk.tool_material;
  lab::LoadProfile constant;
  constant.speed = set.time_step.max_relative_speed;
  constant.ramp = 0.0;
  // The peers' rig: analytic cylinders, the probe at constant speed.
  const lab::ThreePointRig placed = lab::make_three_point_rig(sim, rig, constant, lab::RigGeometry::kWalls);
  sim.wall(placed.probe).velocity = {0.0, 0.0, -constant.speed};
  sim.initialize();
  sim.run(spec.warmup);
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(spec.steps);
  const auto t1 = std::chrono::steady_clock::now();

  EngineBenchResult r;
  r.particles = stalk.model->n_particles();
  r.bonds = stalk.model->n_bonds();
  r.steps = spec.steps;
  r.threads = omp_get_max_threads();
  r.wall_s = std::chrono::duration<double>(t1 - t0).count();
  r.particle_steps_per_s = static_cast<double>(r.particles) * static_cast<double>(r.steps) / r.wall_s;
  r.state_hash = sim.state_hash();
  r.kernel = dem::simd::kHasVectorKernel && spec.vector_kernels
                 ? std::string(dem::simd::kIsaName) + " x" + std::to_string(dem::simd::kLanes)
                 : std::string("scalar");
  r.neighbor_pairs = sim.neighbors().n_pairs();
  const dem::Model& m = *stalk.model;
  const dem::State& st = sim.state();
  double b = bytes(m.radius) + bytes(m.mass) + bytes(m.inv_mass) + bytes(m.inertia) + bytes(m.inv_inertia) +
             bytes(m.material) + bytes(m.group) + bytes(m.initial_position) + bytes(m.bond_i) + bytes(m.bond_j) +
             bytes(m.bond_type) + bytes(m.bond_rest_length) + bytes(m.bond_initial_normal) + bytes(m.bond_r_eff) + bytes(m.bond_m_eff) + bytes(m.bond_types) +
             bytes(m.bond_offsets) + bytes(m.bond_incidence);
  b += bytes(st.position) + bytes(st.orientation) + bytes(st.velocity) + bytes(st.angular_velocity) + bytes(st.force) +
       bytes(st.torque) + bytes(st.external_force) + bytes(st.fixed) + bytes(st.bond_fn) + bytes(st.bond_ft) +
       bytes(st.bond_mn) + bytes(st.bond_mt) + bytes(st.bond_normal) + bytes(st.bond_broken);
  b += sim.engine_bytes();
  r.bytes_per_particle = b / r.particles;
  return r;
}

}  // namespace stalklab::bench
