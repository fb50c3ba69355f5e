// The peer benchmark case of ../shared/peers/README.md run on StalkLab's engine: FCC stalk (r 0.2 mm, D 3.68 mm,
// L 40 mm: 7119 particles, 37040 bonds), three-point rig (2 mm cylinders, supports at 5 and 35 mm, probe at 20 mm
// moving down at 0.05 m/s), gravity off, dt 1e-7 s. Also scaled stalks to show how the cost grows with size.
#pragma once

#include <cstdint>
#include <string>

namespace stalklab::bench {

struct EngineBenchSpec {
  double length = 40e-3;          // [m] stalk length (40 mm: the peer case)
  double diameter = 3.68e-3;      // [m]
  double particle_radius = 0.2e-3;// [m]
  std::int64_t steps = 2000;      // timed steps (after warm-up)
  std::int64_t warmup = 100;
  double dt = 1e-7;               // [s]
  int threads = 0;                // 0 = OpenMP default
  bool vector_kernels = true;     // false: the scalar bond law for every bond (the reference path)
};

struct EngineBenchResult {
  int particles = 0;
  int bonds = 0;
  std::int64_t steps = 0;
  int threads = 0;
  double wall_s = 0.0;
  double particle_steps_per_s = 0.0;
  double bytes_per_particle = 0.0;  // model + state + engine buffers / particles
  std::uint64_t state_hash = 0;
  int neighbor_pairs = 0;
  std::string kernel;             // "AVX-512 x8", "AVX2 x4" or "scalar": the bond loop's path
  std::string to_json() const;
};

EngineBenchResult run_engine_bench(const EngineBenchSpec& spec);

}  // namespace stalklab::bench
