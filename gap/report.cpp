#include "gap/report.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "common/atomic_file.h"
#include "render/plot.h"

namespace stalklab::gap {
namespace fs = std::filesystem;
namespace {

std::string pct(double v) {
  std::ostringstream os;
  os.precision(1);
  os << std::fixed << 100.0 * v << " %";
  return os.str();
}

std::string num(double v, int prec = 3) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

std::string ci(const Interval& i, bool percent) {
  if (percent) return pct(i.estimate) + " [" + pct(i.lo) + ", " + pct(i.hi) + "]";
  return num(i.estimate) + " [" + num(i.lo) + ", " + num(i.hi) + "]";
}

render::PlotSeries curve_series(const std::string& label, const Curve& c) {
  render::PlotSeries s;
  s.label = label;
  for (std::size_t i = 0; i < c.displacement.size(); ++i) s.x.push_back(c.displacement[i] * 1e3), s.y.push_back(c.force[i]);
  return s;
}

// A figure of one series of points.
render::PlotSpec points_plot(const std::string& title, const std::string& x_label, const std::string& y_label,
                             const std::string& label, std::vector<double> x, std::vector<double> y) {
  render::PlotSpec spec;
  spec.title = title;
  spec.x_label = x_label;
  spec.y_label = y_label;
  render::PlotSeries s;
  s.label = label;
  s.points = true;
  s.x = std::move(x);
  s.y = std::move(y);
  spec.series.push_back(std::move(s));
  return spec;
}

}  // namespace

std::vector<fs::path> write_report(const ReportInputs& in, const fs::path& out) {
  const Diagnosis& d = *in.diagnosis;
  const Surrogate& sg = *in.surrogate;
  std::vector<fs::path> files;
  fs::create_directories(out);
  std::ostringstream md;
  md << "# Gap diagnosis: " << in.data->manifest.filename().string() << " (" << to_string(d.test) << ")\n\n"
     << "**Verdict: " << d.verdict << ".** " << d.verdict_text << ".\n\n"
     << "- Samples diagnosed: " << d.samples << "; model: " << in.protocol << "\n"
     << "- Resolution: " << in.resolution << "\n"
     << "- Cost: " << sg.engine_runs << " engine runs for the surrogates now (" << sg.base_packings << " base packings, "
     << sg.packings << " of them x 8 knobs x 4 levels; runs cached earlier are not counted), "
     << num(sg.particle_steps, 3) << " particle-steps, " << std::lround(sg.engine_wall_s) << " s of engine time), wall time of the diagnosis "
     << std::lround(in.wall_s) << " s\n"
     << "- Base recalibration fitted to the samples: bond stiffness x " << num(std::exp(d.recalibration[0])) << ", strength x "
     << num(std::exp(d.recalibration[1])) << "\n\n";
  // Figures.
  std::vector<std::pair<std::string, std::string>> figures;
  const auto plot = [&](const render::PlotSpec& spec, const std::string& name, const std::string& caption) {
    const render::PlotResult r = render::write_plot_png(spec, out / name);
    if (r.written) {
      files.push_back(out / name);
      figures.emplace_back(name, caption);
      md << "![" << caption << "](" << name << ")\n\n";
    } else {
      md << "(" << caption << ": not drawn, " << r.message << ")\n\n";
    }
  };
  md << "## Where along the curve\n\n"
     << "Residual = ln(measured / model) of each phase's feature (the secondary-peak ratio as a difference), mean over the "
        "samples with a 95 % bootstrap interval; against the model as given and after the base recalibration. Excess = "
        "mean (residual / noise)^2 - 1, the noise being the model's packing scatter and the curves' own fit error; its "
        "share locates the gap.\n\n"
     << "| phase | feature | n | residual | recalibrated | noise SD | excess | share | p |\n|---|---|---:|---|---|---:|---:|---:|---:|\n";
  for (std::size_t f = 0; f < d.where.size(); ++f) {
    const PhaseGap& g = d.where[f];
    md << "| " << g.phase << " | " << g.feature << " | " << g.n << " | " << ci(g.mean, false) << " | "
       << ci(g.mean_recalibrated, false) << " | " << num(d.noise_sd[f]) << " | " << num(g.excess) << " | " << pct(g.share)
       << " | " << num(g.p_value, 2) << " |\n";
  }
  md << "\nLocated phase: **" << (d.located_phase.empty() ? "none (within noise)" : d.located_phase) << "**.\n\n";
  {
    std::vector<double> x, y;
    for (std::size_t f = 0; f < d.where.size(); ++f) x.push_back(static_cast<double>(f + 1)), y.push_back(d.where[f].share);
    const render::PlotSpec spec = points_plot("phase shares of the gap",
                                              "phase (1 elastic, 2 peak, 3 pre-peak, 4 post-peak energy, 5 secondary peak)",
                                              "share of the excess [-]", "share", x, y);
    plot(spec, "phase_shares.png", "phase shares");
  }
  if (!in.curves.empty()) {
    md << "## Measured against simulated curves\n\n";
    for (const auto& t : in.curves) {
      render::PlotSpec spec;
      spec.title = "sample " + t.sample;
      spec.x_label = "travel [mm]";
      spec.y_label = "force [N]";
      spec.series.push_back(curve_series("measured (toe corrected)", t.measured));
      if (!t.before.displacement.empty()) spec.series.push_back(curve_series("model (recalibrated)", t.before));
      if (!t.after.displacement.empty()) spec.series.push_back(curve_series("model + " + d.winner, t.after));
      plot(spec, "curves_" + t.sample + ".png", "sample " + t.sample + ": measured, model before and after");
    }
  }
  md << "## Where across samples\n\n"
     << "Spearman rank correlation (numeric) or one-way ANOVA F (groups) of each sample's recalibrated residual, "
        "permutation p-values, Holm-adjusted over all " << d.trends.size() << " tests.\n\n"
     << "| covariate | feature | statistic | p | p (Holm) |\n|---|---|---:|---:|---:|\n";
  for (const CovariateTrend& t : d.trends)
    md << "| " << t.covariate << " | " << t.feature << " | " << num(t.test.statistic) << " | " << num(t.test.p_value, 2)
       << " | " << num(t.test.p_adjusted, 2) << " |\n";
  for (const std::string& c : in.data->numeric_covariates) {
    std::vector<double> x, y;
    for (std::size_t i = 0; i < d.sample_ids.size(); ++i)
      for (const Sample& smp : in.data->samples)
        if (smp.id == d.sample_ids[i])
          if (auto it = smp.numeric.find(c); it != smp.numeric.end() && std::isfinite(d.residual[i][1]))
            x.push_back(it->second), y.push_back(d.residual[i][1]);
    if (x.size() < 2) continue;
    render::PlotSpec spec = points_plot("peak residual against " + c, c, "ln(measured / model) of the peak [-]", "samples", x, y);
    spec.key = "off";
    std::string file = "trend_";
    for (char ch : c) file += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
    plot(spec, file + ".png", "peak residual against " + c);
  }
  md << "\n## Which effect\n\n"
     << "Each candidate fitted with the base recalibration; evidence = log-likelihood gain - (k/2) ln n (BIC; > 3 is "
        "strong); identifiable share = the part of its signature the bond stiffness and strength knobs cannot absorb; "
        "shrink = 1 - held-out squared gap after / before (leave one out, and leave one group out).\n\n"
     << "| rank | effect | identifiable | parameters | evidence | beyond recal. | shrink (LOO) | shrink (LOGO) |\n|---:|---|---|---|---:|---:|---|---|\n";
  int rank = 0;
  for (const CandidateResult& c : d.ranking) {
    std::ostringstream ps;
    for (std::size_t q = 0; q < c.params.size(); ++q) ps << (q ? ", " : "") << c.params[q].first << " " << num(c.params[q].second);
    md << "| " << ++rank << " | " << (c.named ? "**" + c.effect + "**" : c.effect) << " | "
       << (c.identifiable ? "yes (" + pct(c.identifiable_share) + ")" : "no: " + c.identifiability_note) << " | " << ps.str()
       << " | " << num(c.evidence) << " | " << num(c.evidence_beyond_recalibration) << " | " << ci(c.shrink_loo, false) << " | "
       << (c.shrink_logo ? ci(*c.shrink_logo, false) : std::string("-")) << " |\n";
  }
  if (d.best_pair)
    md << "\nBest pair: " << d.best_pair->effect << ", evidence " << num(d.best_pair->evidence) << ", shrink (LOO) "
       << ci(d.best_pair->shrink_loo, false) << ".\n";
  {
    std::vector<double> x, y;
    for (std::size_t i = 0; i < d.ranking.size(); ++i) x.push_back(static_cast<double>(i + 1)), y.push_back(d.ranking[i].evidence);
    const render::PlotSpec spec = points_plot("candidate ranking", "rank", "evidence (log Bayes factor, BIC)", "evidence", x, y);
    md << "\n";
    plot(spec, "ranking.png", "candidate ranking");
  }
  md << "## How far it shrinks\n\nMean squared standardised gap per held-out sample (leave one out): before "
     << ci(d.gap_before, false) << ", after " << ci(d.gap_after, false) << (d.winner.empty() ? " (no effect named)" : " with " + d.winner)
     << ".\n\n";
  if (!d.notes.empty()) {
    md << "## Notes\n\n";
    for (const std::string& n : d.notes) md << "- " << n << "\n";
  }
  files::write_file_atomic(out / "report.md", md.str());
  files.push_back(out / "report.md");
  nlohmann::json j = d.to_json();
  j["surrogate"] = sg.to_json();
  j["protocol"] = in.protocol;
  j["resolution"] = in.resolution;
  j["wall_s"] = in.wall_s;
  files::write_file_atomic(out / "diagnosis.json", j.dump(2));
  files.push_back(out / "diagnosis.json");
  return files;
}

}  // namespace stalklab::gap
