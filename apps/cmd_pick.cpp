// stalklab pick: one cutter design in the picking pose; stalklab compare: many, side by side (the main job).
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "apps/commands.h"
#include "apps/compare.h"
#include "apps/frames.h"
#include "apps/output.h"
#include "apps/process_pool.h"
#include "apps/protocol_output.h"
#include "apps/stop_signals.h"
#include "lab/design_file.h"
#include "lab/picking.h"
#include "render/frame_recorder.h"
#include "render/snapshot.h"

namespace stalklab::app {
namespace fs = std::filesystem;
namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

lab::Design load_for_run(const std::string& file, bool quick, const lab::DesignOverrides& overrides) {
  const fs::path path = file.empty() ? lab::bundled_designs_dir() / "straight_push.toml" : fs::path(file);
  lab::Design d = lab::load_design_toml(path);
  lab::DesignOverrides o = overrides;
  if (quick && !o.particle_radius) o.particle_radius = kQuickParticleRadius;
  if (!o.empty()) lab::apply_overrides(d, o);
  return d;
}

void print_design(const lab::Design& d) {
  const lab::PickingSpec& s = d.spec;
  std::printf("design %s%s%s\n", s.name.c_str(), s.description.empty() ? "" : ": ", s.description.c_str());
  for (const auto& t : s.tools) {
    const bool moving = t.kinematics.motion().kind() != effectors::Motion::Kind::kFixed;
    std::printf("  tool %-14s %-10s %s motion%s\n", t.name.c_str(),
                std::holds_alternative<effectors::MeshFile>(t.mesh)
                    ? "mesh file"
                    : effectors::mesh_generator_name(std::get<effectors::MeshGenerator>(t.mesh)).c_str(),
                t.kinematics.motion().kind_name().c_str(), moving ? "" : " (fixed)");
  }
  if (s.gripper)
    std::printf("  gripper: pads %.0fx%.0fx%.0f mm at x = %.1f mm, closing at %.0f mm/s to %.2f N%s\n",
                s.gripper->pad_size.x() * 1e3, s.gripper->pad_size.y() * 1e3, s.gripper->pad_size.z() * 1e3,
                s.gripper->centre.x() * 1e3, s.gripper->close_speed * 1e3, s.gripper->force_limit,
                s.gripper_grips_fruit ? ", on the fruit too" : "");
  else
    std::printf("  gripper: none\n");
  if (s.with_fruit)
    std::printf("  fruit: %.0f g ellipsoid %.0fx%.0fx%.0f mm (Bullet rigid body), bonded to the stalk end\n",
                s.fruit.mass * 1e3, 2e3 * s.fruit.semi_axes.x(), 2e3 * s.fruit.semi_axes.y(),
                2e3 * s.fruit.semi_axes.z());
  else
    std::printf("  fruit: none\n");
  std::fflush(stdout);
}

}  // namespace

int run_pick_command(const PickOptions& opt) {
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  const lab::Design d = load_for_run(opt.design, opt.quick, opt.overrides);
  const lab::PickingSpec& spec = d.spec;
  const fs::path out = opt.out;
  ensure_directory(out);
  if (prepare_checkpointed_run(out, "pick", opt.checkpoint)) return 0;
  print_design(d);
  const dem::StalkSpec& st = spec.stalk;
  std::printf("stalk: D %.2f mm, L %.2f mm, r %.3f mm %s packing (seed %llu); parameters: %s; bonds k_n %.4g N/m^3, "
              "k_t %.4g N/m^3, sigma_max %.4g Pa, tau_max %.4g Pa, R_B %.4g mm, torque feedback %s\n",
              st.diameter * 1e3, st.length * 1e3, st.particle_radius * 1e3, dem::to_string(st.packing),
              static_cast<unsigned long long>(st.seed), d.stalk_source.c_str(), st.bond.normal_stiffness,
              st.bond.shear_stiffness, st.bond.tensile_strength, st.bond.shear_strength, st.bond.radius * 1e3,
              spec.bond_torque_feedback ? "on" : "off");
  if (const std::string ext = lab::describe_model_extensions(st); !ext.empty())
    std::printf("model extensions: %s\n", ext.c_str());
  std::fflush(stdout);
  if (opt.quick)
    std::printf("QUICK preview: stalk particles of %.2f mm (bond radius and stiffness scaled, lab::coarsened_stalk), "
                "not the calibrated resolution\n", kQuickParticleRadius * 1e3);

  const std::unique_ptr<render::FrameRecorder> recorder =
      make_frame_recorder(out.string(), opt.frames, spec.max_time, /*over_time=*/true);
  lab::PickingObserver obs;
  obs.progress = [](double f, const lab::PickingResult& r) {
    const double force = r.curve.empty() ? 0.0 : r.curve.back().cut_force;
    const double travel = r.curve.empty() ? 0.0 : r.curve.back().travel;
    print_stroke_progress(f, travel, force, r.broken_bonds, r.wall_s, r.severed ? "  SEVERED" : "");
  };
  if (recorder) {
    render::FrameRecorder* rec = recorder.get();
    const std::string label = "pick: " + spec.name;
    obs.step = [rec, label](const dem::Simulation& sim, const lab::PickingStepInfo& info, bool last) {
      if (!rec->due(info.time, info.travel, last)) return;
      render::SnapshotOptions so;
      so.label = label;
      so.tool_travel_m = info.travel;
      render::Snapshot snap = render::make_snapshot(sim, so);
      if (info.has_fruit) snap.meshes.push_back(render::ellipsoid_snapshot("fruit", info.fruit_centre, info.fruit_semi_axes));
      rec->capture(snap);
    };
  }
  if (opt.poll) {
    obs.step = [frames = std::move(obs.step), poll = opt.poll](const dem::Simulation& sim,
                                                             const lab::PickingStepInfo& info, bool last) {
      if (frames) frames(sim, info, last);
      poll();
    };
  }
  std::fflush(stdout);
  const lab::PickingResult r = [&] {
    const StopSignals signals(opt.checkpoint.save_on_signal);
    return lab::run_picking(spec, obs, run_checkpoints(out, opt.checkpoint, signals.flag()));
  }();
  std::fprintf(stderr, "\n");
  if (r.resumed_from_step >= 0)
    std::printf("continued from the checkpoint at step %lld\n", static_cast<long long>(r.resumed_from_step));
  if (recorder) std::printf("%s\n", recorder->finish().describe().c_str());

  std::printf("stalk built: %s; %d particles held at the vine end, %d bonded to the fruit\n",
              r.stalk.describe().c_str(), r.vine_fixed, r.attached);
  if (st.has_fine_zone())  // where run_picking put it (lab/cutting_zone.h)
    std::printf("fine zone: %.3f mm particles; %s\n", st.fine_radius * 1e3, r.zone.note.c_str());
  std::printf("time step %.3e s, %lld steps on %d threads in %s (%.3g ms simulated)\n", r.dt,
              static_cast<long long>(r.steps), r.threads, format_duration(r.wall_s).c_str(), r.end_time * 1e3);
  if (r.severed)
    std::printf("SEVERED at %.3f ms, %.2f mm of cutter travel\n", r.time_at_severance * 1e3, r.travel_at_severance * 1e3);
  else
    std::printf("NOT severed within %.3g ms\n", r.end_time * 1e3);
  std::printf("peak cutting force %.3f N at %.2f mm; cutting energy %.3f mJ (tool work to severance; %.3f mJ over "
              "the run)", r.peak_force, r.travel_at_peak * 1e3, r.energy * 1e3, r.tool_work_total * 1e3);
  if (r.severed) std::printf("; after severance the tools met up to %.3f N", r.peak_force_after_severance);
  if (r.peak_torque >= 0.0) std::printf("; peak tool torque %.2f N mm", r.peak_torque * 1e3);
  std::printf("\nbroken bonds %d (", r.broken_bonds);
  bool first = true;
  for (const auto& [mode, n] : r.broken_by_mode) {
    std::printf("%s%s %d", first ? "" : ", ", mode.c_str(), n);
    first = false;
  }
  std::printf("); crush zone %.2f mm at x = %.1f mm, %d breaks away from the cut\n", r.crush_zone_width * 1e3,
              r.cut_position * 1e3, r.broken_away_from_cut);
  std::printf("peak force to the fruit end %.3f N, to the vine end %.3f N (fruit weight %.3f N)\n", r.peak_fruit_force,
              r.peak_vine_force, r.fruit_weight);
  if (spec.gripper) {
    if (r.grip_hold_time >= 0.0)
      std::printf("grip: %.3f N mean while holding (set %.2f N, %+.2f %%) from %.3f ms; slip %.1f um\n",
                  r.grip_force_mean, r.grip_force_set, 100.0 * (r.grip_force_mean - r.grip_force_set) / r.grip_force_set,
                  r.grip_hold_time * 1e3, r.slip_max * 1e6);
    else
      std::printf("grip: the set force %.2f N was never reached\n", r.grip_force_set);
  }
  if (r.fruit_held)
    std::printf("fruit %s: support up to %.3f N (%.0f %% of its weight) in the second half of the %.2f ms after "
                "severance, mean %.3f N; it moved %.1f um down (free fall: %.1f um)\n", *r.fruit_held ? "HELD" : "DROPPED",
                r.fruit_support_late_max, 100.0 * r.fruit_support_late_max / r.fruit_weight,
                r.observed_after_severance * 1e3, r.fruit_support_mean, r.fruit_fall * 1e6,
                0.5 * spec.gravity * r.observed_after_severance * r.observed_after_severance * 1e6);

  nlohmann::json summary = r.summary(spec);
  summary["stalk_source"] = d.stalk_source;
  summary["stalk_calibration_verified"] = d.stalk_verified;
  summary["quick_preview"] = opt.quick;
  summary["version"] = STALKLAB_VERSION;
  write_file_atomic(out / "series.csv", r.series_csv());
  write_file_atomic(out / "breaks.csv", breaks_csv(r.breaks));
  std::string why;
  const bool plotted = run_gnuplot(
      "set datafile separator ','\nset title '" + spec.name + ": cutting force'\nset xlabel 'cutter travel [mm]'\n"
      "set ylabel 'force [N]'\nset grid\nset key top left\nplot '" + (out / "series.csv").string() +
          "' every ::1 using ($2*1e3):3 with lines lw 2 title 'cutting force', '' every ::1 using ($2*1e3):6 with "
          "lines title 'grip force', '' every ::1 using ($2*1e3):7 with lines title 'fruit end', '' every ::1 using "
          "($2*1e3):8 with lines title 'vine end'\n",
      out / "force_travel.png", why);
  write_file_atomic(out / "summary.json", summary.dump(1) + "\n");  // last: it marks the run as finished
  remove_checkpoints(out);
  std::printf("wrote %s (summary.json, series.csv%s)\n", out.string().c_str(), plotted ? ", force_travel.png" : "");
  if (!plotted) std::printf("no plot: %s\n", why.c_str());
  return 0;
}

int run_compare_command(const CompareOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<fs::path> files;
  for (const auto& f : opt.designs) files.emplace_back(f);
  if (files.empty()) files = lab::bundled_designs();
  if (files.empty()) throw lab::DesignError(lab::bundled_designs_dir().string() + ": no design files (*.toml)");
  const fs::path out = opt.out;
  ensure_directory(out / "designs");
  std::vector<CompareRow> rows;
  std::vector<PoolJob> jobs;
  std::vector<std::size_t> row_of_job;  // the design (row) each job is a packing of
  const lab::StalkParameters stalk_file = lab::default_stalk_parameters();
  for (const fs::path& f : files) {
    lab::Design d = load_for_run(f.string(), opt.quick, {});  // every file is checked before anything runs
    for (const auto& r : rows)
      if (r.design == d.spec.name)
        throw lab::DesignError(f.string() + ":design.name: '" + d.spec.name + "' is also the name of " + r.design_file);
    // One run per packing: the first on the design's stalk seed (no --seed: the run a single-packing compare
    // makes), the others on the seeds after it. Frames for the first packing only.
    const std::uint64_t first_seed = d.spec.stalk.seed;
    for (int k = 0; k < opt.packings; ++k) {
      PoolJob job;
      job.label = opt.packings > 1 ? d.spec.name + " (packing " + std::to_string(k + 1) + ")" : d.spec.name;
      job.args = {"pick", fs::absolute(f).string(), "--threads", "1"};
      if (opt.quick) job.args.push_back("--quick");
      if (k > 0) {
        job.args.push_back("--seed");
        job.args.push_back(std::to_string(first_seed + static_cast<std::uint64_t>(k)));
      }
      if (opt.frames > 0 && k == 0) {
        job.args.push_back("--frames");
        job.args.push_back(std::to_string(opt.frames));
      }
      // The folder's key covers the arguments and the design file's text, so an edited design runs again.
      std::vector<std::string> key_parts = job.args;
      key_parts.push_back(read_text(f));
      key_parts.push_back(STALKLAB_VERSION);
      key_parts.push_back(lab::default_stalk_file().string() + "\n" + read_text(lab::default_stalk_file()));
      job.folder = out / "designs" / (d.spec.name + (k > 0 ? "_p" + std::to_string(k + 1) : std::string()) + "_" +
                                      job_key(key_parts).substr(0, 8));
      job.args.push_back("--out");
      job.args.push_back(job.folder.string());
      job.done_file = job.folder / "summary.json";
      jobs.push_back(job);
      row_of_job.push_back(rows.size());
    }
    CompareRow row;
    row.design = d.spec.name;
    row.design_file = f.string();
    row.folder = jobs[jobs.size() - static_cast<std::size_t>(opt.packings)].folder;
    rows.push_back(row);
  }
  const std::shared_ptr<RunExecutor> engine = make_run_executor(opt.run, out / "slurm", "stalklab-compare");
  if (opt.run.dry_run) {
    std::fputs(engine->plan(jobs).c_str(), stdout);
    return 0;
  }
  std::printf("compare: %zu designs x %d packing%s on the default stalk (%s)%s, %s; runs in %s (finished runs are "
              "reused)\n", rows.size(), opt.packings, opt.packings > 1 ? "s" : "", lab::default_stalk_file().string().c_str(),
              opt.quick ? ", QUICK preview (coarse stalk)" : "", engine->describe().c_str(),
              (out / "designs").string().c_str());
  std::fflush(stdout);
  const std::vector<PoolOutcome> outcomes = engine->run(jobs, [&](std::size_t i, const PoolOutcome& o) {
    if (o.cached) std::printf("  %s: already done in %s, reused\n", jobs[i].label.c_str(), jobs[i].folder.string().c_str());
  });
  std::string stalk_source;
  for (CompareRow& r : rows) r.ok = true;
  for (std::size_t n = 0; n < jobs.size(); ++n) {
    CompareRow& r = rows[row_of_job[n]];
    if (!r.ok) continue;  // an earlier packing failed: the design failed
    std::string error = outcomes[n].ok ? "" : outcomes[n].error;
    nlohmann::json summary;
    if (error.empty()) {
      try {
        summary = nlohmann::json::parse(read_text(jobs[n].done_file));
        refuse_invalid_run(summary);
        if (stalk_source.empty()) stalk_source = summary.value("stalk_source", "");
      } catch (const std::exception& e) {
        error = jobs[n].done_file.string() + ": " + e.what();
      }
    }
    if (!error.empty()) {
      r.ok = false;
      r.error = (opt.packings > 1 ? jobs[n].label + ": " : std::string()) + error;
      r.packings.clear();
      continue;
    }
    if (r.packings.empty()) r.summary = summary;
    r.packings.push_back(std::move(summary));
  }
  // Intervals: each design's own packings, or with one packing the stalk's pooled scatter.
  const double pooled = pooled_shear_scatter(stalk_file.provenance);
  std::vector<DesignStats> stats;
  for (const CompareRow& r : rows) stats.push_back(design_stats(r, pooled));
  const std::vector<std::size_t> order = rank_designs(rows, stats);
  const std::vector<int> groups = tie_groups(rows, stats, order);
  write_file_atomic(out / "results.csv", compare_results_csv(rows, order, stats));

  // Force–travel overlay of every design that ran.
  std::ostringstream gp;
  gp << "set datafile separator ','\nset title 'cutting force of each design'\nset xlabel 'cutter travel [mm]'\n"
        "set ylabel 'cutting force [N]'\nset grid\nset key top left\nplot ";
  bool any = false;
  for (std::size_t i : order) {
    if (!rows[i].ok) continue;
    gp << (any ? ", " : "") << "'" << (rows[i].folder / "series.csv").string()
       << "' every ::1 using ($2*1e3):3 with lines lw 2 title '" << rows[i].design << "'";
    any = true;
  }
  gp << "\n";
  std::string why = "no design ran";
  const bool plotted = any && run_gnuplot(gp.str(), out / "force_travel_overlay.png", why);

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string table = compare_table(rows, order, false, stats);
  std::string interval_text;
  if (opt.packings >= 2)
    interval_text = "Every ranked metric is the mean over " + std::to_string(opt.packings) + " packings with its 95 % "
                    "interval (fractions: Wilson; means: Student t)";
  else if (std::isfinite(pooled))
    interval_text = "One packing per design: the energy and force intervals (95 %) come from the stalk's pooled packing "
                    "scatter, SD " + format_number(100 * pooled) + " % of the blade force over its calibration's "
                    "verification packings (the same relative width for the energy); severance from one packing has "
                    "Wilson's interval";
  else
    interval_text = "One packing per design and no pooled packing scatter in the stalk file: energy and force have no "
                    "interval (use --packings N)";
  int tie_count = 0;
  for (std::size_t p = 1; p < groups.size(); ++p) tie_count += groups[p] == groups[p - 1] ? 1 : 0;
  interval_text += ". A rank followed by \"=\" is tied with the design above: the intervals of the metric that orders "
                   "them overlap (" + std::to_string(tie_count) + " such pair" + (tie_count == 1 ? "" : "s") + ")";
  std::ostringstream md;
  md << "# Design comparison\n\n" << rows.size() << " designs in the picking pose (lab/picking.h: the stalk hangs "
     << "from the vine along x, gravity along -x, the fruit a Bullet rigid body bonded to its lower end, a "
        "force-limited gripper near the fruit, the cutters between gripper and vine).\n\n"
     << "Stalk: " << stalk_source << ".\n\n";
  if (opt.quick)
    md << "**Quick preview**: stalk particles of " << kQuickParticleRadius * 1e3
       << " mm instead of the calibrated resolution (bond radius and stiffnesses scaled, lab::coarsened_stalk); "
          "use the full run for figures.\n\n";
  md << "Ranking rule: " << kRankingRule << ".\n\n" << interval_text << ".\n\n" << compare_table(rows, order, true, stats) << "\n"
     << "Columns: severed and the cutter travel at severance; peak cutting force (largest reaction on a moving tool) "
        "and cutting energy (integral of the moving tools' power), both up to severance; peak torque about the pivot for rotary tools; "
        "broken bonds and the crush zone (5–95 % spread of the breaks along the stalk); fruit held or dropped after "
        "severance; mean grip force while holding against its set point; largest slip of the gripped section. All "
        "metrics per design are in results.csv and each design's summary.json.\n\n";
  if (plotted) md << "![force–travel overlay](force_travel_overlay.png)\n\n";
  else md << "No overlay plot: " << why << ".\n\n";
  for (std::size_t i : order) {
    const CompareRow& r = rows[i];
    md << "## " << r.design << "\n\n" << r.design_file << "; run folder `" << fs::relative(r.folder, out).string()
       << "`.\n\n";
    if (!r.ok) {
      md << "**Failed**: " << r.error << "\n\n";
      continue;
    }
    md << r.summary.value("description", "") << "\n\n";
    // The last frame, when frames were rendered.
    fs::path last;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(r.folder / "frames", ec))
      if (e.path().extension() == ".png" && e.path().filename().string().rfind("frame_", 0) == 0 &&
          (last.empty() || e.path() > last))
        last = e.path();
    if (!last.empty()) md << "![" << r.design << ", last frame](" << fs::relative(last, out).string() << ")\n\n";
  }
  md << "Total wall time of this invocation: " << format_duration(wall) << " (finished runs reused from earlier "
        "invocations are not counted).\n";
  write_file_atomic(out / "report.md", md.str());

  std::printf("\nranking (%s):\n%s.\n\n%s\n", kRankingRule, interval_text.c_str(), table.c_str());
  int failed = 0;
  for (const auto& r : rows)
    if (!r.ok) {
      ++failed;
      std::printf("FAILED %s: %s\n", r.design.c_str(), r.error.c_str());
    }
  std::printf("wrote %s (results.csv, report.md%s; each design's run in designs/) in %s\n", out.string().c_str(),
              plotted ? ", force_travel_overlay.png" : "", format_duration(wall).c_str());
  if (!plotted) std::printf("no overlay plot: %s\n", why.c_str());
  return failed == 0 ? 0 : 1;
}

}  // namespace stalklab::app
