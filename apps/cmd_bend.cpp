#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "apps/commands.h"
#include "apps/output.h"
#include "apps/protocol_output.h"
#include "apps/stop_signals.h"

namespace stalklab::app {
namespace fs = std::filesystem;
namespace {

void print_progress(double fraction, const lab::BendResult& r) {
  const double force = r.curve.empty() ? 0.0 : r.curve.back().force;
  const double travel = r.curve.empty() ? 0.0 : r.curve.back().deflection;
  print_stroke_progress(fraction, travel, force, r.broken_bonds, r.wall_s);
}

std::string curve_csv(const lab::BendResult& r) {
  std::ostringstream os;
  os << "deflection_m,force_N,kinetic_J,probe_work_J,broken_bonds,force_interval_mean_N\n";
  os.precision(9);
  for (const auto& p : r.curve)
    os << p.deflection << ',' << p.force << ',' << p.kinetic << ',' << p.work << ',' << p.broken << ','
       << p.force_mean << '\n';
  return os.str();
}

lab::BendResult run_one(const lab::BendSpec& spec, const char* label, const RunPoll& poll,
                        const lab::StepObserver& on_step = {},
                        const lab::RunCheckpoints& checkpoints = {}, const lab::StalkObserver& on_stalk = {}) {
  std::printf("%s (%s rig): probe %.3f m/s (ramped over the first %.2f mm), stroke %.1f mm, mass scaling x%g, "
              "local damping %.2f, bond torque feedback %s\n",
              label, lab::to_string(spec.geometry), spec.probe_speed, spec.effective_ramp() * 1e3, spec.stroke * 1e3, spec.stalk.density_scale,
              spec.local_damping, spec.bond_torque_feedback ? "on" : "off");
  std::fflush(stdout);
  return lab::run_bend(spec, [&](double f, const lab::BendResult& r) { print_progress(f, r); },
                       with_poll(on_step, poll), checkpoints, on_stalk);
}

}  // namespace

int run_bend_command(const BendOptions& opt) {
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  const fs::path out = opt.out;
  if (refuse_mass_scaling_check(opt.check_mass_scaling, opt.spec.stalk)) return 2;
  ensure_directory(out);
  if (prepare_checkpointed_run(out, "bend", opt.checkpoint)) return 0;
  const lab::BendSpec& spec = opt.spec;
  const auto stalk_line = [&](const dem::StalkModel& built) { print_stalk(spec.stalk, built, opt.stalk_source); };
  RunFrames frames(opt.out, opt.frames, spec.stroke, "three-point bending");
  const lab::BendResult r = [&] {
    const StopSignals signals(opt.checkpoint.save_on_signal);  // the main run only: the checks after it restart
    return run_one(spec, "three-point bending", opt.poll, frames.observer(), run_checkpoints(out, opt.checkpoint, signals.flag()),
                   stalk_line);
  }();
  frames.finish();
  if (r.resumed_from_step >= 0)
    std::printf("continued from the checkpoint at stroke step %lld\n", static_cast<long long>(r.resumed_from_step));
  print_run_stats(r.dt, r.time_step, static_cast<long long>(r.steps), r.threads, r.wall_s, r.kinetic_to_work_max,
                  r.kinetic_to_work_to_peak_max);
  std::printf("F_max   = %.3f N at %.2f mm deflection, %s peak   (paper: mean 3.89 N over 20 stalks)\n", r.f_max,
              r.deflection_at_f_max * 1e3, spec.raw_peak ? "raw" : "filtered");
  std::printf("sigma_c = %.3f MPa = 8 F L3 / (pi D^3), L3 %.0f mm   (paper: 6.75 MPa)\n", r.sigma_c * 1e-6,
              spec.rig.span * 1e3);
  print_peaks(r.filtered, lab::peak_filter_description(spec.peak_filter_window, spec.stroke, spec.curve_points),
              r.f_max_raw, r.deflection_at_f_max_raw);
  print_bonds(r.utilisation_at_f_max, r.broken_bonds, r.broken_by_mode);
  std::printf("\n");  // ends print_bonds' line
  if (r.stopped_at_failure)
    std::printf("ended at %.2f mm of the %.1f mm stroke: the stalk had failed (the force stayed below half its peak "
                "for %.1f mm; --full-stroke runs it all)\n",
                r.travel_end * 1e3, spec.stroke * 1e3, spec.stop_after_failure * 1e3);

  nlohmann::json summary = r.summary(spec);
  if (opt.check_rate) {
    lab::BendSpec half = spec;
    half.probe_speed = 0.5 * spec.probe_speed;
    const lab::BendResult h = run_one(half, "rate check (half speed)", opt.poll);
    const double change = (h.f_max - r.f_max) / r.f_max;
    const double f0 = lab::linear_zero_speed_limit(r.f_max, h.f_max);
    const double s0 = lab::linear_zero_speed_limit(r.sigma_c, h.sigma_c);
    std::printf("rate check: F_max %.3f N at %.3f m/s vs %.3f N at %.3f m/s: change %+.2f %%\n", h.f_max,
                half.probe_speed, r.f_max, spec.probe_speed, 100.0 * change);
    std::printf("            linear in the speed, the zero-speed limit would be F_max %.3f N, sigma_c %.3f MPa "
                "(%+.2f %% from this run)\n", f0, s0 * 1e-6, 100.0 * (f0 / r.f_max - 1.0));
    summary["rate_check"] = {{"probe_speed_m_per_s", half.probe_speed},
                             {"F_max_N", h.f_max},
                             {"sigma_c_Pa", h.sigma_c},
                             {"kinetic_to_work_max", h.kinetic_to_work_max},
                             {"kinetic_to_work_to_peak_max", h.kinetic_to_work_to_peak_max},
                             {"quasi_static", h.quasi_static},
                             {"F_max_relative_change", change},
                             {"F_max_linear_zero_speed_N", f0},
                             {"F_max_raw_N", h.f_max_raw},
                             {"sigma_c_linear_zero_speed_Pa", s0},
                             {"wall_s", h.wall_s}};
  }
  if (opt.check_mass_scaling)
    summary["mass_scaling_check"] = mass_scaling_check(
        spec, r, [&opt](const lab::BendSpec& s, const char* label) { return run_one(s, label, opt.poll); });
  summary["version"] = STALKLAB_VERSION;
  summary["stalk_parameters"] = opt.stalk_source;
  char title[200];
  std::snprintf(title, sizeof title, "three-point bending: F_max %.2f N, sigma_c %.2f MPa (paper 6.75 MPa)", r.f_max,
                r.sigma_c * 1e-6);
  write_run_outputs(out, curve_csv(r), r.breaks, summary, title, "probe travel [mm]");
  remove_checkpoints(out);
  return 0;
}

}  // namespace stalklab::app
