// The command line's option-field pairs (apps/cli.h, apps/cli_fields.h): each option lands in its own field, in
// SI, whatever options come before it; overrides touch only what was given.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "apps/cli.h"
#include "lab/stalk_params.h"

namespace stalklab::app {
namespace {

struct Target {
  double length = 0.01;     // [m]
  double angle = 0.5;       // [rad]
  double factor = 2.0;
  struct {
    double depth = 0.002;   // [m]
  } inner;
};

void parse(CLI::App& app, std::vector<std::string> args) {
  std::vector<const char*> argv = {"stalklab"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
}

TEST(CliFields, NumbersLandInTheirSiFieldsAndShowTheFieldsDefaults) {
  const Target defaults;
  CLI::App app;
  FieldOptions<Target> f;
  CLI::Option* length = f.number(&app, "--length-mm", kMillimetres, STALKLAB_FIELD(length), defaults, "[mm]");
  f.number(&app, "--angle-deg", kDegrees, STALKLAB_FIELD(angle), defaults, "[deg]");
  f.value<double>(&app, "--factor", STALKLAB_FIELD(factor), defaults, "");
  f.number(&app, "--depth-mm", kMillimetres, STALKLAB_FIELD(inner.depth), defaults, "[mm]");
  EXPECT_EQ(std::stod(length->get_default_str()), 10.0);  // the field's default, in the typed unit
  parse(app, {"--depth-mm", "3", "--angle-deg", "90"});
  Target given;
  EXPECT_TRUE(f.apply_given(given));
  EXPECT_DOUBLE_EQ(given.inner.depth, 3e-3);
  EXPECT_DOUBLE_EQ(given.angle, units::kPi / 2);
  EXPECT_EQ(given.length, 0.01);   // not given: untouched
  EXPECT_EQ(given.factor, 2.0);
  Target all;
  all.factor = 7.0;
  f.apply_all(all);                // every option: the defaults round-trip through their unit
  EXPECT_EQ(all.factor, 2.0);
  EXPECT_DOUBLE_EQ(all.length, 0.01);
  EXPECT_DOUBLE_EQ(all.inner.depth, 3e-3);
}

TEST(CliFields, NothingGivenAppliesNothing) {
  const Target defaults;
  CLI::App app;
  FieldOptions<Target> f;
  f.number(&app, "--length-mm", kMillimetres, STALKLAB_FIELD(length), defaults, "");
  parse(app, {});
  Target t;
  t.length = 5.0;
  EXPECT_FALSE(f.apply_given(t));
  EXPECT_EQ(t.length, 5.0);
}

// Each stalk option alone changes its own field of the stalk and no other (in a positional list of fields, one
// inserted option would shift every later one).
TEST(CliStalk, EveryOptionLandsInItsOwnField) {
  const dem::StalkSpec base = lab::default_stalk_parameters().for_feedback(true);
  struct Case {
    std::vector<std::string> args;
    std::function<bool(const dem::StalkSpec&)> changed;   // the expected field holds the given value
  };
  const std::vector<Case> cases = {
      {{"--diameter-mm", "3.1"}, [](const dem::StalkSpec& s) { return s.diameter == units::mm(3.1); }},
      {{"--length-mm", "21"}, [](const dem::StalkSpec& s) { return s.length == units::mm(21); }},
      {{"--particle-radius-mm", "0.31"}, [](const dem::StalkSpec& s) { return s.particle_radius == units::mm(0.31); }},
      {{"--seed", "17"}, [](const dem::StalkSpec& s) { return s.seed == 17u; }},
      {{"--kt", "1.5e11"}, [](const dem::StalkSpec& s) { return s.bond.shear_stiffness == 1.5e11; }},
      {{"--tau-max", "3e6"}, [](const dem::StalkSpec& s) { return s.bond.shear_strength == 3e6; }},
      {{"--bond-radius-mm", "0.15"}, [](const dem::StalkSpec& s) { return s.bond.radius == units::mm(0.15); }},
      {{"--axial-bond-angle-deg", "30"},
       [](const dem::StalkSpec& s) { return s.axial_bond_angle == units::radians(30.0); }},
      {{"--fine-centre-mm", "4"}, [](const dem::StalkSpec& s) { return s.fine_centre == units::mm(4); }},
      {{"--fine-mass-scaling", "0.5"}, [](const dem::StalkSpec& s) { return s.fine_mass_scaling == 0.5; }},
      {{"--taper", "0.15"}, [](const dem::StalkSpec& s) { return s.taper == 0.15; }},
      {{"--ovality", "0.05"}, [](const dem::StalkSpec& s) { return s.ovality == 0.05; }},
      {{"--weibull-modulus", "5"}, [](const dem::StalkSpec& s) { return s.strength_weibull_modulus == 5.0; }},
      {{"--weibull-seed", "23"}, [](const dem::StalkSpec& s) { return s.strength_weibull_seed == 23u; }}};
  for (const Case& c : cases) {
    CLI::App app;
    StalkCli stalk;
    add_stalk_options(&app, stalk);
    parse(app, c.args);
    std::string source;
    const dem::StalkSpec s = stalk.resolve(true, source);
    EXPECT_TRUE(c.changed(s)) << c.args[0];
    EXPECT_NE(source.find("with command-line overrides"), std::string::npos) << c.args[0];
    // The neighbours in the old positional list keep their values.
    if (c.args[0] != "--diameter-mm") {
      EXPECT_EQ(s.diameter, base.diameter) << c.args[0];
    }
    if (c.args[0] != "--seed") {
      EXPECT_EQ(s.seed, base.seed) << c.args[0];
    }
    if (c.args[0] != "--fine-mass-scaling") {
      EXPECT_EQ(s.fine_mass_scaling, base.fine_mass_scaling) << c.args[0];
    }
    if (c.args[0] != "--fine-centre-mm") {
      EXPECT_EQ(s.fine_centre, base.fine_centre) << c.args[0];
    }
    if (c.args[0] != "--tau-max") {
      EXPECT_EQ(s.bond.shear_strength, base.bond.shear_strength) << c.args[0];
    }
    if (c.args[0] != "--taper") {
      EXPECT_EQ(s.taper, base.taper) << c.args[0];
    }
    if (c.args[0] != "--ovality") {
      EXPECT_EQ(s.ovality, base.ovality) << c.args[0];
    }
    if (c.args[0] != "--weibull-modulus") {
      EXPECT_EQ(s.strength_weibull_modulus, base.strength_weibull_modulus) << c.args[0];
    }
    if (c.args[0] != "--weibull-seed") {
      EXPECT_EQ(s.strength_weibull_seed, base.strength_weibull_seed) << c.args[0];
    }
  }
}

TEST(CliStalk, NoOptionKeepsTheFileAsItIs) {
  CLI::App app;
  StalkCli stalk;
  add_stalk_options(&app, stalk);
  parse(app, {});
  std::string source;
  const dem::StalkSpec s = stalk.resolve(true, source);
  const dem::StalkSpec base = lab::default_stalk_parameters().for_feedback(true);
  EXPECT_EQ(source.find("overrides"), std::string::npos);
  EXPECT_EQ(s.particle_radius, base.particle_radius);
  EXPECT_EQ(s.bond.normal_stiffness, base.bond.normal_stiffness);
  EXPECT_EQ(s.fine_centre, base.fine_centre);
}

TEST(CliBend, ProtocolOptionsArriveInSiAndTheStalkFollowsTheFeedbackSetting) {
  CLI::App app;
  BendCli bend;
  add_bend_options(&app, bend);
  parse(app, {"--span-mm", "25", "--speed-mm-per-s", "20", "--peak-filter-mm", "0.2", "--torque-feedback", "off",
              "--full-stroke", "--rig", "walls"});
  const BendOptions o = to_bend_options(bend);
  EXPECT_DOUBLE_EQ(o.spec.rig.span, 25e-3);
  EXPECT_DOUBLE_EQ(o.spec.probe_speed, 20e-3);
  EXPECT_DOUBLE_EQ(o.spec.peak_filter_window, 0.2e-3);
  EXPECT_DOUBLE_EQ(o.spec.stroke, lab::BendSpec{}.stroke);
  EXPECT_LT(o.spec.stop_after_failure, 0.0);
  EXPECT_FALSE(o.spec.bond_torque_feedback);
  EXPECT_EQ(o.spec.geometry, lab::RigGeometry::kWalls);
  EXPECT_EQ(o.spec.stalk.bond.normal_stiffness,
            lab::default_stalk_parameters().for_feedback(false).bond.normal_stiffness);
}

TEST(CliPick, OverridesAreSetOnlyWhenGiven) {
  CLI::App app;
  PickCli pick;
  add_pick_options(&app, pick);
  parse(app, {"--wedge-deg", "40", "--seed", "3", "--edge-radius-mm", "0.05"});
  const PickOptions o = to_pick_options(pick);
  ASSERT_TRUE(o.overrides.wedge_angle.has_value());
  EXPECT_DOUBLE_EQ(*o.overrides.wedge_angle, units::radians(40.0));
  ASSERT_TRUE(o.overrides.seed.has_value());
  EXPECT_EQ(*o.overrides.seed, 3u);
  ASSERT_TRUE(o.overrides.edge_radius.has_value());
  EXPECT_DOUBLE_EQ(*o.overrides.edge_radius, 0.05e-3);
  EXPECT_FALSE(o.overrides.sliding_angle.has_value());
  EXPECT_FALSE(o.overrides.particle_radius.has_value());
  EXPECT_FALSE(o.overrides.grip_force.has_value());
  EXPECT_FALSE(o.overrides.taper.has_value());
  EXPECT_FALSE(o.overrides.weibull_modulus.has_value());
}

TEST(CliPick, StalkModelExtensionsLandInTheirOverrides) {
  CLI::App app;
  PickCli pick;
  add_pick_options(&app, pick);
  parse(app, {"--taper", "-0.2", "--ovality", "0.1", "--weibull-modulus", "4", "--weibull-seed", "5"});
  const PickOptions o = to_pick_options(pick);
  EXPECT_EQ(o.overrides.taper, -0.2);
  EXPECT_EQ(o.overrides.ovality, 0.1);
  EXPECT_EQ(o.overrides.weibull_modulus, 4.0);
  EXPECT_EQ(o.overrides.weibull_seed, 5u);
  EXPECT_FALSE(o.overrides.seed.has_value());
  EXPECT_FALSE(o.overrides.empty());
}

TEST(CliShear, TakesTheStalkModelExtensions) {
  CLI::App app;
  ShearCli shear;
  add_shear_options(&app, shear);
  parse(app, {"--ovality", "0.2", "--weibull-modulus", "3"});
  const ShearOptions o = to_shear_options(shear);
  EXPECT_EQ(o.spec.stalk.ovality, 0.2);
  EXPECT_EQ(o.spec.stalk.strength_weibull_modulus, 3.0);
  EXPECT_EQ(o.spec.stalk.taper, 0.0);
}

TEST(CliCalibrate, TorqueFeedbackSettingsRunInTheirOrderAndDefaultToOn) {
  CLI::App app;
  CalibrateOptions both;
  add_calibrate_options(&app, both);
  parse(app, {"--torque-feedback", "off,on"});
  EXPECT_EQ(both.feedback, (std::vector<bool>{true, false}));
  CLI::App app2;
  CalibrateOptions plain;
  add_calibrate_options(&app2, plain);
  parse(app2, {});
  EXPECT_EQ(plain.feedback, (std::vector<bool>{true}));
  CLI::App app3;
  ValidateOptions off;
  add_validate_options(&app3, off);
  parse(app3, {"--torque-feedback", "off"});
  EXPECT_FALSE(off.torque_feedback);
}

TEST(CliSweep, EngineAndSlurmOptionsLandInTheirFields) {
  CLI::App app;
  SweepCli c;
  add_sweep_options(&app, c);
  parse(app, {"examples/sweeps/smoke.toml", "--engine", "slurm", "--dry-run", "--partition", "short", "--time",
              "30:00", "--mem", "2G", "--account", "lab", "--sbatch-arg=--qos=low", "--sbatch-arg=--constraint=avx2",
              "--runs-per-task", "4", "--poll-s", "2", "--checkpoint-every-s", "30"});
  const EngineOptions& e = c.options.run;
  EXPECT_EQ(e.engine, "slurm");
  EXPECT_TRUE(e.dry_run);
  EXPECT_EQ(e.slurm.partition, "short");
  EXPECT_EQ(e.slurm.time, "30:00");
  EXPECT_EQ(e.slurm.mem, "2G");
  EXPECT_EQ(e.slurm.account, "lab");
  EXPECT_EQ(e.slurm.sbatch_args, (std::vector<std::string>{"--qos=low", "--constraint=avx2"}));
  EXPECT_EQ(e.slurm.runs_per_task, 4);
  EXPECT_EQ(e.slurm.poll_s, 2.0);
  EXPECT_EQ(e.checkpoint_every_s, 30.0);
  CLI::App app2;
  SweepCli plain;
  add_sweep_options(&app2, plain);
  parse(app2, {"examples/sweeps/smoke.toml"});
  EXPECT_EQ(plain.options.run.engine, "local");
  EXPECT_FALSE(plain.options.run.dry_run);
  EXPECT_EQ(plain.options.run.checkpoint_every_s, kDefaultCheckpointEveryS);
  CLI::App app3;
  SweepCli bad;
  add_sweep_options(&app3, bad);
  EXPECT_THROW(parse(app3, {"examples/sweeps/smoke.toml", "--engine", "pbs"}), CLI::ValidationError);
  // compare and calibrate take the same engine options
  CLI::App app5;
  CompareOptions cmp;
  add_compare_options(&app5, cmp);
  parse(app5, {"--engine", "slurm", "-j", "3", "--time", "5:00", "--runs-per-task", "2", "--poll-s", "1",
               "--checkpoint-every-s", "0"});
  EXPECT_EQ(cmp.run.engine, "slurm");
  EXPECT_EQ(cmp.run.jobs, 3);
  EXPECT_EQ(cmp.run.slurm.time, "5:00");
  EXPECT_EQ(cmp.run.slurm.runs_per_task, 2);
  EXPECT_EQ(cmp.run.checkpoint_every_s, 0.0);
  CLI::App app6;
  CalibrateOptions cal;
  add_calibrate_options(&app6, cal);
  parse(app6, {"shear", "--engine", "slurm", "--partition", "p", "--sbatch-arg=--qos=x", "--dry-run"});
  EXPECT_EQ(cal.run.engine, "slurm");
  EXPECT_EQ(cal.run.slurm.partition, "p");
  EXPECT_EQ(cal.run.slurm.sbatch_args, (std::vector<std::string>{"--qos=x"}));
  EXPECT_TRUE(cal.run.dry_run);
  CLI::App app4;
  JobsOptions cancel;
  add_jobs_cancel_options(&app4, cancel);
  parse(app4, {"examples", "--task", "1", "--task", "3"});
  EXPECT_EQ(cancel.dir, "examples");
  EXPECT_EQ(cancel.tasks, (std::vector<int>{1, 3}));
}

}  // namespace
}  // namespace stalklab::app
