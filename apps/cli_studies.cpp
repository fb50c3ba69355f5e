// The options of the study and tool commands: calibrate, validate, render, crosscheck, bench, rsm, mesh, tool
// (apps/cli.h).
#include <string>
#include <vector>

#include "apps/cli.h"
#include "apps/output.h"
#include "lab/stalk_params.h"

namespace stalklab::app {
namespace {

const char* const kZeroSpeedHelp =
    "each bending response is the linear zero-speed limit 2 sigma_c(v/2) - sigma_c(v) of runs at the probe speed "
    "and half of it (three times the bending cost; README \"Three-point bending protocol\")";
constexpr const char* kAcceptDynamicHelp =
    "use runs whose kinetic/work exceeds the quasi-static bound up to the peak (summary quasi_static: false) "
    "instead of recording them as failed";

// "on", "off", "on,off": the torque-feedback settings in the order they run (on first).
std::vector<bool> feedback_settings(const std::string& text) {
  std::vector<bool> v;
  if (text.find("on") != std::string::npos) v.push_back(true);
  if (text.find("off") != std::string::npos) v.push_back(false);
  return v;
}

}  // namespace

// ---- calibrate, validate ----
void add_calibrate_options(CLI::App* cmd, CalibrateOptions& o) {
  cmd->add_option("what", o.what,
                  "bending | shear | all (the response surfaces and the direct search), elasticity (k_n, k_t to the "
                  "tensile modulus) | targets (the modulus, then the bending strength by the strength level; the "
                  "shear force verified)")
      ->capture_default_str()->check(CLI::IsMember({"bending", "shear", "all", "elasticity", "targets"}));
  cmd->add_option("--out", o.out, "output folder (report.md, calibration.json, designs, plots, runs/)")
      ->capture_default_str();
  add_engine_options(cmd, o.run);  // each stage's batch of runs is one Slurm job array
  cmd->add_option_function<std::string>(
         "--torque-feedback", [&o](const std::string& v) { o.feedback = feedback_settings(v); },
         "bond torque feedback settings to calibrate: on | off | on,off")
      ->default_str("on")->check(CLI::IsMember({"on", "off", "on,off", "off,on"}));
  cmd->add_option("--bending-centre-runs", o.bending_centre, "centre runs of the Box-Behnken design")
      ->capture_default_str()->check(CLI::Range(2, 20));
  cmd->add_option("--shear-centre-runs", o.shear_centre, "centre runs of the 3x3 shear design")
      ->capture_default_str()->check(CLI::Range(2, 20));
  cmd->add_option("--direct-seeds", o.direct_seeds, "packings averaged per direct-search evaluation")
      ->capture_default_str()->check(CLI::Range(1, 20));
  cmd->add_option("--max-evaluations", o.max_evaluations,
                  "direct-search budget (simulator evaluations; 0 skips the direct search)")
      ->capture_default_str()->check(CLI::Range(0, 200));
  cmd->add_flag("--direct-only", o.direct_only,
                "skip the response-surface stages: direct search on the simulator from the starting stalk file "
                "(multipliers 0.4-2.5; needs 'all' and --max-evaluations > 0)");
  cmd->add_flag("--verify-only", o.verify_only,
                "no designs and no search: verify the starting stalk file's bond set as it is (packings, rate "
                "check) and write it when it passes; runs that `validate --stalk` finished in the same --out "
                "are reused");
  cmd->add_option("--stalk", o.stalk_file, "starting stalk file, passed as it is to every run (default: the "
                                           "default stalk, copied to OUT/start_stalk.toml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--verify-seeds", o.verify_seeds, "packings of the verification runs")->capture_default_str()
      ->check(CLI::Range(2, 50));
  cmd->add_option("--elasticity-seeds", o.elasticity_seeds,
                  "elasticity and targets: packings of every tensile evaluation of the stiffness multiplier, and at least "
                  "as many in the tensile verification")
      ->capture_default_str()->check(CLI::Range(1, 20));
  cmd->add_flag("--fit-poisson", o.fit_poisson,
                "elasticity and targets: first k_t alone to Poisson's ratio 0.26 (the ratio k_t/k_n sets it), then the "
                "stiffness pair to the modulus");
  cmd->add_option("--strength-seeds", o.strength_seeds,
                  "targets: packings of every bending evaluation of the strength multiplier")
      ->capture_default_str()->check(CLI::Range(1, 20));
  cmd->add_option("--zone-radius-mm", o.zone_radius_mm,
                  "targets: the fine zone's particle radius the zone stage starts from [mm], which it then fits to the "
                  "blade force (default: the start stalk's zone, else " + format_number(kDefaultZoneRadiusMm) +
                  " mm, width 1 mm, graded over 0.5 mm, mass-scaled; 0: no zone stage, the shear force verified on the stalk as it is)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--scale-evaluations", o.scale_evaluations,
                  "elasticity and targets: evaluations of each multiplier's power-law search at most")
      ->capture_default_str()->check(CLI::Range(1, 20));
  cmd->add_flag("!--no-rate-check", o.check_rate, "skip the half-speed rerun of the verification");
  cmd->add_flag("--bending-zero-speed", o.protocol.bending_zero_speed, kZeroSpeedHelp);
  cmd->add_flag("--accept-non-quasi-static", o.protocol.accept_non_quasi_static, kAcceptDynamicHelp);
  cmd->add_option("--levels-bending", o.levels_bending,
                  "bending factor levels (CSV code,kn_N_per_m3,kt_N_per_m3,Rj_m; e.g. the paper's Table 3)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--levels-shear", o.levels_shear, "shear factor levels (CSV code,sigma_max_Pa,tau_max_Pa)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--write", o.write_file, "parameter file to write when verified (default: " +
                                               lab::default_stalk_file().string() +
                                               "; elasticity writes only a file named here)");
  cmd->add_flag("!--no-write", o.write, "do not write the parameter file");
  cmd->add_flag("--write-unverified", o.write_unverified,
                "write the parameter file even when verification fails (it says verified = \"no\", and every run "
                "that uses it says so)");
}

void add_validate_options(CLI::App* cmd, ValidateOptions& o) {
  cmd->add_option("--out", o.out, "output folder (validate.json, runs/)")->capture_default_str();
  cmd->add_option("-j,--jobs", o.run.jobs, "simulations at a time (one thread each)")->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_option("--checkpoint-every-s", o.run.checkpoint_every_s,
                  "every run writes a checkpoint this often [s of wall time], and a rerun continues a killed run "
                  "from it (0: none)")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--seeds", o.seeds, "packing seeds 1..N")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->add_option_function<std::string>(
         "--torque-feedback", [&o](const std::string& v) { o.torque_feedback = v == "on"; }, "on | off")
      ->default_str("on")->check(CLI::IsMember({"on", "off"}));
  cmd->add_option("--stalk", o.stalk_file, "stalk parameter file (default: the default stalk)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", o.json_only, "print only the JSON object on stdout");
  cmd->add_flag("--bending-zero-speed", o.protocol.bending_zero_speed, kZeroSpeedHelp);
  cmd->add_flag("--accept-non-quasi-static", o.protocol.accept_non_quasi_static, kAcceptDynamicHelp);
}

// ---- gap ----
void add_gap_diagnose_options(CLI::App* cmd, GapDiagnoseOptions& o) {
  cmd->add_option("manifest", o.manifest, "dataset manifest (CSV: sample, test, file or F_max_N / sigma_c_MPa, metadata, "
                  "covariates; docs/gap.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o.out, "output folder (report.md, diagnosis.json, figures, runs/)")->capture_default_str();
  cmd->add_flag("--json", o.json, "print only the JSON object on stdout");
  cmd->add_option("--calibrate-on", o.calibrate_on, "COLUMN=VALUE: recalibrate the base model on those samples and "
                  "diagnose the rest (e.g. batch=A)");
  cmd->add_option("--effects", o.effects, "candidates to try, comma-separated (default: all): geometry, covariate:NAME, "
                  "second_population, weibull_scatter, rate, taper, ovality, uniform_strength");
  cmd->add_option("--stalk", o.stalk_file, "base stalk parameter file (default: the default stalk)")->check(CLI::ExistingFile);
  cmd->add_option_function<double>("--particle-radius-mm", [&o](double v) { o.particle_radius = v * 1e-3; },
                                   "particle radius of the diagnosis's model [mm]")
      ->default_str("0.35")->check(CLI::Range(0.1, 2.0));
  cmd->add_option("--packings", o.packings, "packing seeds of the surrogate (1..N)")->capture_default_str()->check(CLI::Range(2, 50));
  cmd->add_option("-j,--jobs", o.jobs, "engine runs at a time (one thread each)")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--bootstrap", o.bootstrap, "bootstrap resamples")->capture_default_str()->check(CLI::Range(100, 100000));
  cmd->add_option("--seed", o.seed, "seed of the bootstrap and permutation tests")->capture_default_str();
  cmd->add_flag("--decoy", o.decoy, "also try the uniform strength scale (absorbed by the base calibration)");
  cmd->add_option("--calibration-sd", o.calibration_sd, "trust in the model's calibration: SD of a prior on the "
                  "recalibration's ln stiffness and ln strength (0: recalibrate freely)")->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
}

void add_gap_blindtest_options(CLI::App* cmd, GapBlindtestOptions& o) {
  cmd->add_option("--out", o.out, "output folder (blindtest.json, blindtest.md, trial_*/, runs/); a rerun resumes")
      ->capture_default_str();
  cmd->add_option("--trials", o.trials, "trials")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--samples", o.samples, "samples per trial")->capture_default_str()->check(CLI::Range(5, 1000));
  cmd->add_option("--seed", o.seed, "seed of the truth generator")->capture_default_str();
  cmd->add_flag("--hard", o.hard, "the truth at 0.85 of the model's particle size (scored apart)");
  cmd->add_option("--packings", o.packings, "packing seeds of the diagnoser's surrogate")->capture_default_str()
      ->check(CLI::Range(2, 50));
  cmd->add_option("-j,--jobs", o.jobs, "engine runs at a time (one thread each)")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--hidden", o.hidden, "hidden effects to draw from, comma-separated (default: none 20 %, the decoy 10 %, "
                  "covariate:moisture, second_population, weibull_scatter, rate, taper, ovality)");
  cmd->add_option_function<double>("--particle-radius-mm", [&o](double v) { o.particle_radius = v * 1e-3; },
                                   "particle radius of the model [mm]")
      ->default_str("0.35")->check(CLI::Range(0.1, 2.0));
  cmd->add_flag("--json", o.json, "print only the JSON object on stdout");
}

// ---- render ----
void add_render_options(CLI::App* cmd, RenderCli& c) {
  render::RenderRunOptions& o = c.options;
  cmd->add_option("run_dir", c.run_dir, "a run folder written with --frames or --frame-every-mm")->required();
  cmd->add_option("--out", c.out, "output folder (default RUN_DIR/frames_<camera>_<colour>[_cut])");
  cmd->add_option("--camera", c.camera, "side | end | iso | follow")->capture_default_str()
      ->check(CLI::IsMember({"side", "end", "iso", "follow"}));
  cmd->add_option("--color-by", c.color_by, "group | damage | stress | speed")->capture_default_str()
      ->check(CLI::IsMember({"group", "damage", "stress", "speed"}));
  cmd->add_flag("--cutaway", o.settings.cutaway, "remove the camera's half of the stalk");
  cmd->add_option("--width", o.settings.width, "[px]")->capture_default_str()->check(CLI::Range(16, 8192));
  cmd->add_option("--height", o.settings.height, "[px]")->capture_default_str()->check(CLI::Range(16, 8192));
  cmd->add_option("--every", o.every, "render every k-th snapshot")->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd->add_flag("--vtk", o.vtk, "also re-export the ParaView files");
  cmd->add_flag("!--no-movie", o.movie, "skip the mp4");
}

render::RenderRunOptions to_render_options(const RenderCli& c) {
  render::RenderRunOptions o = c.options;
  o.settings.camera = render::parse_camera_preset(c.camera);
  o.settings.color_by = render::parse_color_by(c.color_by);
  o.out = c.out;
  return o;
}

// ---- crosscheck edem ----
void add_crosscheck_edem_options(CLI::App* cmd, CrosscheckCli& c) {
  CrosscheckOptions& o = c.options;
  cmd->add_option("--out", o.out, "output folder (runs are cached in OUT/runs)")->capture_default_str();
  cmd->add_option("--reference", o.settings.reference_dir, "folder of the paper's tables")->capture_default_str();
  c.fields.number(cmd, "--particle-radius-mm", kMillimetres, STALKLAB_FIELD(particle_radius), o.settings,
                  "particle radius of the cross-check stalk [mm]")->check(CLI::PositiveNumber);
  cmd->add_option("--torque-feedback", c.feedback, "on, off or on,off")->capture_default_str()
      ->check(CLI::IsMember({"on", "off", "on,off", "off,on"}));
  cmd->add_option("--tests", c.tests, "bending, shear or bending,shear")->capture_default_str()
      ->check(CLI::IsMember({"bending", "shear", "bending,shear", "shear,bending"}));
  cmd->add_option("-j,--jobs", o.jobs, "runs at a time")->capture_default_str()->check(CLI::Range(1, 64));
}

CrosscheckOptions to_crosscheck_options(const CrosscheckCli& c) {
  CrosscheckOptions o = c.options;
  c.fields.apply_all(o.settings);
  o.feedback = feedback_settings(c.feedback);
  o.bending = c.tests.find("bending") != std::string::npos;
  o.shear = c.tests.find("shear") != std::string::npos;
  return o;
}

// ---- bench ----
void add_bench_engine_options(CLI::App* cmd, BenchEngineOptions& o) {
  cmd->add_option("--threads", o.spec.threads, "OpenMP threads (default: all cores)");
  cmd->add_option("--steps", o.spec.steps, "timed steps")->capture_default_str();
  cmd->add_option("--particles", o.particles, "lengthen the stalk to about this many particles");
  cmd->add_flag("--scaling", o.scaling, "also run stalks of 4x and 14x (about 100k) the particles");
  cmd->add_flag("--json", o.json, "one JSON object per run");
  cmd->add_flag("!--scalar", o.spec.vector_kernels, "the scalar bond law for every bond instead of the vector kernel");
}

void add_bench_render_options(CLI::App* cmd, bench::RenderBenchSpec& o) {
  cmd->add_option("--frames", o.frames, "timed frames per case (median)")->capture_default_str();
}

void add_bench_contact_options(CLI::App* cmd, BenchContactOptions& o) {
  cmd->add_option("--steps", o.spec.steps, "timed steps")->capture_default_str();
  cmd->add_flag("--protocols", o.protocols, "also time the default shear and bending tests (minutes)");
}

// ---- rsm ----
void add_rsm_options(CLI::App* cmd, RsmCli& c) {
  lab::RsmCliOptions& o = c.options;
  cmd->add_option("file", o.file, "design table CSV")->required();
  cmd->add_option("--response", o.response, "response column")->required();
  cmd->add_option("--factors", c.factors, "factor columns, comma-separated (e.g. A,B,C)")->required();
  cmd->add_option("--model", o.model, "linear | interaction | quadratic")->capture_default_str()
      ->check(CLI::IsMember({"linear", "interaction", "quadratic"}));
  cmd->add_flag("--json", o.json, "one JSON object: coefficients, anova, r2, r2_adj, r2_pred");
}

lab::RsmCliOptions to_rsm_options(const RsmCli& c) {
  lab::RsmCliOptions o = c.options;
  std::size_t start = 0;
  while (start <= c.factors.size()) {
    const std::size_t comma = c.factors.find(',', start);
    const std::string f = c.factors.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!f.empty()) o.factors.push_back(f);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return o;
}

// ---- mesh, tool check ----
void add_mesh_options(CLI::App* cmd, MeshCli& c) {
  MeshOptions& o = c.options;
  const effectors::RigMeshParams& p = o.params;
  FieldOptions<effectors::RigMeshParams>& f = c.fields;
  cmd->add_option("--out", o.out, "output folder")->capture_default_str();
  std::string names;
  for (const std::string& n : effectors::rig_mesh_names()) names += (names.empty() ? "" : ", ") + n;
  cmd->add_option("--only", o.only, "write only these: " + names)->delimiter(',')
      ->check(CLI::IsMember(effectors::rig_mesh_names()));
  cmd->add_flag("--ascii", o.ascii, "ASCII STL (17 digits) instead of binary (float32)");
  f.number(cmd, "--indenter-radius-mm", kMillimetres, STALKLAB_FIELD(indenter_radius), p,
           "bending indenter nose radius [mm]");
  f.number(cmd, "--indenter-thickness-mm", kMillimetres, STALKLAB_FIELD(indenter_thickness), p,
           "indenter thickness along x [mm] (<= 2 x radius)");
  f.number(cmd, "--indenter-width-mm", kMillimetres, STALKLAB_FIELD(indenter_width), p, "indenter width along y [mm]");
  f.number(cmd, "--indenter-height-mm", kMillimetres, STALKLAB_FIELD(indenter_height), p, "indenter height [mm]");
  f.number(cmd, "--span-mm", kMillimetres, STALKLAB_FIELD(span), p, "bending support span L3 [mm]");
  f.number(cmd, "--support-radius-mm", kMillimetres, STALKLAB_FIELD(support_radius), p, "bending support radius [mm]");
  f.number(cmd, "--support-length-mm", kMillimetres, STALKLAB_FIELD(support_length), p,
           "bending support length along y [mm]");
  f.number(cmd, "--blade-width-mm", kMillimetres, STALKLAB_FIELD(blade_width), p, "shear blade edge length along y [mm]");
  f.number(cmd, "--blade-height-mm", kMillimetres, STALKLAB_FIELD(blade_height), p, "shear blade height [mm]");
  f.number(cmd, "--blade-thickness-mm", kMillimetres, STALKLAB_FIELD(blade_thickness), p,
           "shear blade thickness along x [mm]");
  f.number(cmd, "--edge-radius-mm", kMillimetres, STALKLAB_FIELD(edge_radius), p, "shear blade edge radius [mm] (0 = sharp)");
  f.number(cmd, "--shear-support-length-mm", kMillimetres, STALKLAB_FIELD(shear_support.length), p,
           "shear support length along x [mm]");
  f.number(cmd, "--shear-support-width-mm", kMillimetres, STALKLAB_FIELD(shear_support.width), p,
           "shear support width along y [mm]");
  f.number(cmd, "--shear-support-thickness-mm", kMillimetres, STALKLAB_FIELD(shear_support.thickness), p,
           "shear support thickness [mm]");
  f.number(cmd, "--slot-width-mm", kMillimetres, STALKLAB_FIELD(shear_support.slot_width), p,
           "shear support slot width along x [mm]");
  f.number(cmd, "--wedge-angle-deg", kDegrees, STALKLAB_FIELD(wedge_angle), p, "shear blade included wedge angle [deg]")
      ->check(CLI::Range(0.0, 180.0));
  cmd->add_option("--indenter-segments", o.params.indenter_segments, "facets across the indenter nose")
      ->capture_default_str()->check(CLI::Range(2, 100000));
  cmd->add_option("--support-segments", o.params.support_segments, "facets around each support")
      ->capture_default_str()->check(CLI::Range(3, 100000));
  cmd->add_option("--edge-segments", o.params.edge_segments, "facets across the blade's edge arc")
      ->capture_default_str()->check(CLI::Range(1, 100000));
}

MeshOptions to_mesh_options(const MeshCli& c) {
  MeshOptions o = c.options;
  c.fields.apply_all(o.params);
  return o;
}

void add_tool_check_options(CLI::App* cmd, ToolCheckOptions& o) {
  cmd->add_option("files", o.files, "tool TOML files")->required();
}

}  // namespace stalklab::app
