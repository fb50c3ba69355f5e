// `stalklab calibrate` and `stalklab validate` (apps/cmd_calibrate.cpp): lab/calibration.h run with separate
// `stalklab bend` / `stalklab shear` processes.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/run_engine.h"
#include "dem/stalk_builder.h"
#include "lab/bend_test.h"
#include "lab/calibration.h"
#include "lab/shear_test.h"
#include "lab/tensile_test.h"

namespace stalklab::app {

struct RunProtocolSettings {
  double probe_speed = lab::BendSpec{}.probe_speed;   // [m/s] bending
  double blade_speed = lab::ShearSpec{}.blade_speed;  // [m/s] shear
  double tensile_speed = lab::TensileSpec{}.speed;    // [m/s] tensile (grip speed)
  std::string stalk_file;                             // --stalk for the runs (the other stalk fields); empty: default
  // Bending responses are the linear zero-speed limit (lab::linear_zero_speed_limit) of a run at probe_speed and
  // one at half of it, run in the same batch; the summary keeps both.
  bool bending_zero_speed = false;
  // Use runs marked `quasi_static: false` (kinetic/work above the bound up to the peak) instead of refusing them.
  bool accept_non_quasi_static = false;
  // The zone of a shear request with a fine radius (lab::RunRequest::fine_radius) when the stalk has none of its
  // own: a slab at mid-length, graded on each side, mass-scaled to the coarse step (the settings whose cost
  // docs/calibration/fine_resolution.md measured: 1.9e9 particle-steps at a 0.055 mm zone).
  double zone_width = 1e-3;                           // [m]
  double zone_transition = 0.5e-3;                    // [m]
  double zone_mass_scaling = 1.0;                     // dem::StalkSpec::fine_mass_scaling
};

// The stalk whose fine zone the calibration's shear runs build at `radius` [m]: the stalk's own zone settings
// (width, grading, centre, mass scaling) when it has a zone, else the settings' zone at mid-length.
dem::StalkSpec calibration_zone_stalk(const dem::StalkSpec& stalk, const RunProtocolSettings& settings, double radius);

// Runs each batch of requests as `stalklab bend|shear|tensile --out RUNS/<test>_s<seed>_<key> --threads 1 ...` through
// `engine` (apps/run_engine.h: -j processes here, or one Slurm job array per batch); finished runs (their
// summary.json exists) are reused, and runs with a checkpoint continue from it.
lab::Executor make_process_executor(const std::filesystem::path& runs_dir, const dem::StalkSpec& stalk,
                                    const RunProtocolSettings& settings, std::shared_ptr<RunExecutor> engine);

struct CalibrateOptions {
  std::string what = "all";              // bending | shear | all | elasticity | targets
  std::string out = "out/calibration";
  // engine, -j, --dry-run, checkpoints, Slurm's options: each stage's batch of runs is one job array on Slurm
  EngineOptions run;
  std::vector<bool> feedback = {true};   // torque-feedback settings to calibrate (one bond set each)
  int bending_centre = 3;                // centre runs of the Box–Behnken design (each its own packing seed)
  int shear_centre = 2;                  // centre runs of the 3x3 shear design
  int direct_seeds = 1;                  // packings averaged per direct-search evaluation
  int max_evaluations = 8;               // direct-search budget (simulator evaluations); 0 = skip it
  bool direct_only = false;              // skip the response-surface stages: direct search from the start file
  bool verify_only = false;              // no designs, no search: verify the start file's bond set as it is
  std::string stalk_file;                // the start file, also passed to every run; empty: the default stalk
  bool fit_poisson = false;              // elasticity and targets: k_t/k_n to Poisson's ratio 0.26 first
  int elasticity_seeds = 8;              // packings of every elasticity-stage evaluation and the tensile verification
  int strength_seeds = 2;                // packings of every strength-stage and zone-stage evaluation (targets)
  // targets: the fine zone's particle radius the zone stage starts from [mm]; negative: the start stalk's zone, else
  // kDefaultZoneRadiusMm; 0: no zone stage (the shear force verified on the stalk as it is).
  double zone_radius_mm = -1.0;
  int scale_evaluations = 4;             // evaluations of each scale stage at most
  int verify_seeds = 3;                  // packings of the verification
  bool check_rate = true;                // verification also at half the loading speed (one seed)
  std::string levels_bending;            // CSV levels table (code,kn_N_per_m3,kt_N_per_m3,Rj_m); empty: built-in
  std::string levels_shear;              // CSV levels table (code,sigma_max_Pa,tau_max_Pa); empty: built-in
  std::string write_file;                // the parameter file to write; empty: lab::default_stalk_file()
  bool write = true;                     // write it when verification passes
  bool write_unverified = false;         // write it even when verification fails (marked verified = "no")
  RunProtocolSettings protocol;
};
// Where the zone stage starts without a stalk zone: the fine-zone radius the blade-force power law put the
// measured force at (docs/calibration/fine_resolution.md: 0.052-0.056 mm).
inline constexpr double kDefaultZoneRadiusMm = 0.055;
int run_calibrate_command(const CalibrateOptions& opt);

struct ValidateOptions {
  std::string out = "out/validate";
  EngineOptions run;                     // the local engine: -j, checkpoints
  int seeds = 3;                         // packing seeds 1..N
  bool torque_feedback = true;
  std::string stalk_file;                // empty: the default stalk
  RunProtocolSettings protocol;
  bool json_only = false;                // print only the JSON object on stdout
};
int run_validate_command(const ValidateOptions& opt);

}  // namespace stalklab::app
