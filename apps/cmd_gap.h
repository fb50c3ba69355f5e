// `stalklab gap diagnose MANIFEST` and `stalklab gap blindtest` (gap/diagnose.h, gap/blindtest.h).
#pragma once

#include <cstdint>
#include <string>

namespace stalklab::app {

struct GapDiagnoseOptions {
  std::string manifest;
  std::string out = "out/gap";
  bool json = false;                 // only the JSON on stdout
  std::string calibrate_on;          // COLUMN=VALUE: the base recalibration on those samples, the diagnosis on the rest
  std::string effects;               // comma-separated effect ids (empty: every candidate)
  std::string stalk_file;            // base stalk parameter file (default: the default stalk)
  double particle_radius = 0.35e-3;  // [m] of the diagnosis's model (coarse: bending strength does not depend on it)
  int packings = 4;
  int jobs = 2;
  int bootstrap = 2000;
  std::uint64_t seed = 12345;
  bool decoy = false;
  double calibration_sd = 0.0;       // prior SD of the recalibration (0: free)
};
int run_gap_diagnose_command(const GapDiagnoseOptions& opt);

struct GapBlindtestOptions {
  std::string out = "out/gap_blindtest";
  int trials = 20;
  int samples = 12;
  std::uint64_t seed = 1;
  bool hard = false;
  int packings = 4;
  int jobs = 2;
  bool json = false;
  std::string hidden;                // comma-separated hidden-effect catalogue (empty: the default)
  double particle_radius = 0.35e-3;  // [m] of the model
};
int run_gap_blindtest_command(const GapBlindtestOptions& opt);

}  // namespace stalklab::app
