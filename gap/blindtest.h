// The blind test of the gap diagnosis: "measured" datasets made with the engine, each with one hidden effect (or
// none) that the diagnoser is not told; the diagnosis runs, then the key is revealed and the diagnosis scored.
//
// Truth generator (never the diagnoser's surrogates): every sample is its own engine run with packing seeds other
// than the model's (100000 + 1000 trial + sample; the model uses 1..packings), its own diameter (scatter
// diameter_cv, recorded with a caliper's 0.01 mm), a moisture content (39.5-46 %, the paper's range), a batch
// label and a bench speed (0.5-10 mm/s, log-uniform); the hidden effect acts through the same engine knobs the
// candidates name (gap/effects.h). Its curve gets texture-analyser-like noise: a toe (0.05-0.25 mm of seating at
// <= 3 % of the peak force), a load-cell gain error (SD 2 %) and AR(1) noise (rho 0.8, SD 0.5 % of the peak), sampled
// every 0.01 mm. In the hard mode the truth runs at another particle size (0.85 of the model's). Before the
// diagnosis a SHA-256 of the key (effect, parameters, a salt) is written to key_hash.txt; key.json after it.
//
// Scores: top-1 accuracy over trials with a real hidden effect (the named effect is the hidden one), the
// false-positive rate over no-effect trials (an effect named), the decoy trials apart (a uniform strength scale
// the base calibration absorbs: correct when the decoy is flagged non-identifiable and no effect is named), the
// localisation accuracy over trials with a real hidden effect (the
// located phase is the phase the hidden effect moves most, from paired engine runs with and without it), and the
// claimed shrink against the oracle's (the held-out shrink when each sample's true contribution, from those
// paired runs, is removed).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gap/diagnose.h"
#include "gap/simulator.h"

namespace stalklab::gap {

struct BlindTestOptions {
  int trials = 20;
  int samples = 12;
  std::uint64_t seed = 1;
  bool hard = false;                 // the truth at 0.85 of the model's particle size
  double diameter_cv = 0.02;
  int packings = 4;                  // the model's surrogate packings
  std::vector<std::string> hidden;   // effect ids to draw from (empty: the catalogue below); "none" allowed
  std::vector<Knob> knobs;           // the surrogate's knobs (empty: all; a candidate without its knobs has no signature)
  DiagnosisOptions diagnosis;
};

struct TrialResult {
  int trial = 0;
  std::string hidden;                // "none" or the effect id
  std::vector<double> theta;
  std::string key_hash;
  std::string named;                 // "" when none
  std::string verdict;
  std::string located, oracle_phase;
  double claimed_shrink = 0.0, oracle_shrink = 0.0;
  bool top1_hit = false, false_positive = false, localised = false;
  bool ok = true;                    // every truth run finished
  std::string note;
};

struct BlindTestResult {
  std::vector<TrialResult> trials;
  int effect_trials = 0, none_trials = 0, decoy_trials = 0;
  double top1_accuracy = 0.0, false_positive_rate = 0.0, localisation_accuracy = 0.0, shrink_error_mean = 0.0;
  double decoy_accuracy = 0.0;       // decoy trials with nothing named
  double wall_s = 0.0;
  int engine_runs = 0;
  bool hard = false;
  nlohmann::json to_json() const;
  std::string markdown() const;
};

// The catalogue of hidden effects drawn (with "none" and the decoy).
std::vector<std::string> default_hidden_effects();

// One trial's dataset under `dir` (manifest.csv, curves/, key_hash.txt; the key itself returned, not written).
struct TruthKey {
  std::string effect;                // "none" or an id
  std::vector<double> theta;
  std::string salt;
  std::vector<FeatureValues> contribution;  // per sample: features with the effect minus without (engine, clean)
  std::vector<std::string> sample_ids;
  std::string oracle_phase;
  nlohmann::json to_json() const;
  std::string hash() const;          // SHA-256 hex of to_json().dump() without the contributions
};
TruthKey generate_trial(SimRunner& truth, int trial, const BlindTestOptions& opt, const std::filesystem::path& dir,
                        const std::function<void(const std::string&)>& progress = {});

// Runs the trials; `model` runs the diagnoser's surrogate, `truth` the truth generator (another particle size in
// the hard mode). Resumes from `out` (finished trials' diagnosis.json and key.json are read back, runs cached).
BlindTestResult run_blindtest(SimRunner& model, SimRunner& truth, const BlindTestOptions& opt,
                              const std::filesystem::path& out, const std::function<void(const std::string&)>& progress = {});

std::string sha256_hex(const std::string& data);

}  // namespace stalklab::gap
