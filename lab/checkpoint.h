// Checkpoint and restart of the lab protocols' runs (bend, shear). A checkpoint is one file, FOLDER/checkpoint.bin,
// written atomically (temporary file, fsync, rename) while the stroke runs: the engine's State (dem/state_io.h),
// the outputs the Simulation keeps beside it (break log, work of each wall and mesh body), the analytic walls'
// poses and speeds, the stroke loop's recorder state (its step, the sample accumulators) and the protocol's result
// so far (curve, peaks, ...), with the settings of the run and a fingerprint of the stalk model it built.
//
// What is not stored is rebuilt: the stalk model from its spec (build_stalk is deterministic), the rig from the
// model's formation positions, the mesh tools' poses from their closed-form motions of time. A run restarted from
// a checkpoint therefore ends with the uninterrupted run's state hash, curve and peaks (tests/lab/test_checkpoint);
// a checkpoint of other settings, or of a stalk that builds another model, is refused naming what differs.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dem/simulation.h"
#include "dem/state_io.h"
#include "lab/loading.h"

namespace stalklab::lab {

// A checkpoint that cannot be used: damaged, of another protocol, or of other settings. what() names the file.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown by a run whose CheckpointPolicy::after_write asked it to stop (tests: an interruption at a checkpoint), or
// whose CheckpointPolicy::stop was raised (signal(): its value, a signal's number); its checkpoint is written.
class RunInterrupted : public std::runtime_error {
 public:
  explicit RunInterrupted(std::int64_t step, int signal = 0)
      : std::runtime_error("run stopped after its checkpoint at stroke step " + std::to_string(step)), step_(step),
        signal_(signal) {}
  std::int64_t step() const { return step_; }
  int signal() const { return signal_; }

 private:
  std::int64_t step_ = 0;
  int signal_ = 0;
};

inline constexpr const char* kCheckpointFile = "checkpoint.bin";

// When a run writes checkpoints.
struct CheckpointPolicy {
  std::filesystem::path dir;            // the checkpoint folder (created); empty: no checkpoints
  double every_s = 0.0;                 // [s] of wall time between checkpoints; <= 0: none by time
  std::int64_t every_steps = 0;         // also after every this many stroke steps (a checkpoint at a chosen step)
  // Called after each checkpoint is written, with its stroke step; true stops the run there (it throws
  // RunInterrupted), as a killed run would stop, without the kill.
  std::function<bool(std::int64_t step)> after_write;
  // When it holds a nonzero value (apps/stop_signals.h: the number of a signal received), the run writes a
  // checkpoint after the step it is in and throws RunInterrupted with that value. Read once per step.
  const std::atomic<int>* stop = nullptr;
  bool enabled() const { return !dir.empty() && (every_s > 0.0 || every_steps > 0 || stop != nullptr); }
};

// Checkpoints of one protocol run: where to write them, and the folder of one to continue from.
struct RunCheckpoints {
  CheckpointPolicy policy;
  std::filesystem::path resume;         // a checkpoint folder to continue from; empty: a fresh run
};

// The stroke loop's recorder state (lab::run_stroke): what it needs to continue at step + 1.
struct StrokeProgress {
  std::int64_t step = 0;                // stroke steps taken
  double t_start = 0.0;                 // [s] simulation time at the start of the stroke
  double force_sum = 0.0;               // [N] tool reaction summed over the steps since the last sample
  std::int64_t force_steps = 0;
  MechanicalEnergy energy_start;        // the energy check's reference (lab/loading.h energy_problem)
};

// run_stroke's side of checkpointing: when to write, what to write, and where to continue from.
struct StrokeCheckpointing {
  CheckpointPolicy policy;
  std::function<void(const StrokeProgress&)> write;  // writes the protocol's checkpoint at this progress
  const StrokeProgress* resume = nullptr;            // continue the loop from here (null: from its start)
};

// Everything in a checkpoint but the State.
struct CheckpointRecord {
  std::string protocol;                 // "three_point_bending" | "shear"
  nlohmann::json settings;              // the run's settings (BendSpec::settings_json, ...)
  std::uint64_t model_fingerprint = 0;  // of the stalk model the run built (model_fingerprint)
  double dt = 0.0;                      // [s] the run's time step (a restart uses it as given, not chosen anew)
  StrokeProgress stroke;
  std::vector<dem::Vec3> wall_point, wall_velocity;  // [m], [m/s] (n_walls): analytic walls move by integration
  std::vector<double> wall_work, mesh_work;          // [J] (n_walls), (n_mesh_bodies)
  std::vector<dem::BreakEvent> breaks;               // the break log so far
  double wall_s = 0.0;                  // [s] wall time spent on the run so far
  std::string recorder;                 // the protocol's result so far, in its own encoding (ByteWriter)
};

struct Checkpoint {
  CheckpointRecord record;
  dem::State state;
};

// The record of `sim` now (walls, work, breaks; the caller fills protocol, settings, stroke and recorder).
CheckpointRecord capture_outputs(const dem::Simulation& sim);
// Puts a checkpoint's walls, work and break log back into `sim` (its rig added, not yet initialised).
void restore_outputs(dem::Simulation& sim, const CheckpointRecord& record, const std::string& source);

inline constexpr std::uint32_t kCheckpointFormatVersion = 2;  // 2: the stroke carries its starting energy
std::string encode_checkpoint(const CheckpointRecord& record, const dem::State& state);
Checkpoint decode_checkpoint(std::string_view bytes, const std::string& source);
// DIR/checkpoint.bin, atomically; the folder is created.
void write_checkpoint(const std::filesystem::path& dir, const CheckpointRecord& record, const dem::State& state);
// DIR/checkpoint.bin; throws CheckpointError naming it when it is missing, damaged or of another format.
Checkpoint read_checkpoint(const std::filesystem::path& dir);

// Refuses (CheckpointError naming `source`) a checkpoint of another protocol, of other settings (naming each
// setting that differs, with both values), or of a stalk whose model has another fingerprint.
void check_checkpoint_matches(const CheckpointRecord& record, const std::string& protocol,
                              const nlohmann::json& settings, std::uint64_t model_fingerprint,
                              const std::string& source);

// FNV-1a over the model's arrays (particles, materials, contact coefficients, bonds and their constants): two
// specs that build the same model have the same fingerprint.
std::uint64_t model_fingerprint(const dem::Model& m);

// The stalk spec as JSON, every field by name (the settings of a checkpoint).
nlohmann::json stalk_settings_json(const dem::StalkSpec& s);
// A contact material and an interaction as JSON, by name (parts of the settings above).
nlohmann::json material_json(const dem::Material& m);
nlohmann::json interaction_json(const dem::InteractionProperties& p);

// The bond utilisation and a list of points in a recorder (ByteWriter / ByteReader).
void write_utilisation(dem::ByteWriter& w, const BondUtilisation& u);
BondUtilisation read_utilisation(dem::ByteReader& r);

// The stalk's state hash as summary.json writes it: 16 hexadecimal digits.
std::string hash_text(std::uint64_t h);

}  // namespace stalklab::lab
