// The command line of `stalklab`: for each subcommand X, what it parses (XCli), `add_X_options` (declares its
// options on a CLI11 subcommand) and `to_X_options` (turns what was parsed into the options of run_X_command,
// converting units once, at the boundary). main.cpp only builds the subcommands and dispatches. CLI11 is used in
// apps/main.cpp, apps/cli*.cpp and apps/cli_fields.h only.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "apps/calibrate.h"
#include "apps/cli_fields.h"
#include "apps/cmd_gap.h"
#include "apps/cmd_mesh.h"
#include "apps/commands.h"
#include "apps/sweep.h"
#include "bench/render_bench.h"
#include "dem/stalk_builder.h"
#include "lab/rsm_cli.h"
#include "render/render_run.h"

namespace stalklab::app {

// The stalk options of a protocol: the stalk starts from the parameter file (--stalk FILE, else the default
// stalk, lab/stalk_params.h) for the run's torque-feedback setting; options given on the command line override it.
struct StalkCli {
  std::string file;
  FieldOptions<dem::StalkSpec> fields;
  // The stalk for a run with this torque-feedback setting; `source` says where its parameters came from.
  // `cutting`: the protocol cuts the stalk (shear, pick); bend and tensile pass false, which leaves out a zone the
  // file marks `protocols = "cutting"` unless --fine-radius-mm is given.
  dem::StalkSpec resolve(bool torque_feedback, std::string& source, bool cutting = true) const;
};
void add_stalk_options(CLI::App* cmd, StalkCli& c);

// The frame options of bend, shear and pick (apps/frames.h).
void add_frame_options(CLI::App* cmd, FrameOptions& f);

struct BendCli {
  CLI::App* cmd = nullptr;               // the subcommand the options were declared on (what was given)
  BendOptions options;
  FieldOptions<lab::BendSpec> fields;    // span, stroke, speed, peak filter (typed in mm, mm/s)
  StalkCli stalk;
  std::string feedback = "on", rig = "mesh";
  bool full_stroke = false;
};
void add_bend_options(CLI::App* cmd, BendCli& c);
// With --resume RUN_DIR: the options of RUN_DIR/options.json (only --threads and --checkpoint-every-s may be
// given beside it), OUT set to RUN_DIR.
BendOptions to_bend_options(const BendCli& c);

struct ShearCli {
  CLI::App* cmd = nullptr;
  ShearOptions options;
  FieldOptions<lab::ShearSpec> fields;   // stroke, speed, blade, slot, peak filter (mm, mm/s, degrees)
  StalkCli stalk;
  std::string feedback = "on";
};
void add_shear_options(CLI::App* cmd, ShearCli& c);
ShearOptions to_shear_options(const ShearCli& c);  // --resume as for bend

struct TensileCli {
  CLI::App* cmd = nullptr;
  TensileOptions options;
  FieldOptions<lab::TensileSpec> fields;  // strain, speed, grip and gauge lengths (mm, mm/s)
  StalkCli stalk;                         // --length-mm defaults to the 20 mm segment here
  std::string feedback = "on";
};
void add_tensile_options(CLI::App* cmd, TensileCli& c);
TensileOptions to_tensile_options(const TensileCli& c);

// The options given on `cmd`'s command line as `--name=value` arguments (one per value; flags too), those named
// in `skip` left out: what OUT/options.json keeps of a run.
std::vector<std::string> given_arguments(const CLI::App* cmd, const std::vector<std::string>& skip = {});

struct PickCli {
  CLI::App* cmd = nullptr;
  PickOptions options;
  FieldOptions<lab::DesignOverrides> overrides;
};
void add_pick_options(CLI::App* cmd, PickCli& c);
PickOptions to_pick_options(const PickCli& c);  // --resume as for bend

// -j, --engine, --dry-run, --checkpoint-every-s and Slurm's options of sweep, compare and calibrate
// (apps/run_engine.h).
void add_engine_options(CLI::App* cmd, EngineOptions& e);
void add_compare_options(CLI::App* cmd, CompareOptions& o);

// The long option names (without "--") of each of `cmds`, by subcommand name: what a sweep file may set for the
// protocol it runs (main passes bend, shear and pick).
std::map<std::string, std::set<std::string>> option_names(const std::vector<const CLI::App*>& cmds);
// Of `cmds`, those that take --checkpoint-every-s and --resume: the run commands whose runs sweep, compare,
// calibrate and validate checkpoint and continue (EngineOptions::resumable); runs of the others restart when killed.
std::set<std::string> resumable_commands(const std::vector<const CLI::App*>& cmds);

struct SweepCli {
  std::string file;
  SweepOptions options;
};
void add_sweep_options(CLI::App* cmd, SweepCli& c);
// `stalklab jobs status DIR` and `stalklab jobs cancel DIR [--task N ...]` (apps/slurm.h).
void add_jobs_options(CLI::App* cmd, JobsOptions& o);
void add_jobs_cancel_options(CLI::App* cmd, JobsOptions& o);

// Commands whose options need no conversion fill their options struct directly.
void add_calibrate_options(CLI::App* cmd, CalibrateOptions& o);
void add_validate_options(CLI::App* cmd, ValidateOptions& o);
void add_gap_diagnose_options(CLI::App* cmd, GapDiagnoseOptions& o);
void add_gap_blindtest_options(CLI::App* cmd, GapBlindtestOptions& o);

struct RenderCli {
  render::RenderRunOptions options;
  std::string run_dir, out, camera = "side", color_by = "group";
};
void add_render_options(CLI::App* cmd, RenderCli& c);
render::RenderRunOptions to_render_options(const RenderCli& c);

struct CrosscheckCli {
  CrosscheckOptions options;
  FieldOptions<lab::CrosscheckSettings> fields;   // particle radius (mm)
  std::string feedback = "on,off", tests = "bending,shear";
};
void add_crosscheck_edem_options(CLI::App* cmd, CrosscheckCli& c);
CrosscheckOptions to_crosscheck_options(const CrosscheckCli& c);

void add_bench_engine_options(CLI::App* cmd, BenchEngineOptions& o);
void add_bench_render_options(CLI::App* cmd, bench::RenderBenchSpec& o);
void add_bench_contact_options(CLI::App* cmd, BenchContactOptions& o);

struct RsmCli {
  lab::RsmCliOptions options;
  std::string factors;                   // comma-separated
};
void add_rsm_options(CLI::App* cmd, RsmCli& c);
lab::RsmCliOptions to_rsm_options(const RsmCli& c);

struct MeshCli {
  MeshOptions options;
  FieldOptions<effectors::RigMeshParams> fields;  // sizes in mm, the wedge in degrees
};
void add_mesh_options(CLI::App* cmd, MeshCli& c);
MeshOptions to_mesh_options(const MeshCli& c);

void add_tool_check_options(CLI::App* cmd, ToolCheckOptions& o);

}  // namespace stalklab::app
