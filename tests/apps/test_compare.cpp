// `stalklab compare`: the ranking rule and results.csv (one row per design, metrics as named columns with units).
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "apps/compare.h"

namespace stalklab::app {
namespace {

CompareRow row(const std::string& name, bool severed, const nlohmann::json& held, double energy_J, double force_N) {
  CompareRow r;
  r.design = name;
  r.design_file = name + ".toml";
  r.ok = true;
  r.summary = {{"severed", severed},        {"fruit_held", held},  {"cutting_energy_J", energy_J},
               {"peak_cutting_force_N", force_N}, {"broken_bonds", 10},
               {"broken_bonds_by_mode", {{"tension", 1}, {"shear", 7}, {"bending", 2}, {"torsion", 0}}},
               {"travel_at_severance_m", severed ? nlohmann::json(2e-3) : nlohmann::json(nullptr)},
               {"peak_tool_torque_N_m", nullptr}, {"particles", 100}};
  return r;
}

TEST(Compare, RankingSeveredThenFruitKeptThenEnergyThenForce) {
  std::vector<CompareRow> rows;
  rows.push_back(row("not_cut", false, nullptr, 1e-3, 1.0));           // cheapest, but does not cut
  rows.push_back(row("drops_fruit", true, false, 2e-3, 2.0));
  rows.push_back(row("costly", true, true, 9e-3, 3.0));
  rows.push_back(row("cheap", true, true, 4e-3, 9.0));
  rows.push_back(row("cheap_low_force", true, true, 4e-3, 5.0));      // same energy, lower force
  rows.push_back(row("no_fruit", true, nullptr, 5e-3, 1.0));          // no fruit in the scenario: kept
  CompareRow failed;
  failed.design = "broken";
  failed.design_file = "broken.toml";
  failed.error = "exit status 2: bad key";
  rows.push_back(failed);
  const auto order = rank_designs(rows);
  std::vector<std::string> names;
  for (auto i : order) names.push_back(rows[i].design);
  EXPECT_EQ(names, (std::vector<std::string>{"cheap_low_force", "cheap", "no_fruit", "costly", "drops_fruit", "not_cut",
                                             "broken"}));
}

TEST(Compare, ResultsCsvHasOneRowPerDesignWithUnitsInTheColumnNames) {
  std::vector<CompareRow> rows = {row("a", true, true, 4e-3, 5.0), row("b", false, nullptr, 1e-3, 1.0)};
  CompareRow failed;
  failed.design = "c";
  failed.design_file = "c,1.toml";
  failed.error = "it \"failed\"";
  rows.push_back(failed);
  const std::string csv = compare_results_csv(rows, rank_designs(rows));
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  for (const char* col : {"rank", "design", "severed", "peak_cutting_force_N", "cutting_energy_mJ", "travel_at_severance_mm",
                          "peak_tool_torque_N_mm", "crush_zone_width_mm", "fruit_held", "grip_force_mean_N", "error"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  const auto columns = std::count(header.begin(), header.end(), ',');
  int n = 0;
  std::vector<std::string> lines;
  while (std::getline(in, line)) {
    lines.push_back(line);
    ++n;
  }
  ASSERT_EQ(n, 3);
  EXPECT_EQ(lines[0].rfind("1,a,yes,", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find(",4,"), std::string::npos) << "energy in mJ: " << lines[0];
  EXPECT_EQ(std::count(lines[0].begin(), lines[0].end(), ','), columns);
  EXPECT_EQ(lines[1].rfind("2,b,no,", 0), 0u);
  // The failed design: quoted file name and error, same column count outside the quotes.
  EXPECT_EQ(lines[2].rfind("3,c,", 0), 0u);
  EXPECT_NE(lines[2].find("\"c,1.toml\",\"it \"\"failed\"\"\""), std::string::npos) << lines[2];
  const std::string table = compare_table(rows, rank_designs(rows), true);
  EXPECT_NE(table.find("| 3 | c | FAILED |"), std::string::npos) << table;
}

}  // namespace
}  // namespace stalklab::app
