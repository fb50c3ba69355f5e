#include "apps/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <regex>
#include <sstream>
#include <tuple>

#include "apps/output.h"
#include "lab/calibration.h"

namespace stalklab::app {
namespace {

double num(const nlohmann::json& j, const char* key, double missing = std::nan("")) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : missing;
}

// 0: held or no fruit, 1: dropped.
int drop_rank(const nlohmann::json& s) {
  const auto it = s.find("fruit_held");
  return it != s.end() && it->is_boolean() && !it->get<bool>() ? 1 : 0;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string cell(double v, double scale = 1.0) { return std::isnan(v) ? "" : format_number(v * scale); }

std::string held_text(const nlohmann::json& s) {
  const auto it = s.find("fruit_held");
  if (it == s.end() || it->is_null()) return s.value("severed", false) ? "no fruit" : "-";
  return it->get<bool>() ? "held" : "DROPPED";
}

// The summaries of a row's packings (none when it failed).
std::vector<const nlohmann::json*> summaries_of(const CompareRow& r) {
  std::vector<const nlohmann::json*> v;
  if (!r.ok) return v;
  if (r.packings.empty()) v.push_back(&r.summary);
  for (const nlohmann::json& s : r.packings) v.push_back(&s);
  return v;
}

// Mean of the values and its 95 % interval: Student t over two or more values, else the pooled relative SD
// (normal) around the one value, else none.
Interval mean_interval(const std::vector<double>& v, double pooled_relative_sd) {
  Interval iv;
  if (v.empty()) return iv;
  double mean, sd;
  lab::mean_sd(v, mean, sd);
  iv.value = mean;
  const double half = v.size() >= 2 ? lab::ci95_half_width(v) : lab::kNormal975 * pooled_relative_sd * std::abs(mean);
  if (std::isfinite(half)) {  // (no pooled scatter: NaN, no interval)
    iv.low = mean - half;
    iv.high = mean + half;
  }
  return iv;
}

}  // namespace

Interval wilson_interval(int k, int n) {
  Interval iv;
  if (n <= 0) return iv;
  const double z = lab::kNormal975, nn = static_cast<double>(n), p = static_cast<double>(k) / nn;
  const double centre = (p + z * z / (2 * nn)) / (1 + z * z / nn);
  const double half = z / (1 + z * z / nn) * std::sqrt(p * (1 - p) / nn + z * z / (4 * nn * nn));
  iv.value = p;
  iv.low = std::max(0.0, centre - half);
  iv.high = std::min(1.0, centre + half);
  return iv;
}

DesignStats design_stats(const CompareRow& row, double pooled_relative_sd) {
  DesignStats st;
  const std::vector<const nlohmann::json*> runs = summaries_of(row);
  st.packings = static_cast<int>(runs.size());
  int severed = 0, kept = 0;
  std::vector<double> energy, force;
  for (const nlohmann::json* s : runs) {
    severed += s->value("severed", false) ? 1 : 0;
    kept += drop_rank(*s) == 0 ? 1 : 0;
    const double e = num(*s, "cutting_energy_J"), f = num(*s, "peak_cutting_force_N");
    if (std::isfinite(e)) energy.push_back(e);
    if (std::isfinite(f)) force.push_back(f);
  }
  st.severed = wilson_interval(severed, st.packings);
  st.kept = wilson_interval(kept, st.packings);
  const double pooled = st.packings >= 2 ? std::nan("") : pooled_relative_sd;
  st.energy_J = mean_interval(energy, pooled);
  st.force_N = mean_interval(force, pooled);
  if (st.packings >= 2) {
    st.interval_source = std::to_string(st.packings) + " packings";
  } else if (st.packings == 1 && std::isfinite(pooled_relative_sd)) {
    char b[96];
    std::snprintf(b, sizeof b, "pooled packing scatter (SD %.1f %% of the blade force)", 100 * pooled_relative_sd);
    st.interval_source = b;
  } else {
    st.interval_source = st.packings == 0 ? "" : "none (one packing and no pooled scatter)";
  }
  return st;
}

double pooled_shear_scatter(const std::map<std::string, std::string>& provenance) {
  if (const auto it = provenance.find("shear_packing_sd_relative"); it != provenance.end()) {
    try {
      const double v = std::stod(it->second);
      if (v > 0.0 && std::isfinite(v)) return v;
    } catch (const std::exception&) {
    }
  }
  const auto it = provenance.find("verification");
  if (it == provenance.end()) return std::nan("");
  static const std::regex re(R"(shear ([+-]?[0-9.]+) % \(SD ([0-9.]+) % over)");
  std::smatch m;
  if (!std::regex_search(it->second, m, re)) return std::nan("");
  const double error = std::stod(m[1].str()) / 100.0, sd = std::stod(m[2].str()) / 100.0;
  return sd > 0.0 && error > -1.0 ? sd / (1.0 + error) : std::nan("");
}

std::vector<std::size_t> rank_designs(const std::vector<CompareRow>& rows) {
  std::vector<DesignStats> stats;
  for (const CompareRow& r : rows) stats.push_back(design_stats(r, std::nan("")));
  return rank_designs(rows, stats);
}

std::vector<std::size_t> rank_designs(const std::vector<CompareRow>& rows, const std::vector<DesignStats>& stats) {
  std::vector<std::size_t> order(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) order[i] = i;
  auto key = [&](std::size_t i) {
    const CompareRow& r = rows[i];
    const DesignStats& s = stats[i];
    const double inf = std::numeric_limits<double>::infinity();
    auto or_inf = [&](double v) { return r.ok && std::isfinite(v) ? v : inf; };
    return std::make_tuple(r.ok ? 0 : 1, r.ok ? -s.severed.value : 0.0, r.ok ? -s.kept.value : 0.0,
                           or_inf(s.energy_J.value), or_inf(s.force_N.value), r.design);
  };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  return order;
}

std::vector<int> tie_groups(const std::vector<CompareRow>& rows, const std::vector<DesignStats>& stats,
                            const std::vector<std::size_t>& order) {
  std::vector<int> group(order.size(), 1);
  auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  for (std::size_t p = 1; p < order.size(); ++p) {
    const std::size_t a = order[p - 1], b = order[p];
    bool tied = false;
    if (rows[a].ok && rows[b].ok) {
      tied = true;  // identical in every ranked metric
      for (auto m : {&DesignStats::severed, &DesignStats::kept, &DesignStats::energy_J, &DesignStats::force_N}) {
        const Interval &x = stats[a].*m, &y = stats[b].*m;
        if (same(x.value, y.value)) continue;
        tied = x.overlaps(y);  // the metric that orders them
        break;
      }
    }
    group[p] = group[p - 1] + (tied ? 0 : 1);
  }
  return group;
}

std::string compare_results_csv(const std::vector<CompareRow>& rows, const std::vector<std::size_t>& order,
                                const std::vector<DesignStats>& given) {
  std::vector<DesignStats> stats = given;
  if (stats.empty())
    for (const CompareRow& r : rows) stats.push_back(design_stats(r, std::nan("")));
  const std::vector<int> groups = tie_groups(rows, stats, order);
  const std::vector<std::string> head = {
      "rank", "design", "severed", "time_at_severance_ms", "travel_at_severance_mm", "peak_cutting_force_N",
      "travel_at_peak_force_mm", "cutting_energy_mJ", "broken_bonds", "broken_tension", "broken_shear",
      "broken_bending", "broken_torsion", "crush_zone_width_mm", "broken_away_from_cut", "peak_tool_torque_N_mm",
      "peak_fruit_end_force_N", "peak_vine_end_force_N", "grip_force_set_N", "grip_force_mean_N", "grip_slip_max_mm",
      "fruit_held", "particles", "wall_s", "packings", "severed_fraction", "severed_fraction_ci95_low",
      "severed_fraction_ci95_high", "fruit_kept_fraction", "fruit_kept_fraction_ci95_low",
      "fruit_kept_fraction_ci95_high", "cutting_energy_mJ_mean", "cutting_energy_mJ_ci95_low",
      "cutting_energy_mJ_ci95_high", "peak_cutting_force_N_mean", "peak_cutting_force_N_ci95_low",
      "peak_cutting_force_N_ci95_high", "interval_source", "tie_group", "design_file", "error"};
  std::ostringstream o;
  for (std::size_t c = 0; c < head.size(); ++c) o << (c ? "," : "") << head[c];
  o << '\n';
  for (std::size_t p = 0; p < order.size(); ++p) {
    const std::size_t i = order[p];
    const CompareRow& r = rows[i];
    const nlohmann::json& s = r.summary;
    const DesignStats& st = stats[i];
    std::vector<std::string> c(head.size());
    c[0] = std::to_string(p + 1);
    c[1] = csv_field(r.design);
    if (r.ok) {
      const nlohmann::json modes = s.value("broken_bonds_by_mode", nlohmann::json::object());
      auto mode = [&](const char* m) { return std::to_string(modes.value(m, 0)); };
      const auto held = s.find("fruit_held");
      const std::vector<std::string> one = {
          s.value("severed", false) ? "yes" : "no", cell(num(s, "time_at_severance_s"), 1e3),
          cell(num(s, "travel_at_severance_m"), 1e3), cell(num(s, "peak_cutting_force_N")),
          cell(num(s, "travel_at_peak_force_m"), 1e3), cell(num(s, "cutting_energy_J"), 1e3),
          std::to_string(s.value("broken_bonds", 0)), mode("tension"), mode("shear"), mode("bending"),
          mode("torsion"), cell(num(s, "crush_zone_width_m"), 1e3), std::to_string(s.value("broken_bonds_away_from_cut", 0)),
          cell(num(s, "peak_tool_torque_N_m"), 1e3), cell(num(s, "peak_fruit_end_force_N")),
          cell(num(s, "peak_vine_end_force_N")), cell(num(s, "grip_force_set_N")), cell(num(s, "grip_force_mean_N")),
          cell(num(s, "grip_slip_max_m"), 1e3),
          held == s.end() || held->is_null() ? "" : (held->get<bool>() ? "yes" : "no"),
          std::to_string(s.value("particles", 0)), cell(num(s, "wall_s")), std::to_string(st.packings),
          cell(st.severed.value), cell(st.severed.low), cell(st.severed.high), cell(st.kept.value),
          cell(st.kept.low), cell(st.kept.high), cell(st.energy_J.value, 1e3), cell(st.energy_J.low, 1e3),
          cell(st.energy_J.high, 1e3), cell(st.force_N.value), cell(st.force_N.low), cell(st.force_N.high),
          csv_field(st.interval_source)};
      std::copy(one.begin(), one.end(), c.begin() + 2);
    }
    c[head.size() - 3] = std::to_string(groups[p]);
    c[head.size() - 2] = csv_field(r.design_file);
    c[head.size() - 1] = r.ok ? "" : csv_field(r.error);
    for (std::size_t k = 0; k < c.size(); ++k) o << (k ? "," : "") << c[k];
    o << '\n';
  }
  return o.str();
}

std::string compare_table(const std::vector<CompareRow>& rows, const std::vector<std::size_t>& order, bool markdown,
                          const std::vector<DesignStats>& given) {
  std::vector<DesignStats> stats = given;
  if (stats.empty())
    for (const CompareRow& r : rows) stats.push_back(design_stats(r, std::nan("")));
  const std::vector<int> groups = tie_groups(rows, stats, order);
  std::ostringstream o;
  const char* head[] = {"#", "design", "severed", "at [mm]", "F_peak [N]", "energy [mJ]", "torque [N mm]",
                        "bonds", "crush [mm]", "fruit", "grip [N]", "slip [um]"};
  std::vector<std::vector<std::string>> table;
  table.emplace_back(std::begin(head), std::end(head));
  for (std::size_t p = 0; p < order.size(); ++p) {
    const std::size_t i = order[p];
    const CompareRow& r = rows[i];
    const nlohmann::json& s = r.summary;
    const DesignStats& st = stats[i];
    char b[12][64];
    std::snprintf(b[0], 64, "%zu%s", p + 1, p > 0 && groups[p] == groups[p - 1] ? "=" : "");
    if (!r.ok) {
      table.push_back({b[0], r.design, "FAILED", "", "", "", "", "", "", "", "", ""});
      continue;
    }
    auto f = [&](int k, const char* fmt, double v) {
      if (std::isnan(v)) std::snprintf(b[k], 64, "-");
      else std::snprintf(b[k], 64, fmt, v);
    };
    f(3, "%.2f", num(s, "travel_at_severance_m") * 1e3);
    // mean +- half the 95 % interval where one is known (several packings or the pooled scatter)
    auto g = [&](int k, const char* fmt, const Interval& iv, double scale) {
      if (std::isnan(iv.value)) {
        std::snprintf(b[k], 64, "-");
      } else if (iv.known()) {
        char f2[32];
        std::snprintf(f2, sizeof f2, "%s +- %s", fmt, fmt);
        std::snprintf(b[k], 64, f2, iv.value * scale, 0.5 * (iv.high - iv.low) * scale);
      } else {
        std::snprintf(b[k], 64, fmt, iv.value * scale);
      }
    };
    g(4, "%.2f", st.force_N, 1.0);
    g(5, "%.3f", st.energy_J, 1e3);
    f(6, "%.1f", num(s, "peak_tool_torque_N_m") * 1e3);
    std::snprintf(b[7], 64, "%d", s.value("broken_bonds", 0));
    f(8, "%.2f", num(s, "crush_zone_width_m") * 1e3);
    const double set = num(s, "grip_force_set_N"), mean = num(s, "grip_force_mean_N");
    if (std::isnan(set)) std::snprintf(b[10], 64, "none");
    else if (std::isnan(mean)) std::snprintf(b[10], 64, "%.1f (not reached)", set);
    else std::snprintf(b[10], 64, "%.2f / %.1f", mean, set);
    f(11, "%.1f", num(s, "grip_slip_max_m") * 1e6);
    std::string severed = s.value("severed", false) ? "yes" : "no";
    if (st.packings >= 2)
      severed = std::to_string(static_cast<int>(std::lround(st.severed.value * st.packings))) + "/" +
                std::to_string(st.packings);
    table.push_back({b[0], r.design, severed, b[3], b[4], b[5], b[6], b[7], b[8],
                     held_text(s), b[10], b[11]});
  }
  std::vector<std::size_t> width(table[0].size(), 0);
  for (const auto& row : table)
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  for (std::size_t r = 0; r < table.size(); ++r) {
    const auto& row = table[r];
    if (markdown) {
      o << '|';
      for (const auto& c : row) o << ' ' << c << " |";
      o << '\n';
      if (r == 0) {
        o << '|';
        for (std::size_t c = 0; c < row.size(); ++c) o << (c < 2 ? "---|" : "---:|");
        o << '\n';
      }
    } else {
      for (std::size_t c = 0; c < row.size(); ++c) {
        const std::string pad(width[c] - row[c].size(), ' ');
        o << (c == 1 ? row[c] + pad : pad + row[c]) << (c + 1 < row.size() ? "  " : "");
      }
      o << '\n';
    }
  }
  return o.str();
}

}  // namespace stalklab::app
