// `stalklab compare`: the designs' summaries side by side — the ranking, results.csv and the report.
//
// Ranking rule (stated in every table and report): severed designs first; among them, those that keep the fruit
// (held, or no fruit in the scenario) before those that drop it; then lower cutting energy; then lower peak
// cutting force; then the name. Designs whose run failed come last, with their error.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace stalklab::app {

inline constexpr const char* kRankingRule =
    "severed first; then fruit kept (held, or no fruit) before dropped; then lower cutting energy; then lower peak "
    "cutting force";

struct CompareRow {
  std::string design;            // design name
  std::string design_file;
  std::filesystem::path folder;  // the run's folder (summary.json, series.csv, frames/)
  bool ok = false;
  std::string error;             // when !ok
  nlohmann::json summary;        // the run's summary.json when ok
};

// Row indices in rank order.
std::vector<std::size_t> rank_designs(const std::vector<CompareRow>& rows);
// One row per design in rank order; metrics as named columns with units.
std::string compare_results_csv(const std::vector<CompareRow>& rows, const std::vector<std::size_t>& order);
// The ranked table for the terminal (fixed-width) or markdown.
std::string compare_table(const std::vector<CompareRow>& rows, const std::vector<std::size_t>& order, bool markdown);

}  // namespace stalklab::app
