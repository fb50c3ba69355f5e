// `stalklab sweep FILE`: many runs of one protocol over design parameters, as separate processes.
//
// Sweep file (TOML; errors name FILE:key and what would be valid):
//
//   name = "wedge angle x blade speed"     # optional, for the report
//   protocol = "shear"                     # a stalklab subcommand that writes OUT/summary.json: shear | bend
//   repeats = 2                            # packing seeds 1..repeats for every point (stalk variants), >= 1
//   metrics = ["F_max_N", "energy_J", "severed"]   # summary.json keys that become CSV columns
//
//   [fixed]                                # options given to every run (option name without "--", '_' or '-')
//   stroke_mm = 6
//   packing = "random"
//
//   [grid]                                 # every combination of these values
//   wedge_deg = [20, 30, 45]
//   speed_mm_per_s = [50, 100]
//
//   [lhs]                                  # and/or a Latin hypercube over ranges (crossed with the grid)
//   points = 8
//   seed = 1
//   edge_radius_mm = [0.0, 0.1]            # [low, high]
//
//   [stalk_variants]                       # optional: named option sets, crossed with everything else
//   thin = { diameter_mm = 3.0 }
//   thick = { diameter_mm = 4.4 }
//
// Each point x repeat is one run: `stalklab PROTOCOL --out OUT/points/<key> --threads 1 --seed S --opt value ...`;
// its folder holds the run's own outputs (and, while it runs, its checkpoint: a rerun continues it from there).
// OUT/results.csv has one row per finished run (inputs, seed, metrics, status, error, software version, wall
// time), rewritten atomically as runs finish; an interrupted sweep started again skips the finished runs (their
// summary.json exists) and reruns or continues only the others, so no row is lost or doubled; a run that fails is
// a row with status "failed" and its error, and does not stop the others. OUT/summary.md: the best run per metric
// and the main effects of each grid parameter. The runs execute here (`--engine local`) or as a Slurm job array
// (`--engine slurm`, OUT/slurm/; docs/slurm.md).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "apps/output.h"
#include "apps/run_engine.h"

namespace stalklab::app {

struct SweepSpec {
  std::string name;
  std::string protocol = "shear";
  int repeats = 1;
  std::vector<std::string> metrics;
  std::vector<std::pair<std::string, std::string>> fixed;           // option -> value (text)
  std::vector<std::pair<std::string, std::vector<double>>> grid;      // option -> values
  int lhs_points = 0;
  unsigned long long lhs_seed = 1;
  std::vector<std::pair<std::string, std::pair<double, double>>> lhs; // option -> [low, high]
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, std::string>>>> variants;
  std::string source;
  // `accept_non_quasi_static = true`: runs marked quasi_static: false count as finished (a sweep of coarse or fast
  // previews that says so); as --accept-non-quasi-static.
  bool accept_non_quasi_static = false;
};

// `valid_options`: the protocol's option names (without "--"); empty = not checked.
SweepSpec parse_sweep_toml(const std::string& text, const std::string& source,
                           const std::map<std::string, std::set<std::string>>& valid_options = {});
SweepSpec load_sweep_toml(const std::filesystem::path& file,
                          const std::map<std::string, std::set<std::string>>& valid_options = {});

struct SweepPoint {
  int index = 0;                                         // 1-based point number (before repeats)
  std::string variant;                                   // stalk variant name or ""
  std::vector<std::pair<std::string, double>> inputs;    // grid and LHS values
  unsigned long long seed = 1;
  std::vector<std::string> args;                         // protocol arguments (without --out)
};

// All runs of a sweep, in a stable order (grid x LHS x variants x repeats).
std::vector<SweepPoint> expand_sweep(const SweepSpec& spec);

// Engines (apps/run_engine.h): "local" runs `jobs` processes at a time on this machine, "slurm" submits the
// unfinished runs as one sbatch job array and waits for it. Both run the same command lines into the same folders
// (a run with a checkpoint in its folder continues from it), and the same results.csv and summary.md come out.
struct SweepOptions {
  std::string out = "out/sweep";
  EngineOptions run;                                     // engine, -j, --dry-run, checkpoints, Slurm's options
  RunAcceptance accept;                                  // runs marked quasi_static: false are failed unless accepted
};

struct SweepReport {
  int runs = 0, finished = 0, failed = 0, reused = 0;
  std::filesystem::path results_csv, summary_md;
};

SweepReport run_sweep(const SweepSpec& spec, const SweepOptions& options);

}  // namespace stalklab::app
