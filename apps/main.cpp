// stalklab: the command-line tool. Parses argv (CLI11 is used in this file only), converts units at the boundary
// (option names carry their unit when it is not SI), and hands over to the subcommands in apps/cmd_*.cpp.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>

#include "apps/calibrate.h"
#include "apps/cmd_mesh.h"
#include "apps/sweep.h"
#include "bench/render_bench.h"
#include "apps/commands.h"
#include "dem/constants.h"
#include "render/render_run.h"
#include "lab/rsm_cli.h"
#include "lab/stalk_params.h"

namespace {

using namespace stalklab;

// The stalk options of a protocol: the stalk starts from the parameter file (--stalk FILE, else the default
// stalk, lab/stalk_params.h) for the run's torque-feedback setting; options given on the command line override it.
struct StalkCli {
  std::string file;
  double d_mm = 0, l_mm = 0, r_mm = 0, rb_mm = 0, density_scale = 1, kn = 0, kt = 0, sigma = 0, tau = 0;
  double rind_mm = 0, rind_stiffness = 1, rind_strength = 1, axial_deg = 0, axial_stiffness = 1, axial_strength = 1;
  double fine_r_mm = 0, fine_w_mm = 0, fine_t_mm = 0, fine_c_mm = -1, fine_mass = 0;
  std::uint64_t seed = 1;
  std::string packing;
  std::vector<CLI::Option*> given;

  void add(CLI::App* cmd) {
    const dem::StalkSpec s = lab::default_stalk(true);
    d_mm = s.diameter * 1e3, l_mm = s.length * 1e3, r_mm = s.particle_radius * 1e3, rb_mm = s.bond.radius * 1e3;
    density_scale = s.density_scale, kn = s.bond.normal_stiffness, kt = s.bond.shear_stiffness;
    sigma = s.bond.tensile_strength, tau = s.bond.shear_strength, seed = s.seed;
    rind_mm = s.rind_thickness * 1e3, rind_stiffness = s.rind_stiffness_factor, rind_strength = s.rind_strength_factor;
    axial_deg = s.axial_bond_angle * 180.0 / dem::kPi;
    axial_stiffness = s.axial_normal_stiffness_factor, axial_strength = s.axial_tensile_strength_factor;
    packing = s.packing == dem::Packing::kFcc ? "fcc" : "random";
    fine_r_mm = s.fine_radius * 1e3, fine_w_mm = s.fine_width * 1e3, fine_t_mm = s.fine_transition * 1e3;
    fine_c_mm = s.fine_centre < 0.0 ? -1.0 : s.fine_centre * 1e3;
    fine_mass = s.fine_mass_scaling;
    cmd->add_option("--stalk", file, "stalk parameter file (TOML; default: " + lab::default_stalk_file().string() +
                                         " when present)")->check(CLI::ExistingFile);
    given = {
        cmd->add_option("--diameter-mm", d_mm, "stalk diameter [mm]")->capture_default_str()->check(CLI::PositiveNumber),
        cmd->add_option("--length-mm", l_mm, "stalk length [mm]")->capture_default_str()->check(CLI::PositiveNumber),
        cmd->add_option("--particle-radius-mm", r_mm, "particle radius [mm] (not in the paper)")
            ->capture_default_str()->check(CLI::PositiveNumber),
        cmd->add_option("--packing", packing, "fcc | random")->capture_default_str()
            ->check(CLI::IsMember({"fcc", "random"})),
        cmd->add_option("--seed", seed, "seed of the random packing")->capture_default_str(),
        cmd->add_option("--density-scale", density_scale, "mass scaling factor (>= 1)")->capture_default_str()
            ->check(CLI::Range(1.0, 1e6)),
        cmd->add_option("--kn", kn, "bond normal stiffness k_n [N/m^3]")->capture_default_str(),
        cmd->add_option("--kt", kt, "bond shear stiffness k_t [N/m^3]")->capture_default_str(),
        cmd->add_option("--sigma-max", sigma, "bond critical normal stress [Pa]")->capture_default_str(),
        cmd->add_option("--tau-max", tau, "bond critical shear stress [Pa]")->capture_default_str(),
        cmd->add_option("--bond-radius-mm", rb_mm, "bonded disc radius R_B [mm]")->capture_default_str()
            ->check(CLI::PositiveNumber),
        cmd->add_option("--rind-thickness-mm", rind_mm, "rind: particles reaching this close to the surface [mm]")
            ->capture_default_str()->check(CLI::NonNegativeNumber),
        cmd->add_option("--rind-stiffness-factor", rind_stiffness, "rind bonds: k_n, k_t times this (1: homogeneous)")
            ->capture_default_str()->check(CLI::Range(1e-3, 1e3)),
        cmd->add_option("--rind-strength-factor", rind_strength,
                        "rind bonds: sigma_max, tau_max times this (1: homogeneous)")
            ->capture_default_str()->check(CLI::Range(1e-3, 1e3)),
        cmd->add_option("--axial-bond-angle-deg", axial_deg,
                        "axial (fibre) bonds: those within this angle of the stalk axis (0: none)")
            ->capture_default_str()->check(CLI::Range(0.0, 89.999)),
        cmd->add_option("--axial-stiffness-factor", axial_stiffness, "axial bonds: k_n times this")
            ->capture_default_str()->check(CLI::Range(1e-3, 1e3)),
        cmd->add_option("--axial-strength-factor", axial_strength, "axial bonds: sigma_max times this")
            ->capture_default_str()->check(CLI::Range(1e-3, 1e3)),
        cmd->add_option("--fine-radius-mm", fine_r_mm,
                        "fine zone: mean particle radius of a slab at mid-length [mm] (0: none; random packing; its "
                        "bonds keep the modulus)")->capture_default_str()->check(CLI::NonNegativeNumber),
        cmd->add_option("--fine-width-mm", fine_w_mm, "fine zone: width of the slab along the stalk [mm]")
            ->capture_default_str()->check(CLI::PositiveNumber),
        cmd->add_option("--fine-transition-mm", fine_t_mm,
                        "fine zone: grading to the coarse packing on each side [mm] (0: a sharp change)")
            ->capture_default_str()->check(CLI::NonNegativeNumber),
        cmd->add_option("--fine-centre-mm", fine_c_mm, "fine zone: centre of the slab along the stalk [mm] (-1: mid-length)")
            ->capture_default_str()->check(CLI::Range(-1.0, 1e4)),
        cmd->add_option("--fine-mass-scaling", fine_mass,
                        "fine zone: selective mass scaling, 0 (none) to 1 (the zone's time step equals the coarse "
                        "body's); see --check-mass-scaling")->capture_default_str()->check(CLI::Range(0.0, 1.0))};
  }

  // The stalk for a run with this torque-feedback setting; `source` says where its parameters came from.
  dem::StalkSpec resolve(bool torque_feedback, std::string& source) const {
    const lab::StalkParameters p = file.empty() ? lab::default_stalk_parameters() : lab::load_stalk_toml(file);
    dem::StalkSpec s = p.for_feedback(torque_feedback);
    source = p.source;
    if (const auto v = p.provenance.find("verified"); v != p.provenance.end() && v->second != "yes") {
      const auto what = p.provenance.find("verification");
      source += " [calibration NOT verified: " + (what == p.provenance.end() ? std::string("?") : what->second) + "]";
    }
    bool overridden = false;
    auto set = [&](int i, auto& field, auto value) {
      if (given[static_cast<std::size_t>(i)]->count() == 0) return;
      field = value;
      overridden = true;
    };
    set(0, s.diameter, d_mm * 1e-3);
    set(1, s.length, l_mm * 1e-3);
    set(2, s.particle_radius, r_mm * 1e-3);
    set(3, s.packing, packing == "random" ? dem::Packing::kRandomDense : dem::Packing::kFcc);
    set(4, s.seed, seed);
    set(5, s.density_scale, density_scale);
    set(6, s.bond.normal_stiffness, kn);
    set(7, s.bond.shear_stiffness, kt);
    set(8, s.bond.tensile_strength, sigma);
    set(9, s.bond.shear_strength, tau);
    set(10, s.bond.radius, rb_mm * 1e-3);
    set(11, s.rind_thickness, rind_mm * 1e-3);
    set(12, s.rind_stiffness_factor, rind_stiffness);
    set(13, s.rind_strength_factor, rind_strength);
    set(14, s.axial_bond_angle, axial_deg * dem::kPi / 180.0);
    set(15, s.axial_normal_stiffness_factor, axial_stiffness);
    set(16, s.axial_tensile_strength_factor, axial_strength);
    set(17, s.fine_radius, fine_r_mm * 1e-3);
    set(18, s.fine_width, fine_w_mm * 1e-3);
    set(19, s.fine_transition, fine_t_mm * 1e-3);
    set(20, s.fine_centre, fine_c_mm * 1e-3);
    set(21, s.fine_mass_scaling, fine_mass);
    if (overridden) source += ", with command-line overrides";
    return s;
  }
};

// The damping, contact and peak options that bend and shear share (lab::BendSpec, lab::ShearSpec).
template <class Spec>
void add_loading_options(CLI::App* cmd, Spec& spec, double& peak_filter_mm) {
  cmd->add_option("--local-damping", spec.local_damping, "Cundall local damping alpha in [0, 1)")
      ->capture_default_str()->check(CLI::Range(0.0, 0.99));
  cmd->add_flag("--elastic-contacts", spec.elastic_contacts,
                "restitution 1 at every contact (no contact dashpots; for rate studies)");
  cmd->add_option("--peak-filter-mm", peak_filter_mm,
                  "filtered peak: centred moving average over this much tool travel [mm] (0: interval means only)")
      ->capture_default_str()->check(CLI::Range(0.0, 5.0));
  cmd->add_flag("--raw-peak", spec.raw_peak,
                "F_max from the raw samples instead of the filtered peak (the protocol before the filter)");
  cmd->add_option("--dt-s", spec.dt,
                  "time step [s] (0: automatic, the stable limit; a larger one is refused with the numbers)")
      ->capture_default_str()->check(CLI::Range(0.0, 1e-3));
}

void add_frame_options(CLI::App* cmd, app::FrameOptions& f) {
  cmd->add_option("--frames", f.frames, "write this many frames evenly over the stroke (OUT/frames, snapshots, vtk)")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--frame-every-mm", f.every_mm, "one frame per this much tool travel [mm]")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--camera", f.camera, "frames: side | end | iso | follow")->capture_default_str()
      ->check(CLI::IsMember({"side", "end", "iso", "follow"}));
  cmd->add_option("--color-by", f.color_by, "frames: group | damage | stress | speed")->capture_default_str()
      ->check(CLI::IsMember({"group", "damage", "stress", "speed"}));
  cmd->add_flag("--cutaway", f.cutaway, "frames: remove the camera's half of the stalk");
  cmd->add_option("--frame-size", f.width, "frame width [px] (height: 9/16 of it)")->capture_default_str()
      ->check(CLI::Range(16, 8192))->each([&f](const std::string&) { f.height = f.width * 9 / 16; });
}


}  // namespace

int main(int argc, char** argv) {
  // Large per-frame buffers (rendering) and per-run arrays: keep glibc from trimming the heap around them.
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_TOP_PAD, 64 << 20);

  // The default stalk is read from its parameter file before any option is built (the options show its values).
  try {
    (void)lab::default_stalk_parameters();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stalklab: error: %s\n  (the default stalk parameter file: fix it, or point STALKLAB_STALK at "
                         "another)\n", e.what());
    return 2;
  }

  CLI::App app{"StalkLab " STALKLAB_VERSION
               ": a bonded-particle (DEM) sandbox for the cutting and gripping end of fruit-picking robots.\n"
               "The calibrated kiwifruit-stalk model meets test rigs and tools; runs write CSV, JSON and plots."};
  app.require_subcommand(1);
  app.set_version_flag("--version", STALKLAB_VERSION);

  // ---- bend ----
  app::BendOptions bend;
  StalkCli bend_stalk;
  double span_mm = bend.spec.rig.span * 1e3, stroke_mm = bend.spec.stroke * 1e3;
  double speed_mm_per_s = bend.spec.probe_speed * 1e3;
  std::string feedback = "on";
  auto* cmd_bend = app.add_subcommand("bend", "three-point bending of the stalk (paper's P/3PB test)");
  cmd_bend->add_option("--out", bend.out, "output directory")->capture_default_str();
  cmd_bend->add_flag("--check-rate", bend.check_rate, "rerun at half the loading speed and report the change in F_max");
  cmd_bend->add_flag("--check-mass-scaling", bend.check_mass_scaling,
                     "rerun with half the fine zone's mass scaling and report the change in F_max");
  cmd_bend->add_option("--span-mm", span_mm, "support span L3 [mm]")->capture_default_str()->check(CLI::PositiveNumber);
  cmd_bend->add_option("--stroke-mm", stroke_mm, "probe stroke [mm]")->capture_default_str()->check(CLI::PositiveNumber);
  cmd_bend->add_option("--speed-mm-per-s", speed_mm_per_s, "probe speed [mm/s] (quasi-static: see --check-rate)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  bool full_stroke = false;
  cmd_bend->add_flag("--full-stroke", full_stroke,
                     "run the whole stroke (default: end 1 mm after the force has fallen below half its peak)");
  double peak_filter_mm = bend.spec.peak_filter_window * 1e3;
  add_loading_options(cmd_bend, bend.spec, peak_filter_mm);
  cmd_bend->add_option("--torque-feedback", feedback, "apply bond moments to the particles: on | off (EDEM internal)")
      ->capture_default_str()->check(CLI::IsMember({"on", "off"}));
  cmd_bend->add_option("--threads", bend.threads, "OpenMP threads (default: all cores)");
  std::string bend_rig = "mesh";
  cmd_bend->add_option("--rig", bend_rig, "mesh (triangulated supports and probe) | walls (analytic cylinders)")
      ->capture_default_str()->check(CLI::IsMember({"mesh", "walls"}));
  bend_stalk.add(cmd_bend);
  add_frame_options(cmd_bend, bend.frames);

  // ---- shear ----
  app::ShearOptions shear;
  StalkCli shear_stalk;
  double s_stroke_mm = shear.spec.stroke * 1e3, blade_mm_per_s = shear.spec.blade_speed * 1e3;
  double wedge_deg = shear.spec.rig.blade.wedge_angle * 180.0 / dem::kPi;
  double blade_t_mm = shear.spec.rig.blade.thickness * 1e3, edge_r_mm = shear.spec.rig.blade.edge_radius * 1e3;
  double slot_mm = shear.spec.rig.slot * 1e3;
  std::string s_feedback = "on";
  auto* cmd_shear = app.add_subcommand("shear", "shear test of the stalk (paper's P/MORS razor blade)");
  cmd_shear->add_option("--out", shear.out, "output directory")->capture_default_str();
  cmd_shear->add_flag("--check-rate", shear.check_rate, "rerun at half the blade speed and report the change in F_max");
  cmd_shear->add_flag("--check-mass-scaling", shear.check_mass_scaling,
                      "rerun with half the fine zone's mass scaling and report the change in F_max");
  cmd_shear->add_option("--stroke-mm", s_stroke_mm, "blade stroke [mm]")->capture_default_str()->check(CLI::PositiveNumber);
  cmd_shear->add_option("--speed-mm-per-s", blade_mm_per_s, "blade speed [mm/s] (quasi-static: see --check-rate)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd_shear->add_option("--wedge-deg", wedge_deg, "included angle of the blade's bevel [deg]")->capture_default_str()
      ->check(CLI::Range(1.0, 179.0));
  cmd_shear->add_option("--blade-thickness-mm", blade_t_mm, "blade thickness [mm]")->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd_shear->add_option("--edge-radius-mm", edge_r_mm, "blade edge radius [mm] (0 = sharp)")->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  cmd_shear->add_option("--slot-mm", slot_mm, "gap in the support under the blade [mm]")->capture_default_str()
      ->check(CLI::PositiveNumber);
  double s_peak_filter_mm = shear.spec.peak_filter_window * 1e3;
  add_loading_options(cmd_shear, shear.spec, s_peak_filter_mm);
  cmd_shear->add_option("--torque-feedback", s_feedback, "apply bond moments to the particles: on | off (EDEM internal)")
      ->capture_default_str()->check(CLI::IsMember({"on", "off"}));
  cmd_shear->add_option("--threads", shear.threads, "OpenMP threads (default: all cores)");
  shear_stalk.add(cmd_shear);
  add_frame_options(cmd_shear, shear.frames);

  // ---- pick, compare ----
  app::PickOptions pick;
  std::string pick_design;
  double pk_wedge = 0, pk_edge = 0, pk_slide = 0, pk_speed = 0, pk_grip = 0, pk_r = 0;
  std::uint64_t pk_seed = 0;
  auto* cmd_pick = app.add_subcommand("pick", "one cutter design in the picking pose: the stalk hanging from the vine, "
                                              "the fruit (Bullet rigid body), the gripper, the cutters (design TOML)");
  cmd_pick->add_option("design", pick_design, "design file (TOML; see examples/designs/; default: the bundled "
                                              "straight_push.toml)")->check(CLI::ExistingFile);
  cmd_pick->add_option("--design", pick_design, "the same as the positional design file (for sweep files)")
      ->check(CLI::ExistingFile);
  cmd_pick->add_option("--out", pick.out, "output folder")->capture_default_str();
  cmd_pick->add_option("--threads", pick.threads, "OpenMP threads (default: all cores)");
  cmd_pick->add_flag("--quick", pick.quick, "coarse-stalk preview (particles of 0.35 mm, bonds scaled)");
  auto* o_wedge = cmd_pick->add_option("--wedge-deg", pk_wedge, "included bevel angle of every generated blade [deg]")
      ->check(CLI::Range(1.0, 179.0));
  auto* o_edge = cmd_pick->add_option("--edge-radius-mm", pk_edge, "edge radius of every generated blade [mm]")
      ->check(CLI::Range(0.0, 10.0));
  auto* o_slide = cmd_pick->add_option("--sliding-angle-deg", pk_slide, "edge inclination of inclined blades [deg]")
      ->check(CLI::Range(0.0, 75.0));
  auto* o_speed = cmd_pick->add_option("--blade-speed-mm-per-s", pk_speed,
                                       "peak speed of the lead cutter at the stalk [mm/s]; all cutters scaled alike")
      ->check(CLI::PositiveNumber);
  auto* o_grip = cmd_pick->add_option("--grip-force-n", pk_grip, "the gripper's force limit [N]")->check(CLI::PositiveNumber);
  auto* o_r = cmd_pick->add_option("--particle-radius-mm", pk_r, "stalk particle radius [mm] (bonds scaled with it)")
      ->check(CLI::Range(0.05, 2.0));
  auto* o_seed = cmd_pick->add_option("--seed", pk_seed, "packing seed");
  add_frame_options(cmd_pick, pick.frames);

  app::CompareOptions cmp;
  auto* cmd_cmp = app.add_subcommand("compare", "run cutter designs side by side in the picking pose and rank them "
                                                "(the main job; default: the bundled designs in examples/designs/)");
  cmd_cmp->add_option("designs", cmp.designs, "design files (TOML)")->check(CLI::ExistingFile);
  cmd_cmp->add_option("--out", cmp.out, "report folder (results.csv, report.md, plots, designs/)")->capture_default_str();
  cmd_cmp->add_option("-j,--jobs", cmp.jobs, "designs at a time (one thread each)")->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd_cmp->add_flag("--quick", cmp.quick, "coarse-stalk preview (a few minutes on 2 cores)");
  cmd_cmp->add_option("--frames", cmp.frames, "frames per design (0: none)")->capture_default_str()
      ->check(CLI::Range(0, 1000));

  // ---- sweep ----
  std::string sweep_file;
  app::SweepOptions sweep_opt;
  auto* cmd_sweep = app.add_subcommand("sweep", "run a protocol over design parameters (grid, Latin hypercube, stalk "
                                                "variants, packing repeats) as parallel processes; resumable");
  cmd_sweep->add_option("file", sweep_file, "sweep file (TOML; see examples/sweeps/)")->required()->check(CLI::ExistingFile);
  cmd_sweep->add_option("--out", sweep_opt.out, "output folder (results.csv, summary.md, points/)")->capture_default_str();
  cmd_sweep->add_option("-j,--jobs", sweep_opt.jobs, "runs at a time (one thread each)")->capture_default_str()
      ->check(CLI::Range(1, 256));

  // ---- calibrate ----
  app::CalibrateOptions cal;
  std::string cal_feedback = "on";
  auto* cmd_cal = app.add_subcommand(
      "calibrate", "calibrate the bond parameters against the paper's bending strength and shear force (designs of "
                   "experiments, response surfaces, direct search, verification); writes the default stalk file");
  cmd_cal->add_option("what", cal.what, "bending | shear | all")->capture_default_str()
      ->check(CLI::IsMember({"bending", "shear", "all"}));
  cmd_cal->add_option("--out", cal.out, "output folder (report.md, calibration.json, designs, plots, runs/)")
      ->capture_default_str();
  cmd_cal->add_option("-j,--jobs", cal.jobs, "simulations at a time (one thread each)")->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd_cal->add_option("--torque-feedback", cal_feedback, "bond torque feedback settings to calibrate: on | off | on,off")
      ->capture_default_str()->check(CLI::IsMember({"on", "off", "on,off", "off,on"}));
  cmd_cal->add_option("--bending-centre-runs", cal.bending_centre, "centre runs of the Box-Behnken design")
      ->capture_default_str()->check(CLI::Range(2, 20));
  cmd_cal->add_option("--shear-centre-runs", cal.shear_centre, "centre runs of the 3x3 shear design")
      ->capture_default_str()->check(CLI::Range(2, 20));
  cmd_cal->add_option("--direct-seeds", cal.direct_seeds, "packings averaged per direct-search evaluation")
      ->capture_default_str()->check(CLI::Range(1, 20));
  cmd_cal->add_option("--max-evaluations", cal.max_evaluations,
                      "direct-search budget (simulator evaluations; 0 skips the direct search)")
      ->capture_default_str()->check(CLI::Range(0, 200));
  cmd_cal->add_flag("--direct-only", cal.direct_only,
                    "skip the response-surface stages: direct search on the simulator from the starting stalk file "
                    "(multipliers 0.4-2.5; needs 'all' and --max-evaluations > 0)");
  cmd_cal->add_flag("--verify-only", cal.verify_only,
                    "no designs and no search: verify the starting stalk file's bond set as it is (packings, rate "
                    "check) and write it when it passes; runs that `validate --stalk` finished in the same --out "
                    "are reused");
  cmd_cal->add_option("--stalk", cal.stalk_file, "starting stalk file, passed as it is to every run (default: the "
                                                 "default stalk, copied to OUT/start_stalk.toml)")
      ->check(CLI::ExistingFile);
  cmd_cal->add_option("--verify-seeds", cal.verify_seeds, "packings of the verification runs")->capture_default_str()
      ->check(CLI::Range(2, 50));
  cmd_cal->add_flag("!--no-rate-check", cal.check_rate, "skip the half-speed rerun of the verification");
  const char* zero_speed_help =
      "each bending response is the linear zero-speed limit 2 sigma_c(v/2) - sigma_c(v) of runs at the probe speed "
      "and half of it (three times the bending cost; README \"Three-point bending protocol\")";
  cmd_cal->add_flag("--bending-zero-speed", cal.protocol.bending_zero_speed, zero_speed_help);
  cmd_cal->add_option("--levels-bending", cal.levels_bending,
                      "bending factor levels (CSV code,kn_N_per_m3,kt_N_per_m3,Rj_m; e.g. the paper's Table 3)")
      ->check(CLI::ExistingFile);
  cmd_cal->add_option("--levels-shear", cal.levels_shear, "shear factor levels (CSV code,sigma_max_Pa,tau_max_Pa)")
      ->check(CLI::ExistingFile);
  cmd_cal->add_option("--write", cal.write_file, "parameter file to write when verified (default: " +
                                                    lab::default_stalk_file().string() + ")");
  cmd_cal->add_flag("!--no-write", cal.write, "do not write the parameter file");
  cmd_cal->add_flag("--write-unverified", cal.write_unverified,
                    "write the parameter file even when verification fails (it says verified = \"no\", and every run "
                    "that uses it says so)");

  // ---- validate ----
  app::ValidateOptions val;
  std::string val_feedback = "on";
  auto* cmd_val = app.add_subcommand("validate", "bending strength and maximum shear force of the default stalk with "
                                                 "their scatter over packing seeds (JSON)");
  cmd_val->add_option("--out", val.out, "output folder (validate.json, runs/)")->capture_default_str();
  cmd_val->add_option("-j,--jobs", val.jobs, "simulations at a time (one thread each)")->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd_val->add_option("--seeds", val.seeds, "packing seeds 1..N")->capture_default_str()->check(CLI::Range(1, 100));
  cmd_val->add_option("--torque-feedback", val_feedback, "on | off")->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  cmd_val->add_option("--stalk", val.stalk_file, "stalk parameter file (default: the default stalk)")
      ->check(CLI::ExistingFile);
  cmd_val->add_flag("--json", val.json_only, "print only the JSON object on stdout");
  cmd_val->add_flag("--bending-zero-speed", val.protocol.bending_zero_speed, zero_speed_help);

  // ---- render ----
  render::RenderRunOptions rr;
  std::string rr_dir, rr_out, rr_camera = "side", rr_color = "group";
  auto* cmd_render = app.add_subcommand("render", "re-render a run's saved snapshots with other settings");
  cmd_render->add_option("run_dir", rr_dir, "a run folder written with --frames or --frame-every-mm")->required();
  cmd_render->add_option("--out", rr_out, "output folder (default RUN_DIR/frames_<camera>_<colour>[_cut])");
  cmd_render->add_option("--camera", rr_camera, "side | end | iso | follow")->capture_default_str()
      ->check(CLI::IsMember({"side", "end", "iso", "follow"}));
  cmd_render->add_option("--color-by", rr_color, "group | damage | stress | speed")->capture_default_str()
      ->check(CLI::IsMember({"group", "damage", "stress", "speed"}));
  cmd_render->add_flag("--cutaway", rr.settings.cutaway, "remove the camera's half of the stalk");
  cmd_render->add_option("--width", rr.settings.width, "[px]")->capture_default_str()->check(CLI::Range(16, 8192));
  cmd_render->add_option("--height", rr.settings.height, "[px]")->capture_default_str()->check(CLI::Range(16, 8192));
  cmd_render->add_option("--every", rr.every, "render every k-th snapshot")->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd_render->add_flag("--vtk", rr.vtk, "also re-export the ParaView files");
  cmd_render->add_flag("!--no-movie", rr.movie, "skip the mp4");

  // ---- crosscheck ----
  app::CrosscheckOptions cross;
  double cross_r_mm = cross.settings.particle_radius * 1e3;
  std::string cross_feedback = "on,off", cross_tests = "bending,shear";
  auto* cmd_cross = app.add_subcommand("crosscheck", "rerun published results of other DEM codes");
  cmd_cross->require_subcommand(1);
  auto* cmd_cross_edem = cmd_cross->add_subcommand(
      "edem", "the paper's EDEM design points (Tables 4 and 7) with StalkLab's bend and shear protocols");
  cmd_cross_edem->add_option("--out", cross.out, "output folder (runs are cached in OUT/runs)")->capture_default_str();
  cmd_cross_edem->add_option("--reference", cross.settings.reference_dir, "folder of the paper's tables")
      ->capture_default_str();
  cmd_cross_edem->add_option("--particle-radius-mm", cross_r_mm, "particle radius of the cross-check stalk [mm]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd_cross_edem->add_option("--torque-feedback", cross_feedback, "on, off or on,off")->capture_default_str()
      ->check(CLI::IsMember({"on", "off", "on,off", "off,on"}));
  cmd_cross_edem->add_option("--tests", cross_tests, "bending, shear or bending,shear")->capture_default_str()
      ->check(CLI::IsMember({"bending", "shear", "bending,shear", "shear,bending"}));
  cmd_cross_edem->add_option("-j,--jobs", cross.jobs, "runs at a time")->capture_default_str()->check(CLI::Range(1, 64));

  // ---- bench ----
  auto* cmd_bench = app.add_subcommand("bench", "benchmarks (never part of the test suite)");
  cmd_bench->require_subcommand(1);
  app::BenchEngineOptions be;
  auto* cmd_bench_engine = cmd_bench->add_subcommand(
      "engine", "the peer benchmark case (../shared/peers): 7119-particle FCC stalk, 37040 bonds, three-point rig, dt 1e-7 s");
  cmd_bench_engine->add_option("--threads", be.spec.threads, "OpenMP threads (default: all cores)");
  cmd_bench_engine->add_option("--steps", be.spec.steps, "timed steps")->capture_default_str();
  cmd_bench_engine->add_option("--particles", be.particles, "lengthen the stalk to about this many particles");
  cmd_bench_engine->add_flag("--scaling", be.scaling, "also run stalks of 4x and 14x (about 100k) the particles");
  cmd_bench_engine->add_flag("--json", be.json, "one JSON object per run");
  cmd_bench_engine->add_flag("!--scalar", be.spec.vector_kernels,
                             "the scalar bond law for every bond instead of the vector kernel");
  bench::RenderBenchSpec br;
  auto* cmd_bench_render = cmd_bench->add_subcommand("render", "frame time at 1280x720 for 20k and 100k particles");
  cmd_bench_render->add_option("--frames", br.frames, "timed frames per case (median)")->capture_default_str();
  app::BenchContactOptions bc;
  auto* cmd_bench_contact = cmd_bench->add_subcommand(
      "contact", "particle-mesh contact cost: a particle bed on a 12- and a 50k-triangle plate");
  cmd_bench_contact->add_option("--steps", bc.spec.steps, "timed steps")->capture_default_str();
  cmd_bench_contact->add_flag("--protocols", bc.protocols, "also time the default shear and bending tests (minutes)");

  // ---- rsm ----
  lab::RsmCliOptions rsm;
  std::string factors;
  auto* cmd_rsm = app.add_subcommand("rsm", "fit a response surface to a design table (CSV; # starts a comment)");
  cmd_rsm->add_option("file", rsm.file, "design table CSV")->required();
  cmd_rsm->add_option("--response", rsm.response, "response column")->required();
  cmd_rsm->add_option("--factors", factors, "factor columns, comma-separated (e.g. A,B,C)")->required();
  cmd_rsm->add_option("--model", rsm.model, "linear | interaction | quadratic")->capture_default_str()
      ->check(CLI::IsMember({"linear", "interaction", "quadratic"}));
  cmd_rsm->add_flag("--json", rsm.json, "one JSON object: coefficients, anova, r2, r2_adj, r2_pred");

  // ---- mesh, tool check ----
  app::MeshOptions mesh;
  effectors::RigMeshParams& rp = mesh.params;
  struct MmOption { const char* name; double* value_si; const char* help; };
  double mm[15];
  const MmOption mm_options[] = {
      {"--indenter-radius-mm", &rp.indenter_radius, "bending indenter nose radius [mm]"},
      {"--indenter-thickness-mm", &rp.indenter_thickness, "indenter thickness along x [mm] (<= 2 x radius)"},
      {"--indenter-width-mm", &rp.indenter_width, "indenter width along y [mm]"},
      {"--indenter-height-mm", &rp.indenter_height, "indenter height [mm]"},
      {"--span-mm", &rp.span, "bending support span L3 [mm]"},
      {"--support-radius-mm", &rp.support_radius, "bending support radius [mm]"},
      {"--support-length-mm", &rp.support_length, "bending support length along y [mm]"},
      {"--blade-width-mm", &rp.blade_width, "shear blade edge length along y [mm]"},
      {"--blade-height-mm", &rp.blade_height, "shear blade height [mm]"},
      {"--blade-thickness-mm", &rp.blade_thickness, "shear blade thickness along x [mm]"},
      {"--edge-radius-mm", &rp.edge_radius, "shear blade edge radius [mm] (0 = sharp)"},
      {"--shear-support-length-mm", &rp.shear_support.length, "shear support length along x [mm]"},
      {"--shear-support-width-mm", &rp.shear_support.width, "shear support width along y [mm]"},
      {"--shear-support-thickness-mm", &rp.shear_support.thickness, "shear support thickness [mm]"},
      {"--slot-width-mm", &rp.shear_support.slot_width, "shear support slot width along x [mm]"}};
  double mesh_wedge_deg = rp.wedge_angle * 180.0 / std::numbers::pi;
  auto* cmd_mesh = app.add_subcommand("mesh", "write the test-rig meshes (bending indenter and supports, P/MORS "
                                              "shear blade and support) and the bundled cutter blades as STL");
  cmd_mesh->add_option("--out", mesh.out, "output folder")->capture_default_str();
  std::string mesh_names;
  for (const std::string& n : effectors::rig_mesh_names()) mesh_names += (mesh_names.empty() ? "" : ", ") + n;
  cmd_mesh->add_option("--only", mesh.only, "write only these: " + mesh_names)->delimiter(',')
      ->check(CLI::IsMember(effectors::rig_mesh_names()));
  cmd_mesh->add_flag("--ascii", mesh.ascii, "ASCII STL (17 digits) instead of binary (float32)");
  for (std::size_t i = 0; i < std::size(mm_options); ++i) {
    mm[i] = *mm_options[i].value_si * 1e3;
    cmd_mesh->add_option(mm_options[i].name, mm[i], mm_options[i].help)->capture_default_str();
  }
  cmd_mesh->add_option("--wedge-angle-deg", mesh_wedge_deg, "shear blade included wedge angle [deg]")
      ->capture_default_str()->check(CLI::Range(0.0, 180.0));
  cmd_mesh->add_option("--indenter-segments", rp.indenter_segments, "facets across the indenter nose")
      ->capture_default_str()->check(CLI::Range(2, 100000));
  cmd_mesh->add_option("--support-segments", rp.support_segments, "facets around each support")
      ->capture_default_str()->check(CLI::Range(3, 100000));
  cmd_mesh->add_option("--edge-segments", rp.edge_segments, "facets across the blade's edge arc")
      ->capture_default_str()->check(CLI::Range(1, 100000));
  // ---- tool check ----
  app::ToolCheckOptions tool_check;
  auto* cmd_tool = app.add_subcommand("tool", "tool descriptions (TOML)");
  cmd_tool->require_subcommand(1);
  auto* cmd_tool_check = cmd_tool->add_subcommand("check", "load and build tool TOML files; print their meshes and motions");
  cmd_tool_check->add_option("files", tool_check.files, "tool TOML files")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    if (cmd_bend->parsed()) {
      bend.spec.rig.span = span_mm * 1e-3;
      bend.spec.stroke = stroke_mm * 1e-3;
      bend.spec.probe_speed = speed_mm_per_s * 1e-3;
      bend.spec.peak_filter_window = peak_filter_mm * 1e-3;
      if (full_stroke) bend.spec.stop_after_failure = -1.0;
      bend.spec.bond_torque_feedback = feedback == "on";
      bend.spec.stalk = bend_stalk.resolve(bend.spec.bond_torque_feedback, bend.stalk_source);
      bend.spec.geometry = bend_rig == "walls" ? lab::RigGeometry::kWalls : lab::RigGeometry::kMesh;
      return app::run_bend_command(bend);
    }
    if (cmd_pick->parsed()) {
      pick.design = pick_design;
      constexpr double deg = dem::kPi / 180.0;
      if (o_wedge->count()) pick.overrides.wedge_angle = pk_wedge * deg;
      if (o_edge->count()) pick.overrides.edge_radius = pk_edge * 1e-3;
      if (o_slide->count()) pick.overrides.sliding_angle = pk_slide * deg;
      if (o_speed->count()) pick.overrides.blade_speed = pk_speed * 1e-3;
      if (o_grip->count()) pick.overrides.grip_force = pk_grip;
      if (o_r->count()) pick.overrides.particle_radius = pk_r * 1e-3;
      if (o_seed->count()) pick.overrides.seed = pk_seed;
      return app::run_pick_command(pick);
    }
    if (cmd_cmp->parsed()) return app::run_compare_command(cmp);
    if (cmd_sweep->parsed()) {
      std::map<std::string, std::set<std::string>> valid;
      for (auto* sub : {cmd_bend, cmd_shear, cmd_pick}) {
        std::set<std::string>& names = valid[sub->get_name()];
        for (const CLI::Option* o : sub->get_options())
          for (const std::string& n : o->get_lnames()) names.insert(n);
      }
      const app::SweepSpec spec = app::load_sweep_toml(sweep_file, valid);
      const app::SweepReport rep = app::run_sweep(spec, sweep_opt);
      return rep.failed == 0 ? 0 : 4;
    }
    if (cmd_cal->parsed()) {
      cal.feedback.clear();
      if (cal_feedback.find("on") != std::string::npos) cal.feedback.push_back(true);
      if (cal_feedback.find("off") != std::string::npos) cal.feedback.push_back(false);
      return app::run_calibrate_command(cal);
    }
    if (cmd_val->parsed()) {
      val.torque_feedback = val_feedback == "on";
      return app::run_validate_command(val);
    }
    if (cmd_render->parsed()) {
      rr.settings.camera = render::parse_camera_preset(rr_camera);
      rr.settings.color_by = render::parse_color_by(rr_color);
      rr.out = rr_out;
      return render::render_run_dir(rr_dir, rr);
    }
    if (cmd_shear->parsed()) {
      shear.spec.stroke = s_stroke_mm * 1e-3;
      shear.spec.blade_speed = blade_mm_per_s * 1e-3;
      shear.spec.peak_filter_window = s_peak_filter_mm * 1e-3;
      shear.spec.rig.blade.wedge_angle = wedge_deg * dem::kPi / 180.0;
      shear.spec.rig.blade.thickness = blade_t_mm * 1e-3;
      shear.spec.rig.blade.edge_radius = edge_r_mm * 1e-3;
      shear.spec.rig.slot = slot_mm * 1e-3;
      shear.spec.bond_torque_feedback = s_feedback == "on";
      shear.spec.stalk = shear_stalk.resolve(shear.spec.bond_torque_feedback, shear.stalk_source);
      return app::run_shear_command(shear);
    }
    if (cmd_mesh->parsed()) {
      for (std::size_t i = 0; i < std::size(mm_options); ++i) *mm_options[i].value_si = mm[i] * 1e-3;
      rp.wedge_angle = mesh_wedge_deg * std::numbers::pi / 180.0;
      return app::run_mesh_command(mesh);
    }
    if (cmd_tool_check->parsed()) return app::run_tool_check_command(tool_check);
    if (cmd_cross_edem->parsed()) {
      cross.settings.particle_radius = cross_r_mm * 1e-3;
      cross.feedback.clear();
      if (cross_feedback.find("on") != std::string::npos) cross.feedback.push_back(true);
      if (cross_feedback.find("off") != std::string::npos) cross.feedback.push_back(false);
      cross.bending = cross_tests.find("bending") != std::string::npos;
      cross.shear = cross_tests.find("shear") != std::string::npos;
      return app::run_crosscheck_command(cross);
    }
    if (cmd_bench_engine->parsed()) return app::run_bench_engine_command(be);
    if (cmd_bench_contact->parsed()) return app::run_bench_contact_command(bc);
    if (cmd_bench_render->parsed()) {
      for (const auto& r : bench::run_render_bench(br)) std::printf("%s\n", r.describe().c_str());
      return 0;
    }
    if (cmd_rsm->parsed()) {
      std::size_t start = 0;
      while (start <= factors.size()) {
        const std::size_t comma = factors.find(',', start);
        const std::string f = factors.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (!f.empty()) rsm.factors.push_back(f);
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
      return lab::run_rsm(rsm, std::cout, std::cerr);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stalklab: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
