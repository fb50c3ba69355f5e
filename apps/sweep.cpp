#include "apps/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "apps/output.h"
#include "apps/process_pool.h"
#include "config/reader.h"
#include "lab/doe.h"

namespace stalklab::app {
namespace fs = std::filesystem;

namespace {

class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using config::Reader;
using ValidOptions = std::map<std::string, std::set<std::string>>;

std::string num(double v) { return format_number(v); }

constexpr double kMaxSweepRuns = 10000;  // the most runs one sweep file may expand to (expanding 1e5 took 3 s)

std::string option_of(const std::string& key) {
  std::string o = key;
  std::replace(o.begin(), o.end(), '_', '-');
  return o;
}

// An option's value as the command line gets it.
std::string value_text(const Reader& r, const std::string& key, const toml::node& n) {
  if (n.is_string()) return *n.value<std::string>();
  if (n.is_integer()) return std::to_string(*n.value<std::int64_t>());
  if (n.is_floating_point()) return num(*n.value<double>());
  if (n.is_boolean()) return *n.value<bool>() ? "true" : "false";
  r.fail(key, "expected a string, number or boolean");
}

// `key` of table `r` must name an option of `stalklab PROTOCOL` (unchecked when `valid` is empty).
void check_option(const Reader& r, const std::string& key, const std::string& protocol, const ValidOptions& valid) {
  if (valid.empty()) return;
  const auto it = valid.find(protocol);
  if (it == valid.end()) return;
  const std::string opt = option_of(key);
  static const std::set<std::string> reserved = {"out", "threads", "seed", "checkpoint-every-s", "resume"};
  if (reserved.count(opt))
    r.fail(key, "'" + opt + "' is set by the sweep itself (out, threads, seed, checkpoint-every-s, resume)");
  if (it->second.count(opt)) return;
  std::string list;
  for (const std::string& v : it->second)
    if (!reserved.count(v)) list += (list.empty() ? "" : ", ") + v;
  r.fail(key, "'" + opt + "' is not an option of `stalklab " + protocol + "` (valid: " + list + ")");
}

double as_number(const Reader& r, const std::string& key, const toml::node& n) {
  if (!n.is_number()) r.fail(key, "expected a number");
  const double v = *n.value<double>();
  if (!std::isfinite(v)) r.fail(key, "must be finite");
  return v;
}

// An option table (fixed, a stalk variant): option -> value text, in file order.
std::vector<std::pair<std::string, std::string>> read_options(const Reader& r, const std::string& protocol,
                                                              const ValidOptions& valid) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [k, n] : r.entries()) {
    check_option(r, k, protocol, valid);
    out.emplace_back(k, value_text(r, k, *n));
  }
  return out;
}

SweepSpec read_sweep(const Reader& top, const ValidOptions& valid) {
  SweepSpec s;
  s.source = top.source();
  s.name = top.string("name").value_or(s.name);
  const std::optional<std::string> protocol = top.string("protocol");
  const std::optional<std::int64_t> repeats = top.integer("repeats", 1, 1000);
  const std::optional<bool> accept_dynamic = top.boolean("accept_non_quasi_static");
  const toml::node* metrics = top.node("metrics");
  const std::optional<Reader> fixed = top.table("fixed");
  const std::optional<Reader> grid = top.table("grid");
  const std::optional<Reader> lhs = top.table("lhs");
  const std::optional<Reader> variants = top.table("stalk_variants");
  top.finish();
  if (protocol) s.protocol = *protocol;
  if (!valid.empty() && !valid.count(s.protocol)) {
    std::string list;
    for (const auto& [p, _] : valid) list += (list.empty() ? "" : ", ") + p;
    top.fail("protocol", "'" + s.protocol + "' is not a sweepable protocol (valid: " + list + ")");
  }
  if (repeats) s.repeats = static_cast<int>(*repeats);
  s.accept_non_quasi_static = accept_dynamic.value_or(false);
  if (metrics) {
    const toml::array* a = metrics->as_array();
    if (!a || a->empty()) top.fail("metrics", "expected a non-empty array of summary.json keys");
    for (const toml::node& e : *a) {
      if (!e.is_string()) top.fail("metrics", "every element must be a string (a summary.json key)");
      s.metrics.push_back(*e.value<std::string>());
    }
  } else {
    s.metrics = {"F_max_N"};
  }
  if (fixed) s.fixed = read_options(*fixed, s.protocol, valid);
  if (grid) {
    for (const auto& [k, n] : grid->entries()) {
      check_option(*grid, k, s.protocol, valid);
      const toml::array* a = n->as_array();
      if (!a || a->empty()) grid->fail(k, "expected a non-empty array of numbers");
      std::vector<double> v;
      for (const toml::node& e : *a) v.push_back(as_number(*grid, k, e));
      s.grid.emplace_back(k, v);
    }
  }
  if (lhs) {
    if (const auto points = lhs->integer("points", 1, 100000)) s.lhs_points = static_cast<int>(*points);
    if (const auto seed = lhs->integer("seed", 0)) s.lhs_seed = static_cast<unsigned long long>(*seed);
    for (const auto& [k, n] : lhs->entries()) {
      if (k == "points" || k == "seed") continue;
      check_option(*lhs, k, s.protocol, valid);
      const toml::array* a = n->as_array();
      if (!a || a->size() != 2) lhs->fail(k, "expected [low, high]");
      const double lo = as_number(*lhs, k, *a->get(0)), hi = as_number(*lhs, k, *a->get(1));
      if (!(lo < hi)) lhs->fail(k, "low must be below high");
      s.lhs.emplace_back(k, std::make_pair(lo, hi));
    }
    if (s.lhs.empty()) lhs->fail("", "names no parameter range ([lhs] needs e.g. wedge_deg = [15, 45])");
    if (s.lhs_points == 0) lhs->fail("points", "missing (the number of Latin-hypercube points)");
  }
  if (variants) {
    for (const auto& [k, n] : variants->entries()) {
      const std::optional<Reader> vt = n->is_table() ? variants->table(k) : std::nullopt;
      if (!vt) variants->fail(k, "expected a table of options, e.g. { diameter_mm = 3.0 }");
      s.variants.emplace_back(k, read_options(*vt, s.protocol, valid));
    }
  }
  // a parameter given twice would make the runs ambiguous
  std::set<std::string> seen;
  auto once = [&](const std::string& k, const std::optional<Reader>& table) {
    if (!seen.insert(option_of(k)).second) table->fail(k, "is set in more than one table");
  };
  for (const auto& [k, _] : s.fixed) once(k, fixed);
  for (const auto& [k, _] : s.grid) once(k, grid);
  for (const auto& [k, _] : s.lhs) once(k, lhs);
  // A short file can ask for more runs than memory holds (a grid's product times the LHS points, the variants and
  // the repeats): refused before expand_sweep lists them.
  double runs = static_cast<double>(s.repeats) * std::max<double>(1.0, static_cast<double>(s.variants.size())) *
                std::max(1, s.lhs_points);
  std::string product;
  for (const auto& [k, v] : s.grid) {
    runs *= static_cast<double>(v.size());
    product += std::to_string(v.size()) + " " + k + " x ";
  }
  if (runs > kMaxSweepRuns)
    top.fail("", "expands to " + num(runs) + " runs (" + product + std::to_string(std::max(1, s.lhs_points)) +
                     " LHS points x " +
                     std::to_string(std::max<std::size_t>(1, s.variants.size())) + " variants x " +
                     std::to_string(s.repeats) + " repeats); at most " + num(kMaxSweepRuns) +
                     " runs are valid: split the sweep");
  return s;
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) {
    if (c == '"') o += "\"\"";
    else if (c == '\n' || c == '\r') o += ' ';
    else o += c;
  }
  return o + "\"";
}

std::string json_cell(const nlohmann::json& v) {
  if (v.is_number()) return num(v.get<double>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_null()) return "";
  return v.dump();
}

}  // namespace

SweepSpec parse_sweep_toml(const std::string& text, const std::string& source, const ValidOptions& valid) {
  const toml::table root = config::parse_toml(text, source);
  return read_sweep(Reader(root, source), valid);
}

SweepSpec load_sweep_toml(const fs::path& file, const std::map<std::string, std::set<std::string>>& valid) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw SweepError(file.string() + ": cannot read the sweep file");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_sweep_toml(os.str(), file.string(), valid);
}

std::vector<SweepPoint> expand_sweep(const SweepSpec& spec) {
  // grid combinations, the last parameter fastest
  std::vector<std::vector<std::pair<std::string, double>>> combos(1);
  for (const auto& [name, values] : spec.grid) {
    std::vector<std::vector<std::pair<std::string, double>>> next;
    for (const auto& c : combos)
      for (double v : values) {
        auto d = c;
        d.emplace_back(name, v);
        next.push_back(d);
      }
    combos = next;
  }
  if (spec.lhs_points > 0) {
    const Eigen::MatrixXd u = lab::latin_hypercube(spec.lhs_points, static_cast<int>(spec.lhs.size()), spec.lhs_seed);
    std::vector<std::vector<std::pair<std::string, double>>> next;
    for (const auto& c : combos)
      for (int i = 0; i < u.rows(); ++i) {
        auto d = c;
        for (std::size_t j = 0; j < spec.lhs.size(); ++j) {
          const auto& [lo, hi] = spec.lhs[j].second;
          d.emplace_back(spec.lhs[j].first, lo + 0.5 * (u(i, static_cast<int>(j)) + 1.0) * (hi - lo));
        }
        next.push_back(d);
      }
    combos = next;
  }
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, std::string>>>> variants = spec.variants;
  if (variants.empty()) variants.push_back({"", {}});
  std::vector<SweepPoint> out;
  int index = 0;
  for (const auto& c : combos) {
    for (const auto& [vname, vopts] : variants) {
      ++index;
      for (int r = 1; r <= spec.repeats; ++r) {
        SweepPoint p;
        p.index = index;
        p.variant = vname;
        p.inputs = c;
        p.seed = static_cast<unsigned long long>(r);
        p.args = {spec.protocol, "--threads", "1", "--seed", std::to_string(r)};
        for (const auto& [k, v] : spec.fixed) p.args.insert(p.args.end(), {"--" + option_of(k), v});
        for (const auto& [k, v] : vopts) p.args.insert(p.args.end(), {"--" + option_of(k), v});
        for (const auto& [k, v] : c) p.args.insert(p.args.end(), {"--" + option_of(k), num(v)});
        out.push_back(p);
      }
    }
  }
  return out;
}

SweepReport run_sweep(const SweepSpec& spec, const SweepOptions& opt) {
  const fs::path out = opt.out;
  const std::vector<SweepPoint> points = expand_sweep(spec);
  std::vector<PoolJob> jobs;
  for (const SweepPoint& p : points) {
    PoolJob j;
    const std::string key = job_key(p.args);
    char name[64];
    std::snprintf(name, sizeof name, "p%04d_s%llu_%s", p.index, p.seed, key.substr(0, 8).c_str());
    j.folder = out / "points" / name;
    j.args = p.args;
    j.args.insert(j.args.begin() + 1, {"--out", j.folder.string()});
    j.done_file = j.folder / "summary.json";
    std::string label = "point " + std::to_string(p.index) + (p.variant.empty() ? "" : " (" + p.variant + ")") +
                        " seed " + std::to_string(p.seed) + ":";
    for (const auto& [k, v] : p.inputs) label += " " + k + " " + num(v);
    j.label = label;
    jobs.push_back(j);
  }
  SweepReport rep;
  rep.runs = static_cast<int>(points.size());
  rep.results_csv = out / "results.csv";
  rep.summary_md = out / "summary.md";

  std::vector<std::string> rows(points.size());  // finished rows, in point order
  std::vector<nlohmann::json> values(points.size());
  std::vector<bool> ok(points.size(), false);
  std::string header = "point,variant,seed";
  for (const auto& [k, _] : points.empty() ? std::vector<std::pair<std::string, double>>{} : points[0].inputs) header += "," + k;
  for (const std::string& m : spec.metrics) header += "," + m;
  header += ",status,error,version,wall_s,folder\n";
  auto write_csv = [&] {
    std::string text = header;
    for (const std::string& r : rows)
      if (!r.empty()) text += r;
    write_file_atomic(rep.results_csv, text);
  };
  const auto on_done = [&](std::size_t i, const PoolOutcome& o) {
    const SweepPoint& p = points[i];
    std::ostringstream row;
    row << p.index << ',' << csv_cell(p.variant) << ',' << p.seed;
    for (const auto& [k, v] : p.inputs) row << ',' << num(v);
    std::string status = "ok", error;
    nlohmann::json summary;
    double wall = o.wall_s;
    if (!o.ok) {
      status = "failed";
      error = o.error;
    } else {
      try {
        std::ifstream in(jobs[i].done_file);
        summary = nlohmann::json::parse(in);
        refuse_invalid_run(summary, RunAcceptance{opt.accept.non_quasi_static || spec.accept_non_quasi_static});
        for (const std::string& m : spec.metrics) {
          if (!summary.contains(m)) {
            std::string keys;
            for (auto it = summary.begin(); it != summary.end(); ++it)
              if (!it.value().is_object() && !it.value().is_array()) keys += (keys.empty() ? "" : ", ") + it.key();
            throw std::runtime_error("summary.json has no key '" + m + "' (keys: " + keys + ")");
          }
        }
        if (summary.contains("wall_s") && summary["wall_s"].is_number()) wall = summary["wall_s"].get<double>();
      } catch (const std::exception& e) {
        status = "failed";
        error = jobs[i].done_file.string() + ": " + e.what();
      }
    }
    for (const std::string& m : spec.metrics) row << ',' << (status == "ok" ? csv_cell(json_cell(summary[m])) : "");
    const std::string version = summary.contains("version") ? json_cell(summary["version"]) : std::string(STALKLAB_VERSION);
    row << ',' << status << ',' << csv_cell(error) << ',' << csv_cell(version) << ',' << num(wall) << ','
        << csv_cell(jobs[i].folder.string()) << '\n';
    rows[i] = row.str();
    ok[i] = status == "ok";
    if (ok[i]) values[i] = summary;
    if (o.cached) ++rep.reused;
    if (ok[i]) ++rep.finished;
    else ++rep.failed;
    if (!o.cached) write_csv();  // the reused runs' rows are written with the first new one (or at the end)
  };
  const std::shared_ptr<RunExecutor> engine = make_run_executor(opt.run, out / "slurm", "stalklab-sweep");
  if (opt.run.dry_run) {
    std::fputs(engine->plan(jobs).c_str(), stdout);
    return rep;
  }
  if (!opt.run.quiet) {
    std::printf("sweep %s: %s, %zu runs (%d repeats), %s; results in %s\n",
                spec.name.empty() ? spec.source.c_str() : spec.name.c_str(), spec.protocol.c_str(), points.size(),
                spec.repeats, engine->describe().c_str(), rep.results_csv.string().c_str());
    std::fflush(stdout);
  }
  ensure_directory(out / "points");
  // A rerun keeps the results.csv it finds until it has rows to add: a sweep killed meanwhile leaves every row it had.
  if (!fs::exists(rep.results_csv)) write_csv();
  engine->run(jobs, on_done);
  write_csv();

  // summary: best run per metric (numbers: lowest mean over repeats; true/false: most often true), main effects
  std::ostringstream md;
  md << "# Sweep " << (spec.name.empty() ? spec.source : spec.name) << "\n\n" << rep.finished << " of " << rep.runs
     << " runs finished, " << rep.failed << " failed (results.csv). Ranking rule: for a numeric metric the point with "
        "the lowest mean over its repeats, for a true/false metric the one most often true.\n\n| metric | best point | "
        "inputs | mean |\n|---|---|---|---|\n";
  std::map<int, std::vector<std::size_t>> by_point;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (ok[i]) by_point[points[i].index].push_back(i);
  for (const std::string& m : spec.metrics) {
    int best = -1;
    double best_v = 0.0;
    bool boolean = false;
    for (const auto& [pt, idx] : by_point) {
      double s = 0.0;
      int n = 0;
      for (std::size_t i : idx) {
        const nlohmann::json& v = values[i][m];
        if (v.is_boolean()) {
          boolean = true;
          s += v.get<bool>() ? 1.0 : 0.0;
          ++n;
        } else if (v.is_number()) {
          s += v.get<double>();
          ++n;
        }
      }
      if (!n) continue;
      const double mean = s / n, key = boolean ? -mean : mean;
      if (best < 0 || key < (boolean ? -best_v : best_v)) {
        best = pt;
        best_v = mean;
      }
    }
    if (best < 0) continue;
    const SweepPoint& p = points[by_point[best][0]];
    std::string inputs = p.variant.empty() ? "" : p.variant + " ";
    for (const auto& [k, v] : p.inputs) inputs += k + " = " + num(v) + " ";
    md << "| " << m << " | " << best << " | " << inputs << "| " << num(best_v) << " |\n";
  }
  if (!spec.grid.empty()) {
    md << "\n## Main effects (mean over every other parameter and repeat)\n";
    for (std::size_t g = 0; g < spec.grid.size(); ++g) {
      md << "\n| " << spec.grid[g].first;
      for (const std::string& m : spec.metrics) md << " | " << m;
      md << " |\n|---";
      for (std::size_t k = 0; k < spec.metrics.size(); ++k) md << "|---";
      md << "|\n";
      for (double level : spec.grid[g].second) {
        md << "| " << num(level);
        for (const std::string& m : spec.metrics) {
          double s = 0.0;
          int n = 0;
          for (std::size_t i = 0; i < points.size(); ++i) {
            if (!ok[i] || points[i].inputs[g].second != level) continue;
            const nlohmann::json& v = values[i][m];
            if (v.is_number()) s += v.get<double>(), ++n;
            else if (v.is_boolean()) s += v.get<bool>() ? 1.0 : 0.0, ++n;
          }
          md << " | " << (n ? num(s / n) : "");
        }
        md << " |\n";
      }
    }
  }
  write_file_atomic(rep.summary_md, md.str());
  if (!opt.run.quiet) {
    std::printf("sweep: %d of %d runs finished (%d reused from before), %d failed; wrote %s and %s\n", rep.finished,
                rep.runs, rep.reused, rep.failed, rep.results_csv.string().c_str(), rep.summary_md.string().c_str());
  }
  return rep;
}

}  // namespace stalklab::app
