#include "apps/protocol_output.h"

#include <csignal>
#include <cstdio>
#include <sstream>

#include "apps/output.h"
#include "dem/health.h"
#include "lab/checkpoint.h"
#include "dem/constants.h"
#include "common/units.h"

namespace stalklab::app {

void print_stroke_progress(double fraction, double travel_m, double force_n, int broken_bonds, double wall_s,
                           const char* extra) {
  static const bool terminal = is_terminal(stderr);
  static int tenths = -1;
  char status[160];
  std::snprintf(status, sizeof status, "travel %.2f mm  F %.3f N  broken bonds %d%s", travel_m * 1e3, force_n,
                broken_bonds, extra);
  const double eta = fraction > 0 ? wall_s * (1.0 - fraction) / fraction : 0.0;
  const std::string text = progress_text({fraction, eta, status}, terminal, tenths);
  std::fputs(text.c_str(), stderr);
}

void print_stalk(const dem::StalkSpec& s, const dem::StalkModel& stalk, const std::string& source) {
  std::printf("stalk: D %.2f mm, L %.2f mm, r %.3f mm %s packing (seed %llu): %s\n", s.diameter * 1e3, s.length * 1e3,
              s.particle_radius * 1e3, dem::to_string(s.packing), static_cast<unsigned long long>(s.seed),
              stalk.stats.describe().c_str());
  std::printf("stalk parameters: %s; bonds k_n %.4g N/m^3, k_t %.4g N/m^3, sigma_max %.4g Pa, tau_max %.4g Pa, "
              "R_B %.4g mm\n", source.c_str(), s.bond.normal_stiffness, s.bond.shear_stiffness, s.bond.tensile_strength,
              s.bond.shear_strength, s.bond.radius * 1e3);
  if (s.has_rind_bonds())
    std::printf("rind bonds (between particles within %.3g mm of the surface): k_n, k_t x %.4g; sigma_max, tau_max "
                "x %.4g\n", s.rind_thickness * 1e3, s.rind_stiffness_factor, s.rind_strength_factor);
  if (s.has_axial_bonds())
    std::printf("axial bonds (within %.3g deg of the stalk axis): k_n x %.4g; sigma_max x %.4g\n",
                units::degrees(s.axial_bond_angle), s.axial_normal_stiffness_factor,
                s.axial_tensile_strength_factor);
  if (const std::string ext = lab::describe_model_extensions(s); !ext.empty())
    std::printf("model extensions: %s\n", ext.c_str());
  std::fflush(stdout);
}

void print_run_stats(double dt, const dem::TimeStepReport& time_step, long long steps, int threads, double wall_s,
                     double kinetic_to_work_max, double kinetic_to_work_to_peak_max) {
  std::printf("time step: %.3e s (%s)\n", dt, time_step.describe().c_str());
  const bool quasi_static = kinetic_to_work_to_peak_max <= lab::kQuasiStaticBound;
  std::printf("steps %lld on %d threads in %s; kinetic/work max %.4f up to the peak (%s the quasi-static bound %.2f%s), "
              "%.4f over the whole run past 10 %% of the stroke\n",
              steps, threads, format_duration(wall_s).c_str(), kinetic_to_work_to_peak_max,
              quasi_static ? "within" : "ABOVE", lab::kQuasiStaticBound,
              quasi_static ? "" : ": quasi_static false, which calibrate, sweep and compare refuse", kinetic_to_work_max);
}

void print_peaks(const lab::FilteredPeak& filtered, const std::string& filter, double raw_force, double raw_travel) {
  std::printf("peaks: filtered %.3f N (%s), raw %.3f N (the largest single-step sample) at %.2f mm\n",
              filtered.force, filter.c_str(), raw_force, raw_travel * 1e3);
}

std::string mass_scaling_check_refusal(bool asked, const dem::StalkSpec& stalk) {
  if (!asked || stalk.fine_mass_scaling > 0.0) return "";
  return "--check-mass-scaling needs a fine zone with mass scaling (--fine-mass-scaling > 0, or [fine_zone] "
         "mass_scaling in the stalk file)";
}

bool refuse_mass_scaling_check(bool asked, const dem::StalkSpec& stalk) {
  const std::string why = mass_scaling_check_refusal(asked, stalk);
  if (why.empty()) return false;
  std::fprintf(stderr, "stalklab: error: %s\n", why.c_str());
  return true;
}

lab::StepObserver with_poll(lab::StepObserver on_step, const RunPoll& poll) {
  if (!poll) return on_step;
  return [on_step = std::move(on_step), poll](const dem::Simulation& sim, double t, double travel, bool last) {
    if (on_step) on_step(sim, t, travel, last);
    poll();
  };
}

nlohmann::json mass_scaling_check(double scaling, double f_max, long long steps, double wall_s, double half_f_max,
                                  long long half_steps, double half_wall_s, double half_kinetic_to_work) {
  const double change = (half_f_max - f_max) / f_max;
  std::printf("mass-scaling check: F_max %.3f N with fine-zone mass scaling %.3g (%lld steps, %s) vs %.3f N with "
              "%.3g (%lld steps, %s): change %+.2f %%\n",
              f_max, scaling, steps, format_duration(wall_s).c_str(), half_f_max, 0.5 * scaling, half_steps,
              format_duration(half_wall_s).c_str(), 100.0 * change);
  return {{"fine_mass_scaling", 0.5 * scaling},
          {"F_max_N", half_f_max},
          {"steps", half_steps},
          {"wall_s", half_wall_s},
          {"kinetic_to_work_max", half_kinetic_to_work},
          {"F_max_relative_change", change}};
}

void print_bonds(const lab::BondUtilisation& u, int broken, const std::map<std::string, int>& by_mode) {
  std::printf("most loaded bond at F_max: sigma %.1f %% of sigma_max (%s), tau %.1f %% of tau_max (%s)\n",
              100.0 * u.sigma_ratio, u.sigma_mode.c_str(), 100.0 * u.tau_ratio, u.tau_mode.c_str());
  std::printf("broken bonds: %d", broken);
  for (const auto& [mode, n] : by_mode) std::printf("  %s %d", mode.c_str(), n);
}

void write_run_outputs(const std::filesystem::path& out, const std::string& curve_csv,
                       const std::vector<dem::BreakEvent>& breaks, const nlohmann::json& summary,
                       const std::string& title, const std::string& xlabel) {
  write_file_atomic(out / "curve.csv", curve_csv);
  write_file_atomic(out / "breaks.csv", breaks_csv(breaks));
  std::string why;
  const bool plotted = run_gnuplot("set datafile separator ','\nset title '" + title + "'\nset xlabel '" + xlabel +
                                       "'\nset ylabel 'force [N]'\nset grid\nplot '" + (out / "curve.csv").string() +
                                       "' every ::1 using ($1*1e3):2 with lines lw 2 title 'StalkLab'\n",
                                   out / "curve.png", why);
  // Last: summary.json marks the run as finished (sweep, compare and calibrate reuse a run that has one), so every
  // other output is on the disk before it.
  write_file_atomic(out / "summary.json", summary.dump(2) + "\n");
  std::printf("wrote %s (curve.csv, breaks.csv, summary.json%s)\n", out.string().c_str(), plotted ? ", curve.png" : "");
  if (!plotted) std::printf("no plot: %s\n", why.c_str());
}

int run_reporting_instability(const std::filesystem::path& out, const std::string& test,
                              const std::function<int()>& run) {
  try {
    return run();
  } catch (const dem::InstabilityError& e) {
    const dem::HealthProblem& p = e.problem();
    std::fprintf(stderr, "\nstalklab %s: %s\nno result is reported for this run.\n", test.c_str(), e.what());
    nlohmann::ordered_json j;
    j["test"] = test;
    j["status"] = "unstable";
    j["message"] = e.what();
    j["step"] = p.step;
    j["time_s"] = p.time;
    j["particle"] = p.particle;
    j["what"] = p.what;
    j["likely_cause"] = p.cause;
    j["version"] = STALKLAB_VERSION;
    ensure_directory(out);
    write_file_atomic(out / "summary.json", j.dump(2) + "\n");
    std::fprintf(stderr, "wrote %s\n", (out / "summary.json").string().c_str());
    return kExitUnstable;
  } catch (const lab::RunInterrupted& e) {
    if (e.signal() == 0) throw;
    const char* name = e.signal() == SIGTERM ? "SIGTERM" : e.signal() == SIGINT ? "SIGINT" : "a signal";
    std::fprintf(stderr, "\nstalklab %s: stopped by %s after stroke step %lld; its checkpoint is in %s: "
                 "`stalklab %s --resume %s` continues the run\n", test.c_str(), name, static_cast<long long>(e.step()),
                 (out / "checkpoint").string().c_str(), test.c_str(), out.string().c_str());
    return 128 + e.signal();
  }
}

lab::RunCheckpoints run_checkpoints(const std::filesystem::path& out, const CheckpointOptions& c,
                                    const std::atomic<int>* stop) {
  lab::RunCheckpoints r;
  if (c.every_s > 0.0 || stop) {
    r.policy.dir = out / "checkpoint";
    r.policy.every_s = c.every_s;
    r.policy.stop = stop;
  }
  if (!c.resume.empty()) r.resume = out / "checkpoint";
  return r;
}

bool prepare_checkpointed_run(const std::filesystem::path& out, const std::string& command, const CheckpointOptions& c) {
  if (c.resume.empty()) {
    write_run_options(out, command, c.args);
    return false;
  }
  if (std::filesystem::exists(out / "checkpoint" / lab::kCheckpointFile) || !std::filesystem::exists(out / "summary.json"))
    return false;  // a checkpoint to continue from, or none and no result either (the lab says so)
  std::printf("%s holds a finished run (summary.json, no checkpoint left): nothing to resume\n", out.string().c_str());
  return true;
}

void remove_checkpoints(const std::filesystem::path& out) {
  std::error_code ec;
  std::filesystem::remove_all(out / "checkpoint", ec);
  if (ec) std::fprintf(stderr, "could not remove %s: %s\n", (out / "checkpoint").string().c_str(), ec.message().c_str());
}

std::string breaks_csv(const std::vector<dem::BreakEvent>& breaks) {
  std::ostringstream os;
  os << "time_s,bond,i,j,x_m,y_m,z_m,mode,sigma_Pa,tau_Pa\n";
  os.precision(9);
  for (const auto& b : breaks)
    os << b.time << ',' << b.bond << ',' << b.i << ',' << b.j << ',' << b.position.x << ',' << b.position.y << ','
       << b.position.z << ',' << dem::to_string(b.mode) << ',' << b.sigma << ',' << b.tau << '\n';
  return os.str();
}

}  // namespace stalklab::app
