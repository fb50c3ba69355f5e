// `stalklab compare`: the designs' summaries side by side — the ranking, results.csv and the report.
//
// Ranking rule (stated in every table and report): severed designs first; among them, those that keep the fruit
// (held, or no fruit in the scenario) before those that drop it; then lower cutting energy; then lower peak
// cutting force; then the name. Designs whose run failed come last, with their error. With several packings per
// design (`--packings N`) the metrics are the packings' means: the fraction severed, the fraction that kept the
// fruit, the mean energy and the mean peak force.
//
// Uncertainty: every ranked metric gets a 95 % interval, from the design's own packings when it has two or more
// (the fractions: Wilson's score interval; the means: Student t with n - 1 degrees of freedom), else, for energy
// and force, from the stalk's pooled packing scatter (the relative SD of the blade force over its calibration's
// verification packings, normal interval, the same relative width for the energy), else none. Two designs next
// to each other in the ranking are tied when the intervals of the metric that orders them overlap: no ranked
// difference then rests on the packing or on rounding.
#pragma once

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <map>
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
  std::filesystem::path folder;  // the first packing's run folder (summary.json, series.csv, frames/)
  bool ok = false;               // every packing's run succeeded
  std::string error;             // when !ok (the first failure)
  nlohmann::json summary;        // the first packing's summary.json when ok
  std::vector<nlohmann::json> packings;  // every packing's summary.json (empty: `summary` is the only one)
};

// A metric's value and its 95 % interval (NaN bounds: none known).
struct Interval {
  double value = std::nan("");
  double low = std::nan(""), high = std::nan("");
  bool known() const { return std::isfinite(low) && std::isfinite(high); }
  bool overlaps(const Interval& o) const { return known() && o.known() && low <= o.high && o.low <= high; }
};

struct DesignStats {
  int packings = 0;
  Interval severed;              // fraction of packings severed
  Interval kept;                 // fraction that kept the fruit (held, or no fruit)
  Interval energy_J;             // mean cutting energy
  Interval force_N;              // mean peak cutting force
  std::string interval_source;   // "N packings", "pooled packing scatter (SD x % of the blade force)", "none"
};

// Wilson's score interval (95 %) of k successes in n trials; n = 0 gives NaN.
Interval wilson_interval(int k, int n);

// The statistics of one design's packings; `pooled_relative_sd` (NaN: none) serves designs with one packing.
DesignStats design_stats(const CompareRow& row, double pooled_relative_sd);

// The blade force's relative packing SD from a stalk file's [calibration] table: `shear_packing_sd_relative`, or
// the verification text that `stalklab calibrate` writes ("... shear +28.2 % (SD 14.7 % over 3 packings)", the
// SD as a share of the target: divided by 1 + the error). NaN when neither is there.
double pooled_shear_scatter(const std::map<std::string, std::string>& provenance);

// Row indices in rank order (the statistics' values; one per row).
std::vector<std::size_t> rank_designs(const std::vector<CompareRow>& rows);
std::vector<std::size_t> rank_designs(const std::vector<CompareRow>& rows, const std::vector<DesignStats>& stats);
// Per ranked position, the tie group (1, 2, ...): a position shares its group with the one above when the two
// are tied (above). Failed designs get their own groups.
std::vector<int> tie_groups(const std::vector<CompareRow>& rows, const std::vector<DesignStats>& stats,
                            const std::vector<std::size_t>& order);
// One row per design in rank order; metrics as named columns with units (the first packing's, as one run gives
// them), then the ranked metrics' means and 95 % intervals over the packings and the tie group.
std::string compare_results_csv(const std::vector<CompareRow>& rows, const std::vector<std::size_t>& order,
                                const std::vector<DesignStats>& stats = {});
// The ranked table for the terminal (fixed-width) or markdown; with stats, energy and force as mean +- half-width,
// severance as k/N, and "=" after the rank of a design tied with the one above.
std::string compare_table(const std::vector<CompareRow>& rows, const std::vector<std::size_t>& order, bool markdown,
                          const std::vector<DesignStats>& stats = {});

}  // namespace stalklab::app
