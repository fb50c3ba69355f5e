// `stalklab compare`: the ranking rule and results.csv (one row per design, metrics as named columns with units).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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

// Wilson's score interval against its closed form: 3 of 3 is [n/(n + z^2), 1] = [0.4385, 1]; 0 of 5 is
// [0, z^2/(n + z^2)] = [0, 0.4345]; 5 of 10 is 0.5 -+ 0.2634 (z = 1.96).
TEST(Compare, WilsonIntervalsOfTheSeveredFraction) {
  const double z2 = 1.959963985 * 1.959963985;
  const Interval a = wilson_interval(3, 3), b = wilson_interval(0, 5), c = wilson_interval(5, 10);
  EXPECT_NEAR(a.low, 3.0 / (3.0 + z2), 1e-12);
  EXPECT_DOUBLE_EQ(a.high, 1.0);
  EXPECT_DOUBLE_EQ(b.low, 0.0);
  EXPECT_NEAR(b.high, z2 / (5.0 + z2), 1e-12);
  EXPECT_NEAR(c.high - 0.5, 0.5 - c.low, 1e-12);
  EXPECT_NEAR(c.high - c.low, 2 * 0.26338, 1e-4);
  EXPECT_FALSE(wilson_interval(0, 0).known());
}

// Several packings per design: means and Student-t intervals (t(2) = 4.3027 for three values); one packing: the
// pooled scatter's normal interval; designs whose ordering metric's intervals overlap share a tie group.
TEST(Compare, PackingsGiveMeansIntervalsAndTies) {
  auto design = [](const std::string& name, std::vector<double> energies_mJ, std::vector<bool> severed) {
    CompareRow r = row(name, severed[0], true, energies_mJ[0] * 1e-3, 5.0);
    for (std::size_t k = 0; k < energies_mJ.size(); ++k) {
      CompareRow p = row(name, severed[k], true, energies_mJ[k] * 1e-3, 4.0 + k);
      r.packings.push_back(p.summary);
    }
    return r;
  };
  std::vector<CompareRow> rows = {design("wide_a", {4.0, 5.0, 6.0}, {true, true, true}),
                                  design("wide_b", {4.5, 5.5, 6.5}, {true, true, true}),
                                  design("narrow_c", {9.0, 9.1, 8.9}, {true, true, true}),
                                  design("uncut", {1.0, 1.0, 1.0}, {false, false, true})};
  std::vector<DesignStats> st;
  for (const CompareRow& r : rows) st.push_back(design_stats(r, 0.1));  // pooled scatter unused: 3 packings
  EXPECT_EQ(st[0].packings, 3);
  EXPECT_NEAR(st[0].energy_J.value, 5e-3, 1e-15);
  EXPECT_NEAR(st[0].energy_J.high - st[0].energy_J.value, 4.302653 * 1e-3 / std::sqrt(3.0), 1e-8);
  EXPECT_NEAR(st[0].force_N.value, 5.0, 1e-12);  // 4, 5, 6 N
  EXPECT_NEAR(st[3].severed.value, 1.0 / 3.0, 1e-12);
  EXPECT_EQ(st[0].interval_source, "3 packings");
  const auto order = rank_designs(rows, st);
  std::vector<std::string> names;
  for (auto i : order) names.push_back(rows[i].design);
  EXPECT_EQ(names, (std::vector<std::string>{"wide_a", "wide_b", "narrow_c", "uncut"}));
  // wide_a and wide_b overlap in energy (5.0 +- 2.5 against 5.5 +- 2.5): tied; narrow_c (9.0 +- 0.25) lies above
  // both; uncut severs 1 of 3 ([0.06, 0.79]) against 3 of 3 ([0.44, 1]): the intervals overlap, so it is tied too.
  EXPECT_EQ(tie_groups(rows, st, order), (std::vector<int>{1, 1, 2, 2}));
  const std::string csv = compare_results_csv(rows, order, st);
  EXPECT_NE(csv.find("cutting_energy_mJ_ci95_low"), std::string::npos);
  EXPECT_NE(csv.find(",3 packings,1,"), std::string::npos) << csv;
  const std::string table = compare_table(rows, order, true, st);
  EXPECT_NE(table.find("| 2= | wide_b | 3/3 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| 4= | uncut | 1/3 |"), std::string::npos) << table;
  EXPECT_NE(table.find("5.000 +- 2.484"), std::string::npos) << table;

  // One packing each: the pooled 10 % scatter gives +-19.6 % intervals; 4 and 4.5 mJ overlap, 4 and 8 do not.
  std::vector<CompareRow> one = {row("p", true, true, 4e-3, 5.0), row("q", true, true, 4.5e-3, 5.0),
                                 row("r", true, true, 8e-3, 5.0)};
  std::vector<DesignStats> so;
  for (const CompareRow& r : one) so.push_back(design_stats(r, 0.1));
  EXPECT_NEAR(so[0].energy_J.high, 4e-3 * (1 + 1.959963985 * 0.1), 1e-15);
  EXPECT_NE(so[0].interval_source.find("pooled"), std::string::npos);
  EXPECT_EQ(tie_groups(one, so, rank_designs(one, so)), (std::vector<int>{1, 1, 2}));
  // Without a pooled scatter one packing has no energy interval: nothing is tied on it.
  std::vector<DesignStats> none;
  for (const CompareRow& r : one) none.push_back(design_stats(r, std::nan("")));
  EXPECT_FALSE(none[0].energy_J.known());
  EXPECT_EQ(tie_groups(one, none, rank_designs(one, none)), (std::vector<int>{1, 2, 3}));
}

// The stalk file's pooled blade-force scatter: its own key, else the verification text calibrate writes.
TEST(Compare, PooledScatterFromTheStalkFilesCalibration) {
  EXPECT_DOUBLE_EQ(pooled_shear_scatter({{"shear_packing_sd_relative", "0.12"}}), 0.12);
  const double v = pooled_shear_scatter(
      {{"verification", "feedback on bending -33.6 % (SD 4.1 % over 3 packings); feedback on shear +28.2 % (SD "
                        "14.7 % over 3 packings)"}});
  EXPECT_NEAR(v, 0.147 / 1.282, 1e-12);
  EXPECT_TRUE(std::isnan(pooled_shear_scatter({{"verification", "none"}})));
  EXPECT_TRUE(std::isnan(pooled_shear_scatter({})));
}

}  // namespace
}  // namespace stalklab::app
