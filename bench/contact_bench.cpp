#include "bench/contact_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "dem/simulation.h"
#include "geometry/mesh_generators.h"
#include "lab/bend_test.h"
#include "lab/shear_test.h"

namespace stalklab::bench {
namespace {

std::shared_ptr<const dem::Model> bed(const ContactBenchSpec& s) {
  dem::ModelBuilder b;
  const auto grain = b.add_material({"stalk", 867.5, 3.25e8, 0.26});
  const auto steel = b.add_material({"steel", 7850.0, 2.06e11, 0.30});
  b.set_interaction(grain, grain, {0.5, 0.5, 0.0});
  b.set_interaction(grain, steel, {0.365, 0.268, 0.0});
  const double d = 2.0 * s.radius;
  for (int l = 0; l < s.layers; ++l)
    for (int i = 0; i < s.per_side; ++i)
      for (int j = 0; j < s.per_side; ++j)
        b.add_particle({(i - 0.5 * s.per_side) * d, (j - 0.5 * s.per_side) * d, s.radius * 0.999 + l * d},
                       s.radius, grain);
  return b.build();
}

ContactBenchRow time_plate(const ContactBenchSpec& s, const std::shared_ptr<const dem::Model>& model, int triangles,
                           double size_factor) {
  std::vector<double> times;
  ContactBenchRow row;
  for (int rep = 0; rep < s.repeats; ++rep) {
    dem::SimulationSettings set;
    set.gravity = {0.0, 0.0, -9.81};
    dem::Simulation sim(model, set);
    int body = -1;
    if (triangles > 0) {
      const double size = size_factor * s.per_side * 2.0 * s.radius;
      const int n = std::max(1, static_cast<int>(std::lround(std::sqrt(triangles / 2.0))));
      row.triangle_size = size / n;
      dem::MeshBody plate;
      plate.name = "plate";
      plate.bvh = std::make_shared<const geometry::TriangleBvh>(
          std::make_shared<const geometry::TriangleMesh>(geometry::make_flat_grid(size, size, n, n)));
      plate.material = 1;
      body = sim.add_mesh_body(plate);
      row.triangles = plate.bvh->mesh().num_triangles();
    }
    // Held in place (prescribed zero velocity): every bottom particle overlaps the plate by 0.1 % of its radius at
    // every step, so each step evaluates the same contacts.
    std::fill(sim.state().fixed.begin(), sim.state().fixed.end(), std::uint8_t{1});
    sim.initialize();
    sim.run(20);
    const auto t0 = std::chrono::steady_clock::now();
    sim.run(s.steps);
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / s.steps);
    if (body >= 0) row.contacts = sim.mesh_contact_count(body);
  }
  std::sort(times.begin(), times.end());
  row.step_s = times[times.size() / 2];
  return row;
}

}  // namespace

std::vector<ContactBenchRow> run_contact_bench(const ContactBenchSpec& spec) {
  const auto model = bed(spec);
  std::vector<ContactBenchRow> rows{time_plate(spec, model, 0, 1.0)};
  for (const auto& plate : spec.plates) {
    ContactBenchRow r = time_plate(spec, model, plate.triangles, plate.size_factor);
    r.extra_per_contact_s = r.contacts > 0 ? (r.step_s - rows[0].step_s) / r.contacts : 0.0;
    rows.push_back(r);
  }
  return rows;
}

ProtocolTiming time_default_shear() {
  const lab::ShearSpec spec;
  const lab::ShearResult r = lab::run_shear(spec);
  return {"shear (default stalk, 6 mm stroke)", r.wall_s, static_cast<long long>(r.steps), r.particles};
}

ProtocolTiming time_default_bend() {
  const lab::BendSpec spec;
  const lab::BendResult r = lab::run_bend(spec);
  char name[120];  // the protocol as users run it: it ends once the stalk has failed
  std::snprintf(name, sizeof name, "bend (default stalk, %.2f m/s, %.2f of %.0f mm)", spec.probe_speed,
                r.travel_end * 1e3, spec.stroke * 1e3);
  return {name, r.wall_s, static_cast<long long>(r.steps), r.particles};
}

}  // namespace stalklab::bench
