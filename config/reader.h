// One reader for StalkLab's TOML files (tools, stalk parameters, designs, sweeps). A Reader wraps one table; every
// getter marks the key it asks for as looked up, and finish() refuses any key of the table the code never asked for,
// listing as valid exactly the keys it did ask for. The list of valid keys is therefore the code that reads them and
// cannot drift from it (the idea of pbrt-v4's ParameterDictionary: `lookedUp` flags and ReportUnused()).
//
// Messages read "FILE:table.key: what is wrong (what would be valid) (line N)"; an unknown key gets a did-you-mean
// among the looked-up keys. Quantity keys carry their unit in the name when it is not SI (DESIGN.md, Units):
// `speed` [m/s] or `speed_mm_per_s` [mm/s], one spelling per key, converted to SI once, here.
//
// Order of use, per table: look every key up (getters check types), call finish(), then check what spans keys
// (a required key, a key valid only with another): a misspelt key is then reported as unknown, not as missing.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <toml++/toml.h>
#include "common/units.h"

namespace stalklab::config {

// A bad configuration file; what() names the file, the key and, where known, the line.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// One spelling of a quantity key.
struct Unit {
  const char* suffix;  // appended to the key's base name ("" = the SI spelling)
  double factor;       // [SI per unit]
  const char* label;   // for messages
};
using UnitFamily = std::vector<Unit>;  // the spellings of one kind of quantity; first entry: the SI one

inline constexpr double kDegree = units::kDegree;  // [rad per deg]
inline const UnitFamily kLength{{"", 1.0, "m"}, {"_mm", 1e-3, "mm"}};
inline const UnitFamily kSpeed{{"", 1.0, "m/s"}, {"_mm_per_s", 1e-3, "mm/s"}};
inline const UnitFamily kAcceleration{{"", 1.0, "m/s^2"}, {"_mm_per_s2", 1e-3, "mm/s^2"}};
inline const UnitFamily kAngle{{"", 1.0, "rad"}, {"_deg", kDegree, "deg"}};
inline const UnitFamily kAngularSpeed{{"", 1.0, "rad/s"}, {"_deg_per_s", kDegree, "deg/s"}};
inline const UnitFamily kAngularAcceleration{{"", 1.0, "rad/s^2"}, {"_deg_per_s2", kDegree, "deg/s^2"}};
inline const UnitFamily kTime{{"", 1.0, "s"}, {"_ms", 1e-3, "ms"}};
inline const UnitFamily kModulus{{"", 1.0, "Pa"}, {"_MPa", 1e6, "MPa"}, {"_GPa", 1e9, "GPa"}};
inline const UnitFamily kDensity{{"", 1.0, "kg/m^3"}};
inline const UnitFamily kDimensionless{{"", 1.0, "-"}};

// A number as read, converted to SI.
struct Quantity {
  double si = 0.0;     // [SI]
  double raw = 0.0;    // as written
  std::string key;     // the spelling used
  std::string unit;    // its unit's label, for messages ("" for a plain key)
  double factor = 1.0; // [SI per unit as written]
};

// Three numbers as read, converted to SI.
struct Vector3 {
  Eigen::Vector3d si = Eigen::Vector3d::Zero();  // [SI]
  std::string key;                               // the spelling used
};

// Parses TOML text; a syntax error is a ConfigError "SOURCE:LINE:COLUMN: TOML syntax error: ...".
toml::table parse_toml(std::string_view text, const std::string& source);

// "a, b, c".
std::string join(const std::vector<std::string>& items);
// A value's TOML type for messages ("string", "integer", "table").
std::string type_name(const toml::node& n);
// A number as a message shows it (C locale, 6 significant digits: 0.2, -1e+11).
std::string format_number(double v);

class Reader {
 public:
  static constexpr std::int64_t kNoMax = std::numeric_limits<std::int64_t>::max();

  // `path`: the table's key path in messages, "" for a file's top level (or "tools[2]" for a table that another
  // file embeds: its keys then read FILE:tools[2].key).
  Reader(const toml::table& table, std::string source, std::string path = "");

  const std::string& source() const;
  const std::string& path() const;
  std::string key_path(const std::string& key) const;  // "path.key"
  std::string where() const;                           // "SOURCE:path" ("SOURCE" at the top level)

  // Throws "SOURCE:path.key: message (line N)"; key "" names the table itself.
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

  // Whether the key is present. A presence test is not a read: it leaves the key unmarked.
  bool has(const std::string& key) const;

  // ---- getters: each marks its key(s) as looked up, present or not; an absent key gives nullopt ----

  // The raw value, for shapes the getters below do not cover.
  const toml::node* node(const std::string& key) const;
  // A quantity under one of its spellings base + suffix (two spellings at once are refused).
  std::optional<Quantity> quantity(const std::string& base, const UnitFamily& family) const;
  // A plain key: value * scale [SI]. `valid` says what is accepted ("> 0 mm"), for the message on a wrong type.
  std::optional<Quantity> number(const std::string& key, double scale = 1.0, const std::string& valid = "") const;
  // Three numbers under one of the spellings base + suffix, each finite.
  std::optional<Vector3> vector_quantity(const std::string& base, const UnitFamily& family) const;
  // Three numbers under a plain key, times scale, each finite.
  std::optional<Vector3> vector3(const std::string& key, double scale = 1.0) const;
  // A string; with `allowed`, one of them.
  std::optional<std::string> string(const std::string& key, const std::vector<std::string>& allowed = {}) const;
  std::optional<bool> boolean(const std::string& key) const;
  // An integer in [min_value, max_value].
  std::optional<std::int64_t> integer(const std::string& key, std::int64_t min_value,
                                      std::int64_t max_value = kNoMax) const;
  // A sub-table, read by a child reader (its own finish()).
  std::optional<Reader> table(const std::string& key) const;
  // An array of tables ([[key]] or key = [{...}, ...]), one child reader each ("path.key[i]"); empty when absent.
  std::vector<Reader> tables(const std::string& key) const;
  // Every entry in file order, all marked: for a table whose keys are names the caller checks itself.
  std::vector<std::pair<std::string, const toml::node*>> entries() const;

  // ---- after the lookups ----

  // A quantity that must be given: "missing required key (give 'speed' [m/s] or 'speed_mm_per_s' [mm/s])".
  Quantity require(const std::optional<Quantity>& q, const std::string& base, const UnitFamily& family) const;
  // "'speed' [m/s] or 'speed_mm_per_s' [mm/s]".
  static std::string spellings(const std::string& base, const UnitFamily& family);

  // Range checks on a value read above; messages name the key as written and its unit.
  double positive(const Quantity& q, bool allow_infinite = false) const;  // > 0, finite unless allow_infinite
  double non_negative(const Quantity& q) const;                          // >= 0, finite
  double finite(const Quantity& q) const;
  double above(const Quantity& q, double min_si, const std::string& valid) const;              // > min_si, finite
  double within(const Quantity& q, double lo_si, double hi_si, const std::string& valid) const;  // [lo, hi]
  // "RAW is out of range (valid: VALID)".
  [[noreturn]] void out_of_range(const Quantity& q, const std::string& valid) const;
  // The vector normalised; [0, 0, 0] is refused.
  Eigen::Vector3d unit_vector(const Vector3& v) const;

  // Refuses the first key (in key order) never looked up: "unknown key 'k' (did you mean 'x'? valid: ...)", with the
  // unit spellings when the key starts like a quantity, and a hint when the key is one of an enclosing table's (a
  // key written after a [header] belongs to that header's table). Call it once all of the table's keys have been
  // looked up; calling it again is harmless.
  void finish() const;
  // The keys looked up so far, in the order first asked for: the table's valid keys.
  const std::vector<std::string>& looked_up() const;

 private:
  struct State;
  struct Spelling {
    std::string key;    // base + suffix
    const Unit* unit;
  };
  Reader(const toml::table& table, const Reader& parent, std::string path);
  // Marks every spelling of `base`; the one the table gives (nullopt: none); two at once are refused.
  std::optional<Spelling> spelling(const std::string& base, const UnitFamily& family) const;
  void mark(const std::string& key) const;
  void mark_quantity(const std::string& base, const UnitFamily& family) const;

  std::shared_ptr<State> state_;  // shared by copies, so that a copy's lookups count for the table
};

}  // namespace stalklab::config
