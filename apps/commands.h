// The subcommands of `stalklab`. main.cpp parses argv (CLI11 lives there only) into these option structs.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "bench/contact_bench.h"
#include "apps/frames.h"
#include "apps/run_engine.h"
#include "bench/engine_bench.h"
#include "lab/bend_test.h"
#include "lab/crosscheck.h"
#include "lab/design_file.h"
#include "lab/shear_test.h"
#include "lab/tensile_test.h"

namespace stalklab::app {

// Checkpoint and restart of a protocol run (lab/checkpoint.h): OUT/options.json holds the options the run was
// started with, OUT/checkpoint/checkpoint.bin its latest checkpoint (removed once the run's outputs are written).
struct CheckpointOptions {
  double every_s = 0.0;                   // > 0: a checkpoint this often [s of wall time]
  std::string resume;                     // a run folder to continue from its checkpoint (OUT is that folder)
  std::vector<std::string> args;          // the run's options as given (`--name=value`), for OUT/options.json
  // Not an option: SIGTERM and SIGINT stop the run with a last checkpoint (apps/stop_signals.h). The command line
  // sets it; programs that embed the commands and handle signals themselves (the Python module) leave it off.
  bool save_on_signal = false;
};

// A hook of programs that embed the commands (the Python module, python/): called from a run's per-step observer
// (bend, shear, pick) or while a pool of runs waits (compare, sweep); it may throw to stop the run, and the
// exception leaves the command. It only reads the clock and looks for a request to stop: results are bit-identical
// with and without it. Empty (the command line): never called.
using RunPoll = std::function<void()>;

// Whether a checkpoint covers all a run command does: not with its reruns (--check-rate, --check-mass-scaling) or
// frames, which a resume does not restore (the command line refuses --checkpoint-every-s and --resume with them).
template <class Options>
bool checkpoints_cover(const Options& o) {
  if constexpr (requires { o.check_rate; }) {
    if (o.check_rate || o.check_mass_scaling) return false;
  }
  return !o.frames.enabled();
}

struct BendOptions {
  lab::BendSpec spec;
  std::string out = "out/bend";
  std::string stalk_source = "built-in";  // where the stalk parameters came from (printed and in summary.json)
  bool check_rate = false;
  bool check_mass_scaling = false;        // rerun with half the fine zone's mass scaling
  int threads = 0;
  FrameOptions frames;
  CheckpointOptions checkpoint;
  RunPoll poll;                           // not an option (see RunPoll)
};
int run_bend_command(const BendOptions& opt);

struct ShearOptions {
  lab::ShearSpec spec;
  std::string out = "out/shear";
  std::string stalk_source = "built-in";
  bool check_rate = false;
  bool check_mass_scaling = false;
  int threads = 0;
  FrameOptions frames;
  CheckpointOptions checkpoint;
  RunPoll poll;
};
int run_shear_command(const ShearOptions& opt);

// `stalklab tensile`: uniaxial tension of a 20 mm segment at small strain (lab/tensile_test.h): E and nu.
struct TensileOptions {
  lab::TensileSpec spec;
  std::string out = "out/tensile";
  std::string stalk_source = "built-in";
  int threads = 0;
  RunPoll poll;
};
int run_tensile_command(const TensileOptions& opt);

// `stalklab pick [DESIGN.toml]`: one design in the picking pose (lab/picking.h).
struct PickOptions {
  std::string design;                     // a design file; empty: the bundled straight push blade
  std::string out = "out/pick";
  int threads = 0;
  bool quick = false;                     // a coarse stalk preview (kQuickParticleRadius)
  lab::DesignOverrides overrides;
  FrameOptions frames;
  RunPoll poll;
  CheckpointOptions checkpoint;
};
inline constexpr double kQuickParticleRadius = 0.35e-3;  // [m] `--quick` stalks
int run_pick_command(const PickOptions& opt);

// `stalklab compare [DESIGN.toml ...]`: designs side by side (apps/compare.h), the main job.
struct CompareOptions {
  std::vector<std::string> designs;       // empty: the bundled designs (examples/designs/)
  std::string out = "out/compare";
  EngineOptions run;                      // engine, -j, --dry-run, checkpoints, Slurm's options (apps/run_engine.h)
  bool quick = false;
  int frames = 4;                         // frames per design (0: none)
  int packings = 1;                       // packings per design (seeds: the design stalk's, then +1, +2, ...)
};
int run_compare_command(const CompareOptions& opt);

struct CrosscheckOptions {
  lab::CrosscheckSettings settings;
  std::string out = "docs/validation";
  std::vector<bool> feedback = {true, false};
  bool bending = true, shear = true;
  int jobs = 2;           // runs at a time (one thread each)
};
int run_crosscheck_command(const CrosscheckOptions& opt);

struct BenchEngineOptions {
  bench::EngineBenchSpec spec;
  int particles = 0;      // > 0: lengthen the stalk to about this many particles
  bool json = false;
  bool scaling = false;   // also 4x and 14x the particle count
};
int run_bench_engine_command(const BenchEngineOptions& opt);

struct BenchContactOptions {
  bench::ContactBenchSpec spec;
  bool protocols = false;  // also time the default shear and bending tests (minutes)
};
int run_bench_contact_command(const BenchContactOptions& opt);

}  // namespace stalklab::app
