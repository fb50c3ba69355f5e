// Terminal progress and CSV tables shared by the lab protocol commands (bend, shear, ...).
#pragma once

#include <string>
#include <vector>

#include <filesystem>
#include <functional>
#include <map>

#include <nlohmann/json.hpp>

#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "apps/commands.h"
#include "lab/checkpoint.h"
#include "lab/loading.h"

namespace stalklab::app {

// Progress on stderr: a bar rewritten in place on a terminal, a plain line every tenth elsewhere (progress_text).
void print_stroke_progress(double fraction, double travel_m, double force_n, int broken_bonds, double wall_s,
                           const char* extra = "");
// The stalk's line printed before a run (sizes, packing, the builder's counts of `built`) and where its parameters
// came from.
void print_stalk(const dem::StalkSpec& stalk, const dem::StalkModel& built, const std::string& source);
// After a run: the time step and its terms, steps, threads, wall time and the quasi-static check (kinetic/work up
// to the peak against lab::kQuasiStaticBound, and over the whole run).
void print_run_stats(double dt, const dem::TimeStepReport& time_step, long long steps, int threads, double wall_s,
                     double kinetic_to_work_max, double kinetic_to_work_to_peak_max);
// The "peaks:" line: the filtered peak with its filter, the raw one with its travel.
void print_peaks(const lab::FilteredPeak& filtered, const std::string& filter, double raw_force, double raw_travel);
// `on_step` followed by the embedding program's hook (apps/commands.h RunPoll); `on_step` alone without one.
lab::StepObserver with_poll(lab::StepObserver on_step, const RunPoll& poll);
// Why --check-mass-scaling cannot run on this stalk (no fine zone with mass scaling); empty when it can.
std::string mass_scaling_check_refusal(bool asked, const dem::StalkSpec& stalk);
// Runs a protocol command; a run that goes unstable (dem::InstabilityError) reports it: the message on stderr,
// OUT/summary.json with "status": "unstable", the message, step, time and particle and no metric, and exit code
// kExitUnstable, which calibrate, validate, sweep and compare record as a failed run.
inline constexpr int kExitUnstable = 5;
int run_reporting_instability(const std::filesystem::path& out, const std::string& test,
                              const std::function<int()>& run);
// --check-mass-scaling on a stalk without mass scaling: prints why on stderr and returns true (exit with 2).
bool refuse_mass_scaling_check(bool asked, const dem::StalkSpec& stalk);
// The selective mass-scaling check (DESIGN.md, quasi-static tests): the run with mass scaling f against its rerun
// with f / 2; prints the change in F_max and the cost of each, and returns the summary.json entry.
nlohmann::json mass_scaling_check(double scaling, double f_max, long long steps, double wall_s, double half_f_max,
                                  long long half_steps, double half_wall_s, double half_kinetic_to_work);
// The same for a protocol's spec and result: reruns `spec` with half the scaling through run_one(spec, label).
template <class Spec, class Result, class RunOne>
nlohmann::json mass_scaling_check(const Spec& spec, const Result& r, const RunOne& run_one) {
  Spec half = spec;
  half.stalk.fine_mass_scaling = 0.5 * spec.stalk.fine_mass_scaling;
  const Result h = run_one(half, "mass-scaling check (half the scaling)");
  return mass_scaling_check(spec.stalk.fine_mass_scaling, r.f_max, static_cast<long long>(r.steps), r.wall_s, h.f_max,
                            static_cast<long long>(h.steps), h.wall_s, h.kinetic_to_work_max);
}
// The most loaded bond at the peak, then the broken bonds by mode (no newline: callers may add to the line).
void print_bonds(const lab::BondUtilisation& at_peak, int broken, const std::map<std::string, int>& by_mode);
// Writes OUT/curve.csv, breaks.csv and summary.json (atomically) and curve.png (force against the first column,
// converted to mm) when gnuplot is there; prints where, or why there is no plot.
void write_run_outputs(const std::filesystem::path& out, const std::string& curve_csv,
                       const std::vector<dem::BreakEvent>& breaks, const nlohmann::json& summary,
                       const std::string& title, const std::string& xlabel);
// Checkpoints of a protocol command's run (apps/commands.h CheckpointOptions): where they go (OUT/checkpoint) and
// which one a --resume continues from.
// With `stop` (StopSignals::flag): the run also writes a checkpoint when it is raised, and stops there.
lab::RunCheckpoints run_checkpoints(const std::filesystem::path& out, const CheckpointOptions& c,
                                    const std::atomic<int>* stop = nullptr);
// Before a run: writes OUT/options.json for a fresh run. For --resume of a run whose outputs are written and
// whose checkpoint is gone, prints that it is finished and returns true (nothing to run).
bool prepare_checkpointed_run(const std::filesystem::path& out, const std::string& command, const CheckpointOptions& c);
// After the run's outputs are written: its checkpoint folder goes (the outputs replace it).
void remove_checkpoints(const std::filesystem::path& out);
// breaks.csv: one row per broken bond with time, position, mode and stresses.
std::string breaks_csv(const std::vector<dem::BreakEvent>& breaks);

}  // namespace stalklab::app
