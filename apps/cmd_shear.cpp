// stalklab shear: the paper's shear test (P/MORS razor blade through the stalk on a slotted support).
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "apps/commands.h"
#include "apps/output.h"
#include "apps/protocol_output.h"
#include "apps/stop_signals.h"
#include "common/units.h"

namespace stalklab::app {
namespace fs = std::filesystem;
namespace {

std::string curve_csv(const lab::ShearResult& r) {
  std::ostringstream os;
  os << "travel_m,force_N,kinetic_J,blade_work_J,broken_bonds,pieces,force_interval_mean_N\n";
  os.precision(9);
  for (const auto& p : r.curve)
    os << p.travel << ',' << p.force << ',' << p.kinetic << ',' << p.work << ',' << p.broken << ',' << p.pieces
       << ',' << p.force_mean << '\n';
  return os.str();
}

lab::ShearResult run_one(const lab::ShearSpec& spec, const char* label, const RunPoll& poll,
                         const lab::StepObserver& on_step = {},
                         const lab::RunCheckpoints& checkpoints = {}, const lab::StalkObserver& on_stalk = {}) {
  std::printf("%s: blade %.3f m/s (ramped over the first %.2f mm), stroke %.1f mm, wedge %.0f deg, thickness "
              "%.2f mm, mass scaling x%g, local damping %.2f, bond torque feedback %s\n",
              label, spec.blade_speed, spec.effective_ramp() * 1e3, spec.stroke * 1e3,
              units::degrees(spec.rig.blade.wedge_angle), spec.rig.blade.thickness * 1e3,
              spec.stalk.density_scale, spec.local_damping, spec.bond_torque_feedback ? "on" : "off");
  std::fflush(stdout);
  lab::ShearObserver obs;
  obs.progress = [](double f, const lab::ShearResult& r) {
    const double force = r.curve.empty() ? 0.0 : r.curve.back().force;
    const double travel = r.curve.empty() ? 0.0 : r.curve.back().travel;
    const char* cut = r.severed ? "  SEVERED" : "";
    print_stroke_progress(f, travel, force, r.broken_bonds, r.wall_s, cut);
  };
  obs.step = with_poll(on_step, poll);
  obs.stalk = on_stalk;
  return lab::run_shear(spec, obs, checkpoints);
}

}  // namespace

int run_shear_command(const ShearOptions& opt) {
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  const fs::path out = opt.out;
  if (refuse_mass_scaling_check(opt.check_mass_scaling, opt.spec.stalk)) return 2;
  ensure_directory(out);
  if (prepare_checkpointed_run(out, "shear", opt.checkpoint)) return 0;
  const lab::ShearSpec& spec = opt.spec;
  const auto stalk_line = [&](const dem::StalkModel& built) { print_stalk(spec.stalk, built, opt.stalk_source); };
  RunFrames frames(opt.out, opt.frames, spec.stroke, "shear test");
  const lab::ShearResult r = [&] {
    const StopSignals signals(opt.checkpoint.save_on_signal);  // the main run only: the checks after it restart
    return run_one(spec, "shear test", opt.poll, frames.observer(), run_checkpoints(out, opt.checkpoint, signals.flag()),
                   stalk_line);
  }();
  frames.finish();
  if (r.resumed_from_step >= 0)
    std::printf("continued from the checkpoint at stroke step %lld\n", static_cast<long long>(r.resumed_from_step));
  print_run_stats(r.dt, r.time_step, static_cast<long long>(r.steps), r.threads, r.wall_s, r.kinetic_to_work_max,
                  r.kinetic_to_work_to_peak_max);
  std::printf("F_max  = %.3f N at %.2f mm of blade travel, %s peak   (paper: %.2f N measured)\n", r.f_max,
              r.travel_at_f_max * 1e3, spec.raw_peak ? "raw" : "filtered", lab::kPaperShearForce);
  print_peaks(r.filtered, lab::peak_filter_description(spec.peak_filter_window, spec.stroke, spec.curve_points),
              r.f_max_raw, r.travel_at_f_max_raw);
  std::printf("energy = %.3f mJ (blade work over the stroke)\n", r.energy * 1e3);
  if (r.severed)
    std::printf("severed at %.2f mm of travel (t = %.4f s)\n", r.travel_at_severance * 1e3, r.time_at_severance);
  else
    std::printf("not severed within the %.1f mm stroke\n", spec.stroke * 1e3);
  print_bonds(r.utilisation_at_f_max, r.broken_bonds, r.broken_by_mode);
  std::printf("; crush zone %.2f mm wide\n", r.crush_zone_width * 1e3);

  nlohmann::json summary = r.summary(spec);
  if (opt.check_rate) {
    lab::ShearSpec half = spec;
    half.blade_speed = 0.5 * spec.blade_speed;
    const lab::ShearResult h = run_one(half, "rate check (half speed)", opt.poll);
    const double change = (h.f_max - r.f_max) / r.f_max;
    std::printf("rate check: F_max %.3f N at %.3f m/s vs %.3f N at %.3f m/s: change %+.2f %%\n", h.f_max,
                half.blade_speed, r.f_max, spec.blade_speed, 100.0 * change);
    summary["rate_check"] = {{"blade_speed_m_per_s", half.blade_speed},
                             {"F_max_N", h.f_max},
                             {"F_max_raw_N", h.f_max_raw},
                             {"energy_J", h.energy},
                             {"severed", h.severed},
                             {"kinetic_to_work_max", h.kinetic_to_work_max},
                             {"kinetic_to_work_to_peak_max", h.kinetic_to_work_to_peak_max},
                             {"quasi_static", h.quasi_static},
                             {"F_max_relative_change", change},
                             {"wall_s", h.wall_s}};
  }
  if (opt.check_mass_scaling)
    summary["mass_scaling_check"] = mass_scaling_check(
        spec, r, [&opt](const lab::ShearSpec& s, const char* label) { return run_one(s, label, opt.poll); });
  summary["version"] = STALKLAB_VERSION;
  summary["stalk_parameters"] = opt.stalk_source;
  char title[200];
  std::snprintf(title, sizeof title, "shear: F_max %.2f N (paper 8.62 N), %s", r.f_max,
                r.severed ? "severed" : "not severed");
  write_run_outputs(out, curve_csv(r), r.breaks, summary, title, "blade travel [mm]");
  remove_checkpoints(out);
  return 0;
}

}  // namespace stalklab::app
