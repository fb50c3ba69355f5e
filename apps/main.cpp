// stalklab: the command-line tool. Builds the subcommands (their options and unit conversions live in
// apps/cli*.cpp, one add_X_options / to_X_options pair each), parses argv and dispatches to apps/cmd_*.cpp.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>
#include <stdexcept>

#include "apps/cli.h"
#include "apps/protocol_output.h"
#include "apps/stop_signals.h"
#include "lab/stalk_params.h"

namespace {

// A subcommand of `parent` with the options `add` declares into `cli`.
template <class Cli>
CLI::App* subcommand(CLI::App& parent, Cli& cli, void (*add)(CLI::App*, Cli&), const std::string& name,
                     const std::string& help) {
  CLI::App* cmd = parent.add_subcommand(name, help);
  add(cmd, cli);
  return cmd;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace stalklab;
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

  app::BendCli bend;
  auto* cmd_bend = subcommand(app, bend, app::add_bend_options, "bend",
                              "three-point bending of the stalk (paper's P/3PB test)");
  app::ShearCli shear;
  auto* cmd_shear = subcommand(app, shear, app::add_shear_options, "shear",
                               "shear test of the stalk (paper's P/MORS razor blade)");
  app::TensileCli tensile;
  auto* cmd_tensile = subcommand(app, tensile, app::add_tensile_options, "tensile",
                                 "uniaxial tension of a 20 mm segment at small strain: Young's modulus and Poisson's "
                                 "ratio (the paper's tensile test)");
  app::PickCli pick;
  auto* cmd_pick = subcommand(app, pick, app::add_pick_options, "pick",
                              "one cutter design in the picking pose: the stalk hanging from the vine, the fruit "
                              "(Bullet rigid body), the gripper, the cutters (design TOML)");
  app::CompareOptions compare;
  auto* cmd_compare = subcommand(app, compare, app::add_compare_options, "compare",
                                 "run cutter designs side by side in the picking pose and rank them (the main job; "
                                 "default: the bundled designs in examples/designs/)");
  app::SweepCli sweep;
  auto* cmd_sweep = subcommand(app, sweep, app::add_sweep_options, "sweep",
                               "run a protocol over design parameters (grid, Latin hypercube, stalk variants, packing "
                               "repeats) as parallel processes; resumable");
  auto* cmd_jobs = app.add_subcommand("jobs", "the Slurm job of a sweep, compare or calibrate run with --engine slurm");
  cmd_jobs->require_subcommand(1);
  app::JobsOptions jobs_status, jobs_cancel;
  auto* cmd_jobs_status = subcommand(*cmd_jobs, jobs_status, app::add_jobs_options, "status",
                                     "each task's Slurm state and whether its runs are finished (from the outputs)");
  auto* cmd_jobs_cancel = subcommand(*cmd_jobs, jobs_cancel, app::add_jobs_cancel_options, "cancel",
                                     "cancel the job (scancel), or some of its tasks; a rerun of the same command "
                                     "resubmits the unfinished runs (those with a checkpoint continue from it)");
  app::CalibrateOptions calibrate;
  auto* cmd_calibrate = subcommand(app, calibrate, app::add_calibrate_options, "calibrate",
                                   "calibrate the bond parameters against the paper's bending strength and shear force "
                                   "(designs of experiments, response surfaces, direct search, verification); writes "
                                   "the default stalk file");
  app::ValidateOptions validate;
  auto* cmd_validate = subcommand(app, validate, app::add_validate_options, "validate",
                                  "bending strength and maximum shear force of the default stalk with their scatter "
                                  "over packing seeds (JSON)");
  auto* cmd_gap = app.add_subcommand("gap", "sim-to-real gap diagnosis: where the model departs from bench data, "
                                              "which unmodelled effect causes it, how far it shrinks");
  cmd_gap->require_subcommand(1);
  app::GapDiagnoseOptions gap_diagnose;
  auto* cmd_gap_diagnose = subcommand(*cmd_gap, gap_diagnose, app::add_gap_diagnose_options, "diagnose",
                                      "diagnose a dataset (manifest CSV of curves or scalar results)");
  app::GapBlindtestOptions gap_blindtest;
  auto* cmd_gap_blindtest = subcommand(*cmd_gap, gap_blindtest, app::add_gap_blindtest_options, "blindtest",
                                       "the diagnosis on engine-made datasets whose hidden effect is revealed only "
                                       "afterwards; scores");
  app::RenderCli render_run;
  auto* cmd_render = subcommand(app, render_run, app::add_render_options, "render",
                                "re-render a run's saved snapshots with other settings");
  auto* cmd_cross = app.add_subcommand("crosscheck", "rerun published results of other DEM codes");
  cmd_cross->require_subcommand(1);
  app::CrosscheckCli cross;
  auto* cmd_cross_edem = subcommand(*cmd_cross, cross, app::add_crosscheck_edem_options, "edem",
                                    "the paper's EDEM design points (Tables 4 and 7) with StalkLab's bend and shear "
                                    "protocols");
  auto* cmd_bench = app.add_subcommand("bench", "benchmarks (never part of the test suite)");
  cmd_bench->require_subcommand(1);
  app::BenchEngineOptions bench_engine;
  auto* cmd_bench_engine = subcommand(*cmd_bench, bench_engine, app::add_bench_engine_options, "engine",
                                      "the peer benchmark case (../shared/peers): 7119-particle FCC stalk, 37040 "
                                      "bonds, three-point rig, dt 1e-7 s");
  bench::RenderBenchSpec bench_render;
  auto* cmd_bench_render = subcommand(*cmd_bench, bench_render, app::add_bench_render_options, "render",
                                      "frame time at 1280x720 for 20k and 100k particles");
  app::BenchContactOptions bench_contact;
  auto* cmd_bench_contact = subcommand(*cmd_bench, bench_contact, app::add_bench_contact_options, "contact",
                                       "particle-mesh contact cost: a particle bed on a 12- and a 50k-triangle plate");
  app::RsmCli rsm;
  auto* cmd_rsm = subcommand(app, rsm, app::add_rsm_options, "rsm",
                             "fit a response surface to a design table (CSV; # starts a comment)");
  app::MeshCli mesh;
  auto* cmd_mesh = subcommand(app, mesh, app::add_mesh_options, "mesh",
                              "write the test-rig meshes (bending indenter and supports, P/MORS shear blade and "
                              "support) and the bundled cutter blades as STL");
  auto* cmd_tool = app.add_subcommand("tool", "tool descriptions (TOML)");
  cmd_tool->require_subcommand(1);
  app::ToolCheckOptions tool_check;
  auto* cmd_tool_check = subcommand(*cmd_tool, tool_check, app::add_tool_check_options, "check",
                                    "load and build tool TOML files; print their meshes and motions");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  // The run commands whose runs sweep, compare, calibrate and validate checkpoint and continue: those that take
  // --checkpoint-every-s and --resume (apps/run_engine.h); runs of the others restart when killed.
  const std::set<std::string> resumable = app::resumable_commands({cmd_bend, cmd_shear, cmd_pick});
  for (app::EngineOptions* e : {&sweep.options.run, &compare.run, &calibrate.run, &validate.run}) e->resumable = resumable;
  // SIGTERM and SIGINT stop the studies' runs with their last checkpoints (the local pool sends its children SIGTERM
  // and waits for them; Slurm tasks stay queued) and exit with 128 + the signal; the same command continues.
  const bool study = cmd_sweep->parsed() || cmd_compare->parsed() || cmd_calibrate->parsed() || cmd_validate->parsed();
  const app::StopSignals study_signals(study);
  if (study)
    for (app::EngineOptions* e : {&sweep.options.run, &compare.run, &calibrate.run, &validate.run})
      e->poll = app::stop_poll(study_signals.flag());

  try {
    if (cmd_bend->parsed()) {
      app::BendOptions o = app::to_bend_options(bend);
      o.checkpoint.save_on_signal = app::checkpoints_cover(o);  // SIGTERM, SIGINT: a last checkpoint
      return app::run_reporting_instability(o.out, "bend", [&] { return app::run_bend_command(o); });
    }
    if (cmd_shear->parsed()) {
      app::ShearOptions o = app::to_shear_options(shear);
      o.checkpoint.save_on_signal = app::checkpoints_cover(o);  // SIGTERM, SIGINT: a last checkpoint
      return app::run_reporting_instability(o.out, "shear", [&] { return app::run_shear_command(o); });
    }
    if (cmd_tensile->parsed()) {
      const app::TensileOptions o = app::to_tensile_options(tensile);
      return app::run_reporting_instability(o.out, "tensile", [&] { return app::run_tensile_command(o); });
    }
    if (cmd_pick->parsed()) {
      app::PickOptions o = app::to_pick_options(pick);
      o.checkpoint.save_on_signal = app::checkpoints_cover(o);  // SIGTERM, SIGINT: a last checkpoint
      return app::run_reporting_instability(o.out, "pick", [&] { return app::run_pick_command(o); });
    }
    if (cmd_compare->parsed()) return app::run_compare_command(compare);
    if (cmd_sweep->parsed()) {
      // A sweep file may set any option of the protocol it runs: the valid names are those subcommands'.
      const auto valid = app::option_names({cmd_bend, cmd_shear, cmd_pick});
      const app::SweepReport rep = app::run_sweep(app::load_sweep_toml(sweep.file, valid), sweep.options);
      return rep.failed == 0 ? 0 : 4;
    }
    if (cmd_jobs_status->parsed()) return app::run_jobs_status(jobs_status);
    if (cmd_jobs_cancel->parsed()) return app::run_jobs_cancel(jobs_cancel);
    if (cmd_calibrate->parsed()) return app::run_calibrate_command(calibrate);
    if (cmd_validate->parsed()) return app::run_validate_command(validate);
    if (cmd_gap_diagnose->parsed()) return app::run_gap_diagnose_command(gap_diagnose);
    if (cmd_gap_blindtest->parsed()) return app::run_gap_blindtest_command(gap_blindtest);
    if (cmd_render->parsed()) return render::render_run_dir(render_run.run_dir, app::to_render_options(render_run));
    if (cmd_cross_edem->parsed()) return app::run_crosscheck_command(app::to_crosscheck_options(cross));
    if (cmd_bench_engine->parsed()) return app::run_bench_engine_command(bench_engine);
    if (cmd_bench_contact->parsed()) return app::run_bench_contact_command(bench_contact);
    if (cmd_bench_render->parsed()) {
      for (const auto& r : bench::run_render_bench(bench_render)) std::printf("%s\n", r.describe().c_str());
      return 0;
    }
    if (cmd_rsm->parsed()) return lab::run_rsm(app::to_rsm_options(rsm), std::cout, std::cerr);
    if (cmd_mesh->parsed()) return app::run_mesh_command(app::to_mesh_options(mesh));
    if (cmd_tool_check->parsed()) return app::run_tool_check_command(tool_check);
  } catch (const app::StopRequested& e) {
    std::fprintf(stderr, "\nstalklab: %s: the runs under way stopped with their last checkpoints; the same command "
                 "continues them and reuses the finished ones\n", e.what());
    return 128 + e.signal();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stalklab: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
