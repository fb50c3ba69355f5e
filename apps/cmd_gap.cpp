#include "apps/cmd_gap.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "apps/output.h"
#include "gap/blindtest.h"
#include "gap/diagnose.h"
#include "gap/report.h"
#include "gap/simulator.h"
#include "lab/stalk_params.h"

namespace stalklab::app {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

gap::SimProtocol model_protocol(double particle_radius, const std::string& stalk_file) {
  gap::SimProtocol p = gap::SimProtocol::coarse_preview();
  if (!stalk_file.empty()) {
    const lab::StalkParameters sp = lab::load_stalk_toml(stalk_file, lab::default_stalk_parameters());
    p.bend.stalk = sp.spec;
    p.shear.stalk = sp.spec;
    p.bend.stalk.packing = p.shear.stalk.packing = dem::Packing::kRandomDense;
  }
  for (dem::StalkSpec* s : {&p.bend.stalk, &p.shear.stalk}) {
    // The bonded disc keeps its share of the particle (R_B 0.9 r), so a coarse model stays a bonded solid.
    s->bond.radius = 0.9 * particle_radius;
    s->particle_radius = particle_radius;
  }
  return p;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int run_gap_diagnose_command(const GapDiagnoseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  std::FILE* log = opt.json ? stderr : stdout;
  const auto say = [&](const std::string& s) {
    std::fprintf(log, "%s\n", s.c_str());
    std::fflush(log);
  };
  const gap::Dataset data = gap::load_manifest(opt.manifest);
  say("read " + std::to_string(data.samples.size()) + " samples from " + opt.manifest);
  for (const std::string& w : data.warnings) say("  note: " + w);
  std::vector<int> calib;
  if (!opt.calibrate_on.empty()) {
    const auto eq = opt.calibrate_on.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument("--calibrate-on '" + opt.calibrate_on + "': expected COLUMN=VALUE, e.g. batch=A");
    const std::string col = opt.calibrate_on.substr(0, eq), val = opt.calibrate_on.substr(eq + 1);
    calib = gap::select_samples(data, col, val);
    if (calib.empty()) {
      std::set<std::string> present;
      for (const gap::Sample& s : data.samples) {
        if (auto it = s.labels.find(col); it != s.labels.end()) present.insert(it->second);
        if (auto it = s.numeric.find(col); it != s.numeric.end()) present.insert(format_number(it->second));
        if (col == "test") present.insert(gap::to_string(s.test));
        if (col == "sample") present.insert(s.id);
      }
      std::string list;
      for (const std::string& v : present) list += (list.empty() ? "" : ", ") + v;
      throw std::invalid_argument("--calibrate-on " + opt.calibrate_on + ": no sample of " + opt.manifest + " has " + col +
                                  " = " + val + " (values present: " + list + ")");
    }
    say("base recalibration on " + std::to_string(calib.size()) + " samples (" + opt.calibrate_on + "), diagnosis on the rest");
  }
  ensure_directory(opt.out);
  gap::SimRunner runner(model_protocol(opt.particle_radius, opt.stalk_file), fs::path(opt.out) / "runs", opt.jobs);
  gap::DiagnosisOptions dopt;
  dopt.bootstrap = opt.bootstrap;
  dopt.seed = opt.seed;
  dopt.include_decoy = opt.decoy;
  dopt.effects = split_list(opt.effects);
  dopt.calibrate_on = calib;
  if (opt.calibration_sd > 0.0) dopt.calibration_sd = opt.calibration_sd;
  for (const std::string& id : dopt.effects) (void)gap::effect_by_id(id);  // unknown ids fail before any run
  std::set<gap::TestKind> kinds;
  for (const gap::Sample& s : data.samples) kinds.insert(s.test);
  nlohmann::json all;
  int rc = 0;
  for (gap::TestKind kind : kinds) {
    std::vector<int> rows;
    double dia = 0.0, span = 0.0;
    for (int i = 0; i < static_cast<int>(data.samples.size()); ++i)
      if (data.samples[i].test == kind) rows.push_back(i), dia += data.samples[i].diameter, span += data.samples[i].span;
    dia /= static_cast<double>(rows.size());
    span /= static_cast<double>(rows.size());
    gap::SurrogatePlan plan;
    plan.packings = opt.packings;
    plan.length = 0.0;
    for (int i : rows) plan.length += data.samples[i].length;
    plan.length /= static_cast<double>(rows.size());
    plan.diameter = dia;
    plan.span = span;
    say(std::string(gap::to_string(kind)) + ": " + std::to_string(rows.size()) + " samples; surrogate of the model (" +
        runner.protocol().describe() + ")");
    const gap::Surrogate sg = gap::build_surrogate(runner, kind, plan, say);
    const gap::Diagnosis d = gap::diagnose(data, rows, sg, dopt);
    // Curves before and after for the three samples with the largest peak residual.
    gap::ReportInputs in;
    in.data = &data;
    in.surrogate = &sg;
    in.diagnosis = &d;
    in.protocol = runner.protocol().describe();
    std::ostringstream res;
    res << "particle radius " << opt.particle_radius * 1e3 << " mm (a coarse model: bending strength does not depend "
           "on the particle size, docs/calibration/bond_ratio_study.md; shear force does, so a shear diagnosis at this "
           "size locates gaps but its recalibrated strength is that of this resolution)";
    in.resolution = res.str();
    {
      std::vector<std::pair<double, int>> order;
      for (std::size_t i = 0; i < d.residual.size(); ++i)
        if (std::isfinite(d.residual[i][1])) order.emplace_back(-std::abs(d.residual[i][1]), static_cast<int>(i));
      std::sort(order.begin(), order.end());
      const gap::Effect* winner = nullptr;
      gap::Effect w;
      std::vector<double> theta;
      for (const gap::CandidateResult& c : d.ranking)
        if (c.named) w = gap::effect_by_id(c.effect), winner = &w, theta = c.theta;
      std::vector<gap::SimRequest> req;
      std::vector<std::string> ids;
      for (std::size_t k = 0; k < std::min<std::size_t>(3, order.size()); ++k) {
        const int i = order[k].second;
        const gap::Sample* s = nullptr;
        for (int r : rows)
          if (data.samples[r].id == d.sample_ids[i]) s = &data.samples[r];
        if (!s || !s->curve) continue;
        gap::SimRequest q;
        q.test = kind;
        q.stalk = kind == gap::TestKind::kBend ? runner.protocol().bend.stalk : runner.protocol().shear.stalk;
        q.stalk.diameter = dia;
        if (kind == gap::TestKind::kBend) q.stalk.length = std::max(plan.length, s->span + 4e-3);
        q.span = s->span;
        gap::KnobLevels u{};
        u[static_cast<int>(gap::Knob::kStiffness)] = d.recalibration[0];
        u[static_cast<int>(gap::Knob::kStrength)] = d.recalibration[1];
        gap::SimRequest before = q;
        gap::apply_knobs(u, before.stalk);
        before.label = s->id + " model";
        req.push_back(before);
        ids.push_back(s->id);
        if (winner) {
          const gap::KnobLevels ue = winner->knobs(theta, d.contexts[i]);
          gap::KnobLevels ua = u;
          for (int k2 = 0; k2 < gap::kKnobCount; ++k2) ua[k2] += ue[k2];
          gap::SimRequest after = q;
          gap::apply_knobs(ua, after.stalk);
          after.label = s->id + " model + " + winner->id;
          req.push_back(after);
        }
      }
      const std::vector<gap::SimResult> sims = runner.run(req);
      std::size_t j = 0;
      for (const std::string& id : ids) {
        gap::ReportInputs::CurveTriple t;
        t.sample = id;
        for (int r : rows)
          if (data.samples[r].id == id) {
            // As the diagnosis sees it: toe-corrected (gap/features.h).
            const gap::CurveFeatures cf = gap::extract_features(*data.samples[r].curve);
            t.measured.displacement = cf.displacement;
            t.measured.force = cf.force;
          }
        t.before = sims[j++].curve;
        if (winner) t.after = sims[j++].curve;
        in.curves.push_back(t);
      }
    }
    in.wall_s = seconds_since(t0);
    const fs::path out = kinds.size() > 1 ? fs::path(opt.out) / gap::to_string(kind) : fs::path(opt.out);
    const auto files = gap::write_report(in, out);
    nlohmann::json j = d.to_json();
    all[gap::to_string(kind)] = j;
    say(std::string(gap::to_string(kind)) + ": " + d.verdict_text);
    for (std::size_t k = 0; k < std::min<std::size_t>(3, d.ranking.size()); ++k) {
      const gap::CandidateResult& c = d.ranking[k];
      std::ostringstream os;
      os.precision(3);
      os << "  " << k + 1 << ". " << c.effect << (c.identifiable ? "" : " (not identifiable)") << ": evidence " << c.evidence
         << ", held-out shrink " << c.shrink_loo.estimate;
      say(os.str());
    }
    say("wrote " + out.string() + " (report.md, diagnosis.json, figures)");
  }
  if (opt.json) std::printf("%s\n", (kinds.size() == 1 ? all.begin().value() : all).dump(2).c_str());
  return rc;
}

int run_gap_blindtest_command(const GapBlindtestOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  std::FILE* log = opt.json ? stderr : stdout;
  const auto say = [&](const std::string& s) {
    std::fprintf(log, "%s\n", s.c_str());
    std::fflush(log);
  };
  ensure_directory(opt.out);
  const fs::path cache = fs::path(opt.out) / "runs";
  gap::SimRunner model(model_protocol(opt.particle_radius, ""), cache, opt.jobs);
  gap::SimRunner truth(model_protocol(opt.hard ? 0.85 * opt.particle_radius : opt.particle_radius, ""), cache, opt.jobs);
  gap::BlindTestOptions bo;
  bo.trials = opt.trials;
  bo.samples = opt.samples;
  bo.seed = opt.seed;
  bo.hard = opt.hard;
  bo.packings = opt.packings;
  bo.hidden = split_list(opt.hidden);
  for (const std::string& id : bo.hidden)
    if (id != "none") (void)gap::effect_by_id(id);
  say("blind test: " + std::to_string(opt.trials) + " trials of " + std::to_string(opt.samples) + " bending samples; model: " +
      model.protocol().describe() + (opt.hard ? "; truth at 0.85 of its particle size" : ""));
  gap::BlindTestResult r = gap::run_blindtest(model, truth, bo, opt.out, say);
  r.wall_s = seconds_since(t0);
  r.engine_runs = model.runs() + truth.runs();
  write_file_atomic(fs::path(opt.out) / "blindtest.json", r.to_json().dump(2));
  write_file_atomic(fs::path(opt.out) / "blindtest.md", r.markdown());
  char line[400];
  std::snprintf(line, sizeof line,
                "top-1 accuracy %.2f (target >= 0.8), false positives %.2f (<= 0.1), localisation %.2f (>= 0.9), "
                "shrink error %.3f (<= 0.1); decoy trials with nothing named %.2f; %d engine runs, %s",
                r.top1_accuracy, r.false_positive_rate, r.localisation_accuracy, r.shrink_error_mean, r.decoy_accuracy,
                r.engine_runs, format_duration(r.wall_s).c_str());
  say(line);
  say("wrote " + opt.out + " (blindtest.json, blindtest.md, trial_*/)");
  if (opt.json) std::printf("%s\n", r.to_json().dump(2).c_str());
  return 0;
}

}  // namespace stalklab::app
