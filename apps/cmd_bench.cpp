#include <algorithm>
#include <cstdint>
#include <cstdio>

#include "apps/commands.h"

namespace stalklab::app {

int run_bench_contact_command(const BenchContactOptions& opt) {
  const std::vector<bench::ContactBenchRow> rows = bench::run_contact_bench(opt.spec);
  std::printf("particle-mesh contact cost (bed of %d particles, median of %d x %d steps)\n",
              opt.spec.layers * opt.spec.per_side * opt.spec.per_side, opt.spec.repeats, opt.spec.steps);
  for (const auto& r : rows)
    std::printf("  plate triangles %6d (%.3f mm squares)  contacts %5d  step %8.3f ms  extra per contact %7.1f ns\n",
                r.triangles, r.triangle_size * 1e3, r.contacts, r.step_s * 1e3, r.extra_per_contact_s * 1e9);
  if (opt.protocols) {
    for (const auto& t : {bench::time_default_shear(), bench::time_default_bend()})
      std::printf("  %-36s %7d particles  %8lld steps  wall %.1f s\n", t.protocol.c_str(), t.particles, t.steps,
                  t.wall_s);
  }
  return 0;
}

int run_bench_engine_command(const BenchEngineOptions& opt) {
  bench::EngineBenchSpec base = opt.spec;
  if (opt.particles > 0) base.length = 40e-3 * opt.particles / 7119.0;
  auto run = [&](double length_scale) {
    bench::EngineBenchSpec s = base;
    s.length = base.length * length_scale;
    s.steps = std::max<std::int64_t>(200, static_cast<std::int64_t>(base.steps / length_scale));
    const bench::EngineBenchResult r = bench::run_engine_bench(s);
    if (opt.json) {
      std::printf("%s\n", r.to_json().c_str());
    } else {
      std::printf("particles %7d  bonds %7d  steps %6lld  threads %d  %.3e particle-steps/s  %6.0f B/particle  "
                  "wall %.2f s  hash %016llx  %s\n",
                  r.particles, r.bonds, static_cast<long long>(r.steps), r.threads, r.particle_steps_per_s,
                  r.bytes_per_particle, r.wall_s, static_cast<unsigned long long>(r.state_hash), r.kernel.c_str());
    }
    std::fflush(stdout);
  };
  run(1.0);
  if (opt.scaling) {
    run(4.0);
    run(14.0);
  }
  return 0;
}

}  // namespace stalklab::app
