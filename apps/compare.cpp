#include "apps/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <tuple>

#include "apps/output.h"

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

}  // namespace

std::vector<std::size_t> rank_designs(const std::vector<CompareRow>& rows) {
  std::vector<std::size_t> order(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) order[i] = i;
  auto key = [&](std::size_t i) {
    const CompareRow& r = rows[i];
    const nlohmann::json& s = r.summary;
    const bool severed = r.ok && s.value("severed", false);
    const double inf = std::numeric_limits<double>::infinity();
    return std::make_tuple(r.ok ? 0 : 1, severed ? 0 : 1, r.ok ? drop_rank(s) : 1, r.ok ? num(s, "cutting_energy_J", inf) : inf,
                           r.ok ? num(s, "peak_cutting_force_N", inf) : inf, r.design);
  };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  return order;
}

std::string compare_results_csv(const std::vector<CompareRow>& rows, const std::vector<std::size_t>& order) {
  std::ostringstream o;
  o << "rank,design,severed,time_at_severance_ms,travel_at_severance_mm,peak_cutting_force_N,"
       "travel_at_peak_force_mm,cutting_energy_mJ,broken_bonds,broken_tension,broken_shear,broken_bending,"
       "broken_torsion,crush_zone_width_mm,broken_away_from_cut,peak_tool_torque_N_mm,peak_fruit_end_force_N,peak_vine_end_force_N,"
       "grip_force_set_N,grip_force_mean_N,grip_slip_max_mm,fruit_held,particles,wall_s,design_file,error\n";
  int rank = 0;
  for (std::size_t i : order) {
    const CompareRow& r = rows[i];
    const nlohmann::json& s = r.summary;
    o << ++rank << ',' << csv_field(r.design) << ',';
    if (r.ok) {
      const nlohmann::json modes = s.value("broken_bonds_by_mode", nlohmann::json::object());
      auto mode = [&](const char* m) { return std::to_string(modes.value(m, 0)); };
      const auto held = s.find("fruit_held");
      o << (s.value("severed", false) ? "yes" : "no") << ',' << cell(num(s, "time_at_severance_s"), 1e3) << ','
        << cell(num(s, "travel_at_severance_m"), 1e3) << ',' << cell(num(s, "peak_cutting_force_N")) << ','
        << cell(num(s, "travel_at_peak_force_m"), 1e3) << ',' << cell(num(s, "cutting_energy_J"), 1e3) << ','
        << s.value("broken_bonds", 0) << ',' << mode("tension") << ',' << mode("shear") << ',' << mode("bending")
        << ',' << mode("torsion") << ',' << cell(num(s, "crush_zone_width_m"), 1e3) << ','
        << s.value("broken_bonds_away_from_cut", 0) << ','
        << cell(num(s, "peak_tool_torque_N_m"), 1e3) << ',' << cell(num(s, "peak_fruit_end_force_N")) << ','
        << cell(num(s, "peak_vine_end_force_N")) << ',' << cell(num(s, "grip_force_set_N")) << ','
        << cell(num(s, "grip_force_mean_N")) << ',' << cell(num(s, "grip_slip_max_m"), 1e3) << ','
        << (held == s.end() || held->is_null() ? "" : (held->get<bool>() ? "yes" : "no")) << ','
        << s.value("particles", 0) << ',' << cell(num(s, "wall_s")) << ',' << csv_field(r.design_file) << ",\n";
    } else {
      o << ",,,,,,,,,,,,,,,,,,,,," << csv_field(r.design_file) << ',' << csv_field(r.error) << '\n';
    }
  }
  return o.str();
}

std::string compare_table(const std::vector<CompareRow>& rows, const std::vector<std::size_t>& order, bool markdown) {
  std::ostringstream o;
  const char* head[] = {"#", "design", "severed", "at [mm]", "F_peak [N]", "energy [mJ]", "torque [N mm]",
                        "bonds", "crush [mm]", "fruit", "grip [N]", "slip [um]"};
  std::vector<std::vector<std::string>> table;
  table.emplace_back(std::begin(head), std::end(head));
  int rank = 0;
  for (std::size_t i : order) {
    const CompareRow& r = rows[i];
    const nlohmann::json& s = r.summary;
    char b[12][64];
    std::snprintf(b[0], 64, "%d", ++rank);
    if (!r.ok) {
      table.push_back({b[0], r.design, "FAILED", "", "", "", "", "", "", "", "", ""});
      continue;
    }
    auto f = [&](int k, const char* fmt, double v) {
      if (std::isnan(v)) std::snprintf(b[k], 64, "-");
      else std::snprintf(b[k], 64, fmt, v);
    };
    f(3, "%.2f", num(s, "travel_at_severance_m") * 1e3);
    f(4, "%.2f", num(s, "peak_cutting_force_N"));
    f(5, "%.3f", num(s, "cutting_energy_J") * 1e3);
    f(6, "%.1f", num(s, "peak_tool_torque_N_m") * 1e3);
    std::snprintf(b[7], 64, "%d", s.value("broken_bonds", 0));
    f(8, "%.2f", num(s, "crush_zone_width_m") * 1e3);
    const double set = num(s, "grip_force_set_N"), mean = num(s, "grip_force_mean_N");
    if (std::isnan(set)) std::snprintf(b[10], 64, "none");
    else if (std::isnan(mean)) std::snprintf(b[10], 64, "%.1f (not reached)", set);
    else std::snprintf(b[10], 64, "%.2f / %.1f", mean, set);
    f(11, "%.1f", num(s, "grip_slip_max_m") * 1e6);
    table.push_back({b[0], r.design, s.value("severed", false) ? "yes" : "no", b[3], b[4], b[5], b[6], b[7], b[8],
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
