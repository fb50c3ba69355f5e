#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "apps/commands.h"
#include "apps/output.h"
#include "apps/protocol_output.h"

namespace stalklab::app {
namespace {

std::string curve_csv(const lab::TensileResult& r) {
  std::ostringstream os;
  os << "grip_travel_m,force_N,stress_Pa,gauge_strain,lateral_strain,kinetic_J,grip_work_J,broken_bonds,"
        "force_interval_mean_N\n";
  os.precision(9);
  for (const auto& p : r.curve)
    os << p.travel << ',' << p.force << ',' << p.stress << ',' << p.strain << ',' << p.lateral_strain << ','
       << p.kinetic << ',' << p.work << ',' << p.broken << ',' << p.force_mean << '\n';
  return os.str();
}

}  // namespace

int run_tensile_command(const TensileOptions& opt) {
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  const std::filesystem::path out = opt.out;
  ensure_directory(out);
  const lab::TensileSpec& spec = opt.spec;
  std::printf("uniaxial tension: %.1f mm segment, grips %.1f mm at each end, grip speed %.3f m/s to a strain of %.2g, "
              "local damping %.2f, bond torque feedback %s\n",
              spec.stalk.length * 1e3, spec.grip_length * 1e3, spec.speed, spec.strain, spec.local_damping,
              spec.bond_torque_feedback ? "on" : "off");
  std::fflush(stdout);
  const auto stalk_line = [&](const dem::StalkModel& built) { print_stalk(spec.stalk, built, opt.stalk_source); };
  const lab::TensileResult r = lab::run_tensile(
      spec,
      [](double f, const lab::TensileResult& s) {
        const double travel = s.curve.empty() ? 0.0 : s.curve.back().travel;
        const double force = s.curve.empty() ? 0.0 : s.curve.back().force;
        print_stroke_progress(f, travel, force, s.broken_bonds, s.wall_s);
      },
      with_poll({}, opt.poll), stalk_line);
  std::fprintf(stderr, "\n");
  print_run_stats(r.dt, r.time_step, static_cast<long long>(r.steps), r.threads, r.wall_s, r.kinetic_to_work_max,
                  r.kinetic_to_work_to_peak_max);
  std::printf("E  = %.4g MPa from the gauge strain over %.2f mm (R^2 %.5f), %.4g MPa from the grips' travel over their "
              "%.2f mm gap   (paper: %.0f MPa)\n",
              r.youngs_modulus * 1e-6, r.gauge_length * 1e3, r.youngs_modulus_r2, r.youngs_modulus_grips * 1e-6,
              r.grip_gap * 1e3, lab::kPaperYoungsModulus * 1e-6);
  std::printf("nu = %.3f   (paper: %.2f)\n", r.poisson_ratio, lab::kPaperPoissonRatio);
  if (r.broken_bonds > 0)
    std::printf("%d bonds broke: the strain is past the elastic range (--strain smaller)\n", r.broken_bonds);
  nlohmann::json summary = r.summary(spec);
  summary["version"] = STALKLAB_VERSION;
  summary["stalk_parameters"] = opt.stalk_source;
  char title[200];
  std::snprintf(title, sizeof title, "uniaxial tension: E %.1f MPa (paper 325 MPa), nu %.3f", r.youngs_modulus * 1e-6,
                r.poisson_ratio);
  write_run_outputs(out, curve_csv(r), r.breaks, summary, title, "grip travel [mm]");
  return 0;
}

}  // namespace stalklab::app
