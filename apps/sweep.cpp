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
#include "lab/doe.h"

namespace stalklab::app {
namespace fs = std::filesystem;

namespace {

class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string line_of(const toml::node* n) {
  return n && n->source().begin.line > 0 ? " (line " + std::to_string(n->source().begin.line) + ")" : "";
}

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& msg, const toml::node* n) {
  throw SweepError(source + ":" + key + ": " + msg + line_of(n));
}

std::string num(double v) { return format_number(v); }

std::string option_of(const std::string& key) {
  std::string o = key;
  std::replace(o.begin(), o.end(), '_', '-');
  return o;
}

std::string value_text(const toml::node& n, const std::string& source, const std::string& key) {
  if (n.is_string()) return *n.value<std::string>();
  if (n.is_integer()) return std::to_string(*n.value<std::int64_t>());
  if (n.is_floating_point()) return num(*n.value<double>());
  if (n.is_boolean()) return *n.value<bool>() ? "true" : "false";
  fail(source, key, "expected a string, number or boolean", &n);
}

void check_option(const std::string& source, const std::string& key, const std::string& protocol,
                  const std::map<std::string, std::set<std::string>>& valid, const toml::node* n) {
  if (valid.empty()) return;
  const auto it = valid.find(protocol);
  if (it == valid.end()) return;
  const std::string opt = option_of(key.substr(key.find_last_of('.') + 1));
  static const std::set<std::string> reserved = {"out", "threads", "seed"};
  if (reserved.count(opt)) fail(source, key, "'" + opt + "' is set by the sweep itself (out, threads, seed)", n);
  if (it->second.count(opt)) return;
  std::string list;
  for (const std::string& v : it->second)
    if (!reserved.count(v)) list += (list.empty() ? "" : ", ") + v;
  fail(source, key, "'" + opt + "' is not an option of `stalklab " + protocol + "` (valid: " + list + ")", n);
}

double as_number(const toml::node& n, const std::string& source, const std::string& key) {
  if (!n.is_number()) fail(source, key, "expected a number", &n);
  const double v = *n.value<double>();
  if (!std::isfinite(v)) fail(source, key, "must be finite", &n);
  return v;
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

// A table's entries in file order (toml++ iterates in key order).
std::vector<std::pair<std::string, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<std::string, const toml::node*>> v;
  for (auto&& [k, n] : t) v.emplace_back(std::string(k.str()), &n);
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    const auto& x = a.second->source().begin;
    const auto& y = b.second->source().begin;
    return x.line != y.line ? x.line < y.line : x.column < y.column;
  });
  return v;
}

}  // namespace

SweepSpec parse_sweep_toml(const std::string& text, const std::string& source,
                           const std::map<std::string, std::set<std::string>>& valid) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw SweepError(source + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  SweepSpec s;
  s.source = source;
  static const std::set<std::string> top = {"name", "protocol", "repeats", "metrics", "fixed", "grid", "lhs", "stalk_variants"};
  for (auto&& [k, n] : root) {
    if (!top.count(std::string(k.str()))) {
      fail(source, std::string(k.str()), "unknown key (valid: name, protocol, repeats, metrics, fixed, grid, lhs, "
                                         "stalk_variants)", &n);
    }
  }
  if (const toml::node* n = root.get("name")) {
    if (!n->is_string()) fail(source, "name", "expected a string", n);
    s.name = *n->value<std::string>();
  }
  if (const toml::node* n = root.get("protocol")) {
    if (!n->is_string()) fail(source, "protocol", "expected a string (shear or bend)", n);
    s.protocol = *n->value<std::string>();
  }
  if (!valid.empty() && !valid.count(s.protocol)) {
    std::string list;
    for (const auto& [p, _] : valid) list += (list.empty() ? "" : ", ") + p;
    fail(source, "protocol", "'" + s.protocol + "' is not a sweepable protocol (valid: " + list + ")", root.get("protocol"));
  }
  if (const toml::node* n = root.get("repeats")) {
    if (!n->is_integer() || *n->value<std::int64_t>() < 1 || *n->value<std::int64_t>() > 1000)
      fail(source, "repeats", "expected an integer from 1 to 1000", n);
    s.repeats = static_cast<int>(*n->value<std::int64_t>());
  }
  if (const toml::node* n = root.get("metrics")) {
    const toml::array* a = n->as_array();
    if (!a || a->empty()) fail(source, "metrics", "expected a non-empty array of summary.json keys", n);
    for (const toml::node& e : *a) {
      if (!e.is_string()) fail(source, "metrics", "every element must be a string (a summary.json key)", &e);
      s.metrics.push_back(*e.value<std::string>());
    }
  } else {
    s.metrics = {"F_max_N"};
  }
  auto table = [&](const char* key) -> const toml::table* {
    const toml::node* n = root.get(key);
    if (n && !n->is_table()) fail(source, key, "expected a table [" + std::string(key) + "]", n);
    return n ? n->as_table() : nullptr;
  };
  if (const toml::table* t = table("fixed")) {
    for (const auto& [k, np] : in_file_order(*t)) {
      const toml::node& n = *np;
      const std::string key = "fixed." + k;
      check_option(source, key, s.protocol, valid, &n);
      s.fixed.emplace_back(k, value_text(n, source, key));
    }
  }
  if (const toml::table* t = table("grid")) {
    for (const auto& [k, np] : in_file_order(*t)) {
      const toml::node& n = *np;
      const std::string key = "grid." + k;
      check_option(source, key, s.protocol, valid, &n);
      const toml::array* a = n.as_array();
      if (!a || a->empty()) fail(source, key, "expected a non-empty array of numbers", &n);
      std::vector<double> v;
      for (const toml::node& e : *a) v.push_back(as_number(e, source, key));
      s.grid.emplace_back(k, v);
    }
  }
  if (const toml::table* t = table("lhs")) {
    for (const auto& [name, np] : in_file_order(*t)) {
      const toml::node& n = *np;
      const std::string key = "lhs." + name;
      if (name == "points") {
        if (!n.is_integer() || *n.value<std::int64_t>() < 1 || *n.value<std::int64_t>() > 100000)
          fail(source, key, "expected an integer from 1 to 100000", &n);
        s.lhs_points = static_cast<int>(*n.value<std::int64_t>());
        continue;
      }
      if (name == "seed") {
        if (!n.is_integer() || *n.value<std::int64_t>() < 0) fail(source, key, "expected an integer >= 0", &n);
        s.lhs_seed = static_cast<unsigned long long>(*n.value<std::int64_t>());
        continue;
      }
      check_option(source, key, s.protocol, valid, &n);
      const toml::array* a = n.as_array();
      if (!a || a->size() != 2) fail(source, key, "expected [low, high]", &n);
      const double lo = as_number(*a->get(0), source, key), hi = as_number(*a->get(1), source, key);
      if (!(lo < hi)) fail(source, key, "low must be below high", &n);
      s.lhs.emplace_back(name, std::make_pair(lo, hi));
    }
    if (s.lhs.empty()) fail(source, "lhs", "names no parameter range ([lhs] needs e.g. wedge_deg = [15, 45])", root.get("lhs"));
    if (s.lhs_points == 0) fail(source, "lhs.points", "missing (the number of Latin-hypercube points)", root.get("lhs"));
  }
  if (const toml::table* t = table("stalk_variants")) {
    for (const auto& [k, np] : in_file_order(*t)) {
      const toml::node& n = *np;
      const std::string key = "stalk_variants." + k;
      const toml::table* vt = n.as_table();
      if (!vt) fail(source, key, "expected a table of options, e.g. { diameter_mm = 3.0 }", &n);
      std::vector<std::pair<std::string, std::string>> opts;
      for (const auto& [ok, onp] : in_file_order(*vt)) {
        const std::string okey = key + "." + ok;
        check_option(source, okey, s.protocol, valid, onp);
        opts.emplace_back(ok, value_text(*onp, source, okey));
      }
      s.variants.emplace_back(k, opts);
    }
  }
  // a parameter given twice would make the runs ambiguous
  std::set<std::string> seen;
  auto once = [&](const std::string& k, const char* where) {
    if (!seen.insert(option_of(k)).second) fail(source, std::string(where) + "." + k, "is set in more than one table", nullptr);
  };
  for (const auto& [k, _] : s.fixed) once(k, "fixed");
  for (const auto& [k, _] : s.grid) once(k, "grid");
  for (const auto& [k, _] : s.lhs) once(k, "lhs");
  return s;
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
  PoolOptions po;
  po.jobs = opt.jobs;
  po.executable = opt.executable;
  po.quiet = opt.quiet;
  po.on_done = [&](std::size_t i, const PoolOutcome& o) {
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
    write_csv();
  };
  const bool slurm = opt.engine == "slurm";
  if (!slurm && opt.engine != "local") throw std::invalid_argument("engine '" + opt.engine + "' (valid: local, slurm)");
  if (opt.dry_run) {
    if (slurm) std::fputs(slurm_dry_run(jobs, po, opt.slurm, out / "slurm").c_str(), stdout);
    for (const PoolJob& j : jobs) {
      if (slurm || fs::exists(j.done_file)) continue;
      std::string line = "stalklab";
      for (const std::string& a : j.args) line += " " + shell_quote(a);
      std::printf("%s\n", line.c_str());
    }
    return rep;
  }
  if (!opt.quiet) {
    const std::string how = slurm ? std::string("as a Slurm job array") : std::to_string(opt.jobs) + " at a time";
    std::printf("sweep %s: %s, %zu runs (%d repeats), %s; results in %s\n",
                spec.name.empty() ? spec.source.c_str() : spec.name.c_str(), spec.protocol.c_str(), points.size(),
                spec.repeats, how.c_str(), rep.results_csv.string().c_str());
    std::fflush(stdout);
  }
  ensure_directory(out / "points");
  write_csv();
  if (slurm) run_pool_slurm(jobs, po, opt.slurm, out / "slurm");
  else run_pool(jobs, po);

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
  if (!opt.quiet) {
    std::printf("sweep: %d of %d runs finished (%d reused from before), %d failed; wrote %s and %s\n", rep.finished,
                rep.runs, rep.reused, rep.failed, rep.results_csv.string().c_str(), rep.summary_md.string().c_str());
  }
  return rep;
}

}  // namespace stalklab::app
