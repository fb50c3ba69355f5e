// Bench data for the gap diagnosis: a manifest of samples and the force–displacement curves it names.
//
// Manifest (CSV, lines starting with # are comments, the first other line is the header): one row per sample with
// at least `sample`, `test` (bend | shear) and either `file` (a curve, relative to the manifest) or a scalar result
// (`F_max_N`, `sigma_c_MPa`). Optional metadata: `diameter_mm`, `span_mm`, `speed_mm_per_s`, `length_mm`; a sample
// without one gets the protocol default and the filled key is listed in Sample::filled and Dataset::warnings
// (span_mm for bending samples only; a shear sample gets the default span silently, nothing of it reads it).
// Every other column is a covariate: numeric when every non-empty value parses as a number, else a group label
// (a batch, a position on the plant). Empty cells are missing values, and so are NA, N/A and NaN.
// Cells may be double-quoted (RFC 4180: a quoted cell may hold commas, "" is a quote).
//
// Curve files (load_curve detects the format):
// - two-column CSV with units in the header: `displacement_mm,force_N`, `Displacement (mm),Force (N)`,
//   `extension [in],load [lbf]`; displacement units mm, cm, m, um/µm, in; force units N, kN, mN, gf/g, kgf/kg, lbf;
//   the displacement column is the one whose name says displacement/extension/deflection/distance/position/travel,
//   else the first;
// - texture-analyser exports (Stable Micro Systems Exponent style): any header lines, then a row naming columns
//   among Force, Distance, Time with units in brackets or parentheses, tab or comma separated, optional units row;
// - Instron Bluehill raw CSV: `General : ...` / `Specimen notes : ...` header lines, then `Time,Extension,Load`,
//   a units row such as `(s),(mm),(N)`, and quoted numbers.
// In every format, lines starting with # are comments. Values are converted to SI; the force is flipped when the
// loading part (up to the largest |F|) is mostly negative (tension-positive exports), and the displacement is
// the travel from the first point, increasing towards the peak.
// Malformed input throws DataError with FILE:LINE and what would be valid.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace stalklab::gap {

class DataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class TestKind { kBend, kShear };
const char* to_string(TestKind t);  // "bend" | "shear"

struct Curve {
  std::vector<double> displacement;  // [m], tool travel, increasing on the loading part
  std::vector<double> force;         // [N], compressive reaction on the tool positive
  std::string source;                // file name (messages)
  std::string format;                // "two-column" | "texture-analyser" | "bluehill" | "simulated"
};

struct Sample {
  std::string id;
  TestKind test = TestKind::kBend;
  std::optional<Curve> curve;        // from `file`
  std::optional<double> f_max;       // [N] scalar result (F_max_N); empty with only a curve (its peak is used)
  std::optional<double> sigma_c;     // [Pa] scalar result (sigma_c_MPa)
  double diameter = 0.0;             // [m]
  double span = 0.0;                 // [m] bending support span
  double speed = 0.0;                // [m/s] test speed of the bench
  double length = 0.0;               // [m]
  std::vector<std::string> filled;   // metadata keys filled from the protocol defaults ("diameter_mm", ...)
  std::map<std::string, double> numeric;       // numeric covariates present for this sample
  std::map<std::string, std::string> labels;   // group covariates present for this sample
  int line = 0;                      // manifest line
};

struct ProtocolDefaults {            // the paper's protocol (DESIGN.md "Lab protocols")
  double diameter = 3.68e-3;         // [m] mean of 100 stalks
  double length = 43.84e-3;          // [m]
  double span = 30e-3;               // [m] bending span L3
  double speed = 2e-3;               // [m/s] 2 mm/s, both tests
};

struct Dataset {
  std::filesystem::path manifest;
  std::vector<Sample> samples;
  std::vector<std::string> numeric_covariates;  // column order
  std::vector<std::string> group_covariates;
  std::vector<std::string> warnings;            // "FILE:LINE: sample S: diameter_mm missing, 3.68 mm (protocol default) used"
};

// Reads a manifest and the curves it names. Throws DataError naming FILE:LINE and the column.
Dataset load_manifest(const std::filesystem::path& manifest, const ProtocolDefaults& defaults = {});
Dataset parse_manifest(std::string_view text, const std::filesystem::path& manifest,
                       const ProtocolDefaults& defaults = {});

// Reads a curve file in any of the formats above. `name` labels messages.
Curve load_curve(const std::filesystem::path& file);
Curve parse_curve(std::string_view text, const std::string& name);

// Writes a two-column curve `displacement_mm,force_N` (full precision; atomically: temp file then rename).
void write_curve_csv(const Curve& c, const std::filesystem::path& file);

// The subset of samples whose column `column` (a covariate, `test` or `sample`) equals `value`; throws DataError
// naming the column and the values present when the column is unknown.
std::vector<int> select_samples(const Dataset& d, const std::string& column, const std::string& value);

}  // namespace stalklab::gap
