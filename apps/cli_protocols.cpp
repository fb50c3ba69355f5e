// The options of the run commands: bend, shear, pick, compare, sweep (apps/cli.h).
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/cli.h"
#include "apps/output.h"
#include "lab/stalk_params.h"

namespace stalklab::app {
namespace {

// A stalk centre typed in mm with -1 for "mid-length" (any negative value in metres means the same).
constexpr Unit kCentreMillimetres{units::mm, [](double m) { return m < 0.0 ? -1.0 : units::to_mm(m); }};

// The damping, contact and peak options that bend and shear share (lab::BendSpec, lab::ShearSpec).
template <class Spec>
void add_loading_options(CLI::App* cmd, Spec& spec, FieldOptions<Spec>& fields) {
  cmd->add_option("--local-damping", spec.local_damping, "Cundall local damping alpha in [0, 1)")
      ->capture_default_str()->check(CLI::Range(0.0, 0.99));
  cmd->add_flag("--elastic-contacts", spec.elastic_contacts,
                "restitution 1 at every contact (no contact dashpots; for rate studies)");
  fields.number(cmd, "--peak-filter-mm", kMillimetres, STALKLAB_FIELD(peak_filter_window), spec,
                "filtered peak: centred moving average over this much tool travel [mm] (0: interval means only)")
      ->check(CLI::Range(0.0, 5.0));
  cmd->add_flag("--raw-peak", spec.raw_peak,
                "F_max from the raw samples instead of the filtered peak (the protocol before the filter)");
  cmd->add_option("--dt-s", spec.dt,
                  "time step [s] (0: automatic, the stable limit; a larger one is refused with the numbers)")
      ->capture_default_str()->check(CLI::Range(0.0, 1e-3));
}

// --checkpoint-every-s and --resume of bend, shear and pick (lab/checkpoint.h).
void add_checkpoint_options(CLI::App* cmd, CheckpointOptions& c) {
  cmd->add_option("--checkpoint-every-s", c.every_s,
                  "write a checkpoint to OUT/checkpoint this often [s of wall time] (0: none); a killed run continues "
                  "with --resume OUT")->check(CLI::NonNegativeNumber);
  cmd->add_option("--resume", c.resume,
                  "continue the run in this folder from its checkpoint, with the options it was started with "
                  "(RUN_DIR/options.json); only --threads and --checkpoint-every-s may be given beside it")
      ->check(CLI::ExistingDirectory);
}

// What may accompany --resume: what changes no result.
const std::vector<std::string> kResumeOptions = {"--resume", "--threads", "--checkpoint-every-s"};

bool was_given(const CLI::App* cmd, const std::string& name) {
  for (const CLI::Option* o : cmd->get_options())
    for (const std::string& n : o->get_lnames())
      if ("--" + n == name) return o->count() > 0;
  return false;
}

// The options of a run continued with --resume RUN_DIR: RUN_DIR/options.json parsed as `command`'s command line
// would be, OUT set to RUN_DIR, --threads and --checkpoint-every-s taken from this command line where given.
template <class Cli, class Options>
Options resumed_options(const Cli& c, const std::string& command, void (*add)(CLI::App*, Cli&),
                        Options (*to)(const Cli&)) {
  const std::vector<std::string> others = given_arguments(c.cmd, kResumeOptions);
  if (!others.empty())
    throw std::invalid_argument("--resume continues a run with the options it was started with (" +
                                c.options.checkpoint.resume + "/options.json); " +
                                others.front().substr(0, others.front().find('=')) +
                                " cannot be given beside it (only --threads and --checkpoint-every-s can)");
  const std::string dir = c.options.checkpoint.resume;
  std::vector<std::string> args = read_run_options(dir, command);
  Cli saved;
  CLI::App app{"stalklab " + command};
  add(&app, saved);
  std::vector<const char*> argv = {command.c_str()};
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(dir + "/options.json: its options do not parse: " + e.what());
  }
  if (!saved.options.checkpoint.resume.empty())
    throw std::invalid_argument(dir + "/options.json: holds --resume itself");
  Options o = to(saved);
  o.out = dir;
  o.checkpoint.resume = dir;
  o.checkpoint.args = std::move(args);
  if (was_given(c.cmd, "--threads")) o.threads = c.options.threads;
  if (was_given(c.cmd, "--checkpoint-every-s")) o.checkpoint.every_s = c.options.checkpoint.every_s;
  return o;
}

// Checkpoints cover the run itself: its reruns (--check-rate, --check-mass-scaling) and its frames are not
// restored by a resume, so they are refused with it rather than silently redone or lost.
template <class Options>
void refuse_checkpoint_extras(const Options& o) {
  if (o.checkpoint.every_s <= 0.0 && o.checkpoint.resume.empty()) return;
  auto refuse = [](const char* what, const char* instead) {
    throw std::invalid_argument(std::string("--checkpoint-every-s and --resume cover the run itself, not ") + what +
                                " (" + instead + ")");
  };
  if constexpr (requires { o.check_rate; }) {
    if (o.check_rate) refuse("--check-rate", "run the half-speed check as a run of its own, with --speed-mm-per-s");
    if (o.check_mass_scaling)
      refuse("--check-mass-scaling", "run the check as a run of its own, with half the --fine-mass-scaling");
  }
  if (o.frames.enabled()) refuse("--frames / --frame-every-mm", "frames are written by uninterrupted runs only");
}

void add_feedback_option(CLI::App* cmd, std::string& feedback) {
  cmd->add_option("--torque-feedback", feedback, "apply bond moments to the particles: on | off (EDEM internal)")
      ->capture_default_str()->check(CLI::IsMember({"on", "off"}));
}

}  // namespace

std::vector<std::string> given_arguments(const CLI::App* cmd, const std::vector<std::string>& skip) {
  std::vector<std::string> args;
  if (!cmd) return args;
  for (const CLI::Option* o : cmd->get_options()) {
    if (o->count() == 0 || o->get_lnames().empty()) continue;
    const std::string name = "--" + o->get_lnames().front();
    if (std::find(skip.begin(), skip.end(), name) != skip.end()) continue;
    for (const std::string& value : o->results()) args.push_back(name + "=" + value);
  }
  return args;
}

void add_stalk_options(CLI::App* cmd, StalkCli& c) {
  const dem::StalkSpec s = lab::default_stalk(true);
  FieldOptions<dem::StalkSpec>& f = c.fields;
  cmd->add_option("--stalk", c.file, "stalk parameter file (TOML; default: " + lab::default_stalk_file().string() +
                                         " when present)")->check(CLI::ExistingFile);
  f.number(cmd, "--diameter-mm", kMillimetres, STALKLAB_FIELD(diameter), s, "stalk diameter [mm]")
      ->check(CLI::PositiveNumber);
  f.number(cmd, "--length-mm", kMillimetres, STALKLAB_FIELD(length), s, "stalk length [mm]")->check(CLI::PositiveNumber);
  f.number(cmd, "--particle-radius-mm", kMillimetres, STALKLAB_FIELD(particle_radius), s,
           "particle radius [mm] (not in the paper)")->check(CLI::PositiveNumber);
  f.choice(cmd, "--packing", {"fcc", "random"}, STALKLAB_FIELD(packing),
           [](const std::string& t) { return t == "random" ? dem::Packing::kRandomDense : dem::Packing::kFcc; },
           [](dem::Packing p) { return std::string(p == dem::Packing::kFcc ? "fcc" : "random"); }, s, "fcc | random");
  f.value<std::uint64_t>(cmd, "--seed", STALKLAB_FIELD(seed), s, "seed of the random packing");
  f.value<double>(cmd, "--density-scale", STALKLAB_FIELD(density_scale), s, "mass scaling factor (>= 1)")
      ->check(CLI::Range(1.0, 1e6));
  f.value<double>(cmd, "--kn", STALKLAB_FIELD(bond.normal_stiffness), s, "bond normal stiffness k_n [N/m^3]");
  f.value<double>(cmd, "--kt", STALKLAB_FIELD(bond.shear_stiffness), s, "bond shear stiffness k_t [N/m^3]");
  f.value<double>(cmd, "--sigma-max", STALKLAB_FIELD(bond.tensile_strength), s, "bond critical normal stress [Pa]");
  f.value<double>(cmd, "--tau-max", STALKLAB_FIELD(bond.shear_strength), s, "bond critical shear stress [Pa]");
  f.number(cmd, "--bond-radius-mm", kMillimetres, STALKLAB_FIELD(bond.radius), s, "bonded disc radius R_B [mm]")
      ->check(CLI::PositiveNumber);
  f.choice(cmd, "--bond-normal-criterion", {"signed", "axial-magnitude"}, STALKLAB_FIELD(bond.normal_criterion),
           [](const std::string& t) {
             return t == "axial-magnitude" ? dem::NormalCriterion::kAxialMagnitude : dem::NormalCriterion::kSigned;
           },
           [](dem::NormalCriterion c) {
             return std::string(c == dem::NormalCriterion::kAxialMagnitude ? "axial-magnitude" : "signed");
           },
           s, "bond tension+bending stress: signed (PC2004: -F_n/A + |M_t| R_B/I) | axial-magnitude (EDEM's API "
              "example: -|F_n|/A + ..., axial load of either sign strengthens; an EDEM-compatibility hypothesis)");
  f.value<double>(cmd, "--bond-separation-loss", STALKLAB_FIELD(bond.separation_loss_scale), s,
                  "lose a bond once its centre distance exceeds this x (R_i + R_j), as EDEM's bond ends with its "
                  "contact (0: never; else 1 to 2)")
      ->check(CLI::Range(0.0, 2.0));
  f.number(cmd, "--rind-thickness-mm", kMillimetres, STALKLAB_FIELD(rind_thickness), s,
           "rind: particles reaching this close to the surface [mm]")->check(CLI::NonNegativeNumber);
  f.value<double>(cmd, "--rind-stiffness-factor", STALKLAB_FIELD(rind_stiffness_factor), s,
                  "rind bonds: k_n, k_t times this (1: homogeneous)")->check(CLI::Range(1e-3, 1e3));
  f.value<double>(cmd, "--rind-strength-factor", STALKLAB_FIELD(rind_strength_factor), s,
                  "rind bonds: sigma_max, tau_max times this (1: homogeneous)")->check(CLI::Range(1e-3, 1e3));
  f.number(cmd, "--axial-bond-angle-deg", kDegrees, STALKLAB_FIELD(axial_bond_angle), s,
           "axial (fibre) bonds: those within this angle of the stalk axis (0: none)")->check(CLI::Range(0.0, 89.999));
  f.value<double>(cmd, "--axial-stiffness-factor", STALKLAB_FIELD(axial_normal_stiffness_factor), s,
                  "axial bonds: k_n times this")->check(CLI::Range(1e-3, 1e3));
  f.value<double>(cmd, "--axial-strength-factor", STALKLAB_FIELD(axial_tensile_strength_factor), s,
                  "axial bonds: sigma_max times this")->check(CLI::Range(1e-3, 1e3));
  f.value<double>(cmd, "--taper", STALKLAB_FIELD(taper), s,
                  "taper t: diameter D (1 + t (x/L - 1/2)) along the stalk, D at mid-length (0: a cylinder)")
      ->check(CLI::Range(-1.0, 1.0));
  f.value<double>(cmd, "--ovality", STALKLAB_FIELD(ovality), s,
                  "ovality e: elliptical section of the same area, semi-axes D/2 sqrt((1+e)/(1-e)) along y and "
                  "D/2 sqrt((1-e)/(1+e)) along z, the bending direction (0: round)")->check(CLI::Range(0.0, 0.5));
  f.value<double>(cmd, "--weibull-modulus", STALKLAB_FIELD(strength_weibull_modulus), s,
                  "bond-strength scatter: each bond's sigma_max, tau_max times a mean-1 Weibull factor of this "
                  "modulus m, 0.5 to 1000 (0: none)")
      ->check(CLI::Range(0.0, 1e3));
  f.value<std::uint64_t>(cmd, "--weibull-seed", STALKLAB_FIELD(strength_weibull_seed), s,
                         "seed of the bond-strength scatter (independent of the packing's --seed)");
  f.number(cmd, "--fine-radius-mm", kMillimetres, STALKLAB_FIELD(fine_radius), s,
           "fine zone: mean particle radius of a slab at mid-length [mm] (0: none; random packing; its bonds keep the "
           "modulus)")->check(CLI::NonNegativeNumber);
  f.number(cmd, "--fine-width-mm", kMillimetres, STALKLAB_FIELD(fine_width), s,
           "fine zone: width of the slab along the stalk [mm]")->check(CLI::PositiveNumber);
  f.number(cmd, "--fine-transition-mm", kMillimetres, STALKLAB_FIELD(fine_transition), s,
           "fine zone: grading to the coarse packing on each side [mm] (0: a sharp change)")
      ->check(CLI::NonNegativeNumber);
  f.number(cmd, "--fine-centre-mm", kCentreMillimetres, STALKLAB_FIELD(fine_centre), s,
           "fine zone: centre of the slab along the stalk [mm] (-1: mid-length)")->check(CLI::Range(-1.0, 1e4));
  f.value<double>(cmd, "--fine-mass-scaling", STALKLAB_FIELD(fine_mass_scaling), s,
                  "fine zone: selective mass scaling, 0 (none) to 1 (the zone's time step equals the coarse body's); "
                  "see --check-mass-scaling")->check(CLI::Range(0.0, 1.0));
}

dem::StalkSpec StalkCli::resolve(bool torque_feedback, std::string& source, bool cutting) const {
  const lab::StalkParameters p = file.empty() ? lab::default_stalk_parameters() : lab::load_stalk_toml(file);
  dem::StalkSpec s = p.for_feedback(torque_feedback);
  source = p.source;
  if (const auto v = p.provenance.find("verified"); v != p.provenance.end() && v->second != "yes") {
    const auto what = p.provenance.find("verification");
    source += " [calibration NOT verified: " + (what == p.provenance.end() ? std::string("?") : what->second) + "]";
  }
  if (!cutting && s.fine_zone_cutting_only && s.has_fine_zone()) {
    s.fine_radius = 0.0;  // --fine-radius-mm, when given, puts it back below
    source += ", its cutting fine zone left out (the coarse body)";
  }
  if (fields.apply_given(s)) source += ", with command-line overrides";
  return s;
}

void add_frame_options(CLI::App* cmd, FrameOptions& f) {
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

// ---- bend ----
void add_bend_options(CLI::App* cmd, BendCli& c) {
  BendOptions& o = c.options;
  lab::BendSpec& spec = o.spec;
  cmd->add_option("--out", o.out, "output directory")->capture_default_str();
  cmd->add_flag("--check-rate", o.check_rate, "rerun at half the loading speed and report the change in F_max");
  cmd->add_flag("--check-mass-scaling", o.check_mass_scaling,
                "rerun with half the fine zone's mass scaling and report the change in F_max");
  c.fields.number(cmd, "--span-mm", kMillimetres, STALKLAB_FIELD(rig.span), spec, "support span L3 [mm]")
      ->check(CLI::PositiveNumber);
  c.fields.number(cmd, "--stroke-mm", kMillimetres, STALKLAB_FIELD(stroke), spec, "probe stroke [mm]")
      ->check(CLI::PositiveNumber);
  c.fields.number(cmd, "--speed-mm-per-s", kMillimetres, STALKLAB_FIELD(probe_speed), spec,
                  "probe speed [mm/s] (quasi-static: see --check-rate)")->check(CLI::PositiveNumber);
  cmd->add_flag("--full-stroke", c.full_stroke,
                "run the whole stroke (default: end 1 mm after the force has fallen below half its peak)");
  add_loading_options(cmd, spec, c.fields);
  add_feedback_option(cmd, c.feedback);
  cmd->add_option("--threads", o.threads, "OpenMP threads (default: all cores)");
  cmd->add_option("--rig", c.rig, "mesh (triangulated supports and probe) | walls (analytic cylinders)")
      ->capture_default_str()->check(CLI::IsMember({"mesh", "walls"}));
  add_stalk_options(cmd, c.stalk);
  add_frame_options(cmd, o.frames);
  add_checkpoint_options(cmd, o.checkpoint);
  c.cmd = cmd;
}

BendOptions to_bend_options(const BendCli& c) {
  if (!c.options.checkpoint.resume.empty()) {
    BendOptions o = resumed_options(c, "bend", add_bend_options, to_bend_options);
    refuse_checkpoint_extras(o);
    return o;
  }
  BendOptions o = c.options;
  o.checkpoint.args = given_arguments(c.cmd);
  refuse_checkpoint_extras(o);
  c.fields.apply_all(o.spec);
  if (c.full_stroke) o.spec.stop_after_failure = -1.0;
  o.spec.bond_torque_feedback = c.feedback == "on";
  o.spec.stalk = c.stalk.resolve(o.spec.bond_torque_feedback, o.stalk_source, /*cutting=*/false);
  o.spec.geometry = c.rig == "walls" ? lab::RigGeometry::kWalls : lab::RigGeometry::kMesh;
  return o;
}

// ---- tensile ----
void add_tensile_options(CLI::App* cmd, TensileCli& c) {
  TensileOptions& o = c.options;
  lab::TensileSpec& spec = o.spec;
  cmd->add_option("--out", o.out, "output directory")->capture_default_str();
  c.fields.value<double>(cmd, "--strain", STALKLAB_FIELD(strain), spec,
                         "grip travel over the grips' gap at the end (a small-strain test)")->check(CLI::Range(1e-6, 0.05));
  c.fields.number(cmd, "--speed-mm-per-s", kMillimetres, STALKLAB_FIELD(speed), spec, "grip speed [mm/s]")
      ->check(CLI::PositiveNumber);
  c.fields.number(cmd, "--grip-mm", kMillimetres, STALKLAB_FIELD(grip_length), spec,
                  "particles with centres within this of an end are gripped [mm]")->check(CLI::PositiveNumber);
  c.fields.number(cmd, "--gauge-mm", kMillimetres, STALKLAB_FIELD(gauge_length), spec,
                  "extensometer length, centred [mm] (0: half the segment)")->check(CLI::NonNegativeNumber);
  c.fields.value<double>(cmd, "--local-damping", STALKLAB_FIELD(local_damping), spec, "Cundall local damping alpha")
      ->check(CLI::Range(0.0, 0.999));
  add_feedback_option(cmd, c.feedback);
  cmd->add_option("--threads", o.threads, "OpenMP threads (default: all cores)");
  add_stalk_options(cmd, c.stalk);
  c.cmd = cmd;
}

TensileOptions to_tensile_options(const TensileCli& c) {
  TensileOptions o = c.options;
  c.fields.apply_all(o.spec);
  o.spec.bond_torque_feedback = c.feedback == "on";
  const double length = lab::TensileSpec::tensile_stalk().length;
  o.spec.stalk = c.stalk.resolve(o.spec.bond_torque_feedback, o.stalk_source, /*cutting=*/false);
  if (c.cmd->count("--length-mm") == 0) o.spec.stalk.length = length;  // the paper's segment, not the whole stalk
  return o;
}

// ---- shear ----
void add_shear_options(CLI::App* cmd, ShearCli& c) {
  ShearOptions& o = c.options;
  lab::ShearSpec& spec = o.spec;
  FieldOptions<lab::ShearSpec>& f = c.fields;
  cmd->add_option("--out", o.out, "output directory")->capture_default_str();
  cmd->add_flag("--check-rate", o.check_rate, "rerun at half the blade speed and report the change in F_max");
  cmd->add_flag("--check-mass-scaling", o.check_mass_scaling,
                "rerun with half the fine zone's mass scaling and report the change in F_max");
  f.number(cmd, "--stroke-mm", kMillimetres, STALKLAB_FIELD(stroke), spec, "blade stroke [mm]")
      ->check(CLI::PositiveNumber);
  f.number(cmd, "--speed-mm-per-s", kMillimetres, STALKLAB_FIELD(blade_speed), spec,
           "blade speed [mm/s] (quasi-static: see --check-rate)")->check(CLI::PositiveNumber);
  f.number(cmd, "--wedge-deg", kDegrees, STALKLAB_FIELD(rig.blade.wedge_angle), spec,
           "included angle of the blade's bevel [deg]")->check(CLI::Range(1.0, 179.0));
  f.number(cmd, "--blade-thickness-mm", kMillimetres, STALKLAB_FIELD(rig.blade.thickness), spec,
           "blade thickness [mm]")->check(CLI::PositiveNumber);
  f.number(cmd, "--edge-radius-mm", kMillimetres, STALKLAB_FIELD(rig.blade.edge_radius), spec,
           "blade edge radius [mm] (0 = sharp)")->check(CLI::Range(0.0, 10.0));
  f.number(cmd, "--slot-mm", kMillimetres, STALKLAB_FIELD(rig.slot), spec, "gap in the support under the blade [mm]")
      ->check(CLI::PositiveNumber);
  add_loading_options(cmd, spec, f);
  add_feedback_option(cmd, c.feedback);
  cmd->add_option("--threads", o.threads, "OpenMP threads (default: all cores)");
  add_stalk_options(cmd, c.stalk);
  add_frame_options(cmd, o.frames);
  add_checkpoint_options(cmd, o.checkpoint);
  c.cmd = cmd;
}

ShearOptions to_shear_options(const ShearCli& c) {
  if (!c.options.checkpoint.resume.empty()) {
    ShearOptions o = resumed_options(c, "shear", add_shear_options, to_shear_options);
    refuse_checkpoint_extras(o);
    return o;
  }
  ShearOptions o = c.options;
  o.checkpoint.args = given_arguments(c.cmd);
  refuse_checkpoint_extras(o);
  c.fields.apply_all(o.spec);
  o.spec.bond_torque_feedback = c.feedback == "on";
  o.spec.stalk = c.stalk.resolve(o.spec.bond_torque_feedback, o.stalk_source);
  return o;
}

// ---- pick ----
void add_pick_options(CLI::App* cmd, PickCli& c) {
  PickOptions& o = c.options;
  FieldOptions<lab::DesignOverrides>& f = c.overrides;
  // Angles given here are multiplied by one degree (the form the design overrides were always computed with).
  constexpr auto deg = [](double v) { return v * units::kDegree; };
  cmd->add_option("design", o.design, "design file (TOML; see examples/designs/; default: the bundled "
                                      "straight_push.toml)")->check(CLI::ExistingFile);
  cmd->add_option("--design", o.design, "the same as the positional design file (for sweep files)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o.out, "output folder")->capture_default_str();
  cmd->add_option("--threads", o.threads, "OpenMP threads (default: all cores)");
  cmd->add_flag("--quick", o.quick, "coarse-stalk preview (particles of 0.35 mm, bonds scaled)");
  f.override_value<double>(cmd, "--wedge-deg", deg, STALKLAB_FIELD(wedge_angle),
                           "included bevel angle of every generated blade [deg]")->check(CLI::Range(1.0, 179.0));
  f.override_value<double>(cmd, "--edge-radius-mm", units::mm, STALKLAB_FIELD(edge_radius),
                           "edge radius of every generated blade [mm]")->check(CLI::Range(0.0, 10.0));
  f.override_value<double>(cmd, "--sliding-angle-deg", deg, STALKLAB_FIELD(sliding_angle),
                           "edge inclination of inclined blades [deg]")->check(CLI::Range(0.0, 75.0));
  f.override_value<double>(cmd, "--blade-speed-mm-per-s", units::mm, STALKLAB_FIELD(blade_speed),
                           "peak speed of the lead cutter at the stalk [mm/s]; all cutters scaled alike")
      ->check(CLI::PositiveNumber);
  f.override_value<double>(cmd, "--grip-force-n", kSi.to_si, STALKLAB_FIELD(grip_force),
                           "the gripper's force limit [N]")
      ->check(CLI::PositiveNumber);
  f.override_value<double>(cmd, "--particle-radius-mm", units::mm, STALKLAB_FIELD(particle_radius),
                           "stalk particle radius [mm] (bonds scaled with it)")->check(CLI::Range(0.05, 2.0));
  f.override_value<std::uint64_t>(cmd, "--seed", kSi.to_si, STALKLAB_FIELD(seed), "packing seed");
  f.override_value<double>(cmd, "--taper", kSi.to_si, STALKLAB_FIELD(taper),
                           "stalk taper t: diameter D (1 + t (x/L - 1/2)) (0: a cylinder)")->check(CLI::Range(-1.0, 1.0));
  f.override_value<double>(cmd, "--ovality", kSi.to_si, STALKLAB_FIELD(ovality),
                           "stalk ovality e: elliptical section of the same area (0: round)")->check(CLI::Range(0.0, 0.5));
  f.override_value<double>(cmd, "--weibull-modulus", kSi.to_si, STALKLAB_FIELD(weibull_modulus),
                           "bond-strength scatter: mean-1 Weibull factors of this modulus on sigma_max, tau_max "
                           "(0: none)")->check(CLI::Range(0.0, 1e3));
  f.override_value<std::uint64_t>(cmd, "--weibull-seed", kSi.to_si, STALKLAB_FIELD(weibull_seed),
                                  "seed of the bond-strength scatter");
  add_frame_options(cmd, o.frames);
  add_checkpoint_options(cmd, o.checkpoint);
  c.cmd = cmd;
}

PickOptions to_pick_options(const PickCli& c) {
  if (!c.options.checkpoint.resume.empty()) {
    PickOptions o = resumed_options(c, "pick", add_pick_options, to_pick_options);
    refuse_checkpoint_extras(o);
    return o;
  }
  PickOptions o = c.options;
  o.checkpoint.args = given_arguments(c.cmd);
  // The positional design file is kept as --design (options.json holds named options only).
  if (!o.design.empty() &&
      std::none_of(o.checkpoint.args.begin(), o.checkpoint.args.end(),
                   [](const std::string& a) { return a.rfind("--design=", 0) == 0; }))
    o.checkpoint.args.insert(o.checkpoint.args.begin(), "--design=" + o.design);
  refuse_checkpoint_extras(o);
  c.overrides.apply_given(o.overrides);
  return o;
}

// ---- compare, sweep (and calibrate: the engine options) ----
void add_engine_options(CLI::App* cmd, EngineOptions& e) {
  cmd->add_option("-j,--jobs", e.jobs, "local engine: runs at a time (one thread each)")->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_option("--engine", e.engine, "where the runs execute: local (-j at a time) | slurm (sbatch job arrays; "
                  "see docs/slurm.md)")->capture_default_str()->check(CLI::IsMember({"local", "slurm"}));
  cmd->add_flag("--dry-run", e.dry_run, "print what would run next and run nothing (slurm: the job array script "
                "and its task lines)");
  cmd->add_option("--checkpoint-every-s", e.checkpoint_every_s,
                  "every run that supports it writes a checkpoint this often [s of wall time], and a rerun continues "
                  "a killed or timed-out run from it (0: no checkpoints)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  SlurmOptions& s = e.slurm;
  cmd->add_option("--partition", s.partition, "slurm: sbatch --partition");
  cmd->add_option("--time", s.time, "slurm: sbatch --time, per task (e.g. 30:00)");
  cmd->add_option("--mem", s.mem, "slurm: sbatch --mem, per task (e.g. 2G)");
  cmd->add_option("--account", s.account, "slurm: sbatch --account");
  cmd->add_option("--sbatch-arg", s.sbatch_args, "slurm: another sbatch option, as one #SBATCH line (repeatable; "
                  "write --sbatch-arg=--qos=low)")->allow_extra_args(false);
  cmd->add_option("--runs-per-task", s.runs_per_task, "slurm: runs per array task, one after the other (for short "
                  "runs)")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--poll-s", s.poll_s, "slurm: seconds between squeue polls")->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
}

void add_compare_options(CLI::App* cmd, CompareOptions& o) {
  cmd->add_option("designs", o.designs, "design files (TOML)")->check(CLI::ExistingFile);
  cmd->add_option("--out", o.out, "report folder (results.csv, report.md, plots, designs/)")->capture_default_str();
  add_engine_options(cmd, o.run);
  cmd->add_flag("--quick", o.quick, "coarse-stalk preview (a few minutes on 2 cores)");
  cmd->add_option("--frames", o.frames, "frames per design (0: none; runs with frames write no checkpoints)")
      ->capture_default_str()->check(CLI::Range(0, 1000));
  cmd->add_option("--packings", o.packings,
                  "packings per design (the design's stalk seed, then +1, +2, ...): every ranked metric gets its mean and 95 % "
                  "interval over them, and designs whose intervals overlap are marked tied (1: intervals from the "
                  "stalk's pooled packing scatter)")
      ->capture_default_str()->check(CLI::Range(1, 100));
}

void add_sweep_options(CLI::App* cmd, SweepCli& c) {
  cmd->add_option("file", c.file, "sweep file (TOML; see examples/sweeps/)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", c.options.out, "output folder (results.csv, summary.md, points/)")->capture_default_str();
  add_engine_options(cmd, c.options.run);
  cmd->add_flag("--accept-non-quasi-static", c.options.accept.non_quasi_static, "use runs whose kinetic/work exceeds "
                "the quasi-static bound up to the peak (summary quasi_static: false) instead of recording them as failed");
}

std::map<std::string, std::set<std::string>> option_names(const std::vector<const CLI::App*>& cmds) {
  std::map<std::string, std::set<std::string>> valid;
  for (const CLI::App* sub : cmds) {
    std::set<std::string>& names = valid[sub->get_name()];
    for (const CLI::Option* o : sub->get_options())
      for (const std::string& n : o->get_lnames()) names.insert(n);
  }
  return valid;
}

std::set<std::string> resumable_commands(const std::vector<const CLI::App*>& cmds) {
  std::set<std::string> resumable;
  for (const auto& [name, options] : option_names(cmds))
    if (options.count("checkpoint-every-s") && options.count("resume")) resumable.insert(name);
  return resumable;
}

void add_jobs_options(CLI::App* cmd, JobsOptions& o) {
  cmd->add_option("dir", o.dir, "the output folder of a sweep, compare or calibrate run with --engine slurm (holding "
                  "slurm/job.json)")->required()
      ->check(CLI::ExistingDirectory);
}

void add_jobs_cancel_options(CLI::App* cmd, JobsOptions& o) {
  add_jobs_options(cmd, o);
  cmd->add_option("--task", o.tasks, "cancel only this array task (repeatable; default: the whole job)")
      ->allow_extra_args(false)->check(CLI::NonNegativeNumber);
}

}  // namespace stalklab::app
