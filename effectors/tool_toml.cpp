// Tool TOML reader: the only file that includes toml++ in effectors/. Schema: tool_toml.h.
#include "effectors/tool_toml.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <locale>
#include <numbers>
#include <optional>
#include <sstream>
#include <utility>

namespace stalklab::effectors {
namespace {

namespace fs = std::filesystem;

// ---- units ----

struct Unit {
  const char* suffix;  // appended to the key's base name ("" = the SI spelling)
  double factor;       // [SI per unit]
  const char* label;   // for messages
};
using Family = std::vector<Unit>;  // first entry: the SI spelling

constexpr double kDeg = std::numbers::pi / 180.0;
const Family kLength{{"", 1.0, "m"}, {"_mm", 1e-3, "mm"}};
const Family kSpeed{{"", 1.0, "m/s"}, {"_mm_per_s", 1e-3, "mm/s"}};
const Family kAcceleration{{"", 1.0, "m/s^2"}, {"_mm_per_s2", 1e-3, "mm/s^2"}};
const Family kAngle{{"", 1.0, "rad"}, {"_deg", kDeg, "deg"}};
const Family kAngularSpeed{{"", 1.0, "rad/s"}, {"_deg_per_s", kDeg, "deg/s"}};
const Family kAngularAcceleration{{"", 1.0, "rad/s^2"}, {"_deg_per_s2", kDeg, "deg/s^2"}};
const Family kTime{{"", 1.0, "s"}, {"_ms", 1e-3, "ms"}};
const Family kModulus{{"", 1.0, "Pa"}, {"_MPa", 1e6, "MPa"}, {"_GPa", 1e9, "GPa"}};
const Family kDensity{{"", 1.0, "kg/m^3"}};
const Family kDimensionless{{"", 1.0, "-"}};

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string format_number(double v) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << v;
  return s.str();
}

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const int up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string type_name(const toml::node& n) {
  std::ostringstream s;
  s << n.type();
  return s.str();
}

// The keys of a tool file's top level (parse_tool_table), for the hint about a key placed after a header.
bool is_top_level_key(const std::string& key) {
  static const std::vector<std::string> kKeys{"name",     "reference_point", "reference_point_mm", "mesh",
                                              "material", "tool_from_mesh",  "world_from_tool",    "motion"};
  return std::find(kKeys.begin(), kKeys.end(), key) != kKeys.end();
}

// A key the reader accepts: a plain key, or a quantity with unit spellings.
struct KeyDecl {
  std::string name;
  const Family* family = nullptr;  // nullptr: plain key (string, table, integer, dimensionless vector)
};

struct Context {
  std::string source;  // file name for messages
  fs::path base_dir;   // for relative mesh paths
};

// A number read from a quantity key, converted to SI.
struct Number {
  double si = 0.0;         // [SI]
  double raw = 0.0;        // as written
  std::string key;         // the spelling used
  const Unit* unit = nullptr;
};

struct Vector {
  Eigen::Vector3d si = Eigen::Vector3d::Zero();
  std::string key;
};

// Reads one TOML table; every message names SOURCE:key.path.
class Reader {
 public:
  Reader(const toml::table& table, const Context& ctx, std::string path)
      : table_(&table), ctx_(&ctx), path_(std::move(path)) {}

  const std::string& path() const { return path_; }
  const Context& context() const { return *ctx_; }
  std::string key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::string where() const { return ctx_->source + (path_.empty() ? "" : ":" + path_); }

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    const std::string at_key = key.empty() ? path_ : key_path(key);
    std::string text = ctx_->source + (at_key.empty() ? "" : ":" + at_key) + ": " + message;
    const toml::node* at = key.empty() ? nullptr : table_->get(key);
    if (at && at->source().begin.line > 0) text += " (line " + std::to_string(at->source().begin.line) + ")";
    throw ToolError(text);
  }

  // Sets the valid keys (quantities expand to their unit spellings) and refuses any other key.
  void declare(const std::vector<KeyDecl>& keys) {
    valid_.clear();
    for (const KeyDecl& k : keys) {
      if (!k.family) {
        valid_.push_back(k.name);
        continue;
      }
      for (const Unit& u : *k.family) valid_.push_back(k.name + u.suffix);
    }
    for (auto&& [key, node] : *table_) {
      const std::string name(key.str());
      if (std::find(valid_.begin(), valid_.end(), name) != valid_.end()) continue;
      std::string hint;
      int best = 1 << 30;
      for (const std::string& v : valid_) {
        const int d = edit_distance(name, v);
        if (d < best) {
          best = d;
          hint = v;
        }
      }
      const bool close = best <= std::max<int>(2, static_cast<int>(name.size()) / 3);
      std::string text = ctx_->source + ":" + key_path(name) + ": unknown key '" + name + "' (" +
                         (close ? "did you mean '" + hint + "'? " : "") + "valid: " + join(valid_) + ")";
      if (!path_.empty() && is_top_level_key(name)) {
        text += "; '" + name + "' is a top-level key: in TOML a key after a [table] header belongs to that "
                "table, so write top-level keys before the first header";
      }
      if (key.source().begin.line > 0) text += " (line " + std::to_string(key.source().begin.line) + ")";
      throw ToolError(text);
    }
  }

  const toml::node* find(const std::string& key) const { return table_->get(key); }
  bool has(const std::string& key) const { return find(key) != nullptr; }

  std::optional<Number> quantity(const std::string& base, const Family& family) const {
    std::optional<Number> out;
    for (const Unit& u : family) {
      const std::string key = base + u.suffix;
      const toml::node* n = find(key);
      if (!n) continue;
      if (out) fail(key, "give one of '" + out->key + "' and '" + key + "', not both");
      if (!n->is_number()) fail(key, "expected a number [" + std::string(u.label) + "], got " + type_name(*n));
      const double raw = *n->value<double>();
      out = Number{raw * u.factor, raw, key, &u};
    }
    return out;
  }

  Number required_quantity(const std::string& base, const Family& family) const {
    std::optional<Number> q = quantity(base, family);
    if (!q) fail(base, "missing required key (give " + spellings(base, family) + ")");
    return *q;
  }

  std::optional<Vector> vector(const std::string& base, const Family& family) const {
    std::optional<Vector> out;
    for (const Unit& u : family) {
      const std::string key = base + u.suffix;
      const toml::node* n = find(key);
      if (!n) continue;
      if (out) fail(key, "give one of '" + out->key + "' and '" + key + "', not both");
      const toml::array* a = n->as_array();
      if (!a || a->size() != 3) {
        fail(key, "expected an array of 3 numbers [" + std::string(u.label) + "], got " +
                      (a ? "an array of " + std::to_string(a->size()) : type_name(*n)));
      }
      Vector v;
      v.key = key;
      for (int i = 0; i < 3; ++i) {
        const toml::node* e = a->get(static_cast<std::size_t>(i));
        if (!e->is_number()) fail(key, "element " + std::to_string(i) + " is a " + type_name(*e) + ", expected a number");
        v.si[i] = *e->value<double>() * u.factor;
      }
      if (!v.si.allFinite()) fail(key, "every element must be finite");
      out = v;
    }
    return out;
  }

  std::optional<std::string> string(const std::string& key, const std::vector<std::string>& allowed = {}) const {
    const toml::node* n = find(key);
    if (!n) return std::nullopt;
    if (!n->is_string()) {
      fail(key, "expected a string" + (allowed.empty() ? std::string() : " (one of " + join(allowed) + ")") +
                    ", got " + type_name(*n));
    }
    std::string s = *n->value<std::string>();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
      fail(key, "'" + s + "' is not valid (valid: " + join(allowed) + ")");
    }
    return s;
  }

  std::optional<int> integer(const std::string& key, int min_value) const {
    const toml::node* n = find(key);
    if (!n) return std::nullopt;
    if (!n->is_integer()) fail(key, "expected an integer >= " + std::to_string(min_value) + ", got " + type_name(*n));
    const std::int64_t v = n->as_integer()->get();
    if (v < min_value || v > 1'000'000) {
      fail(key, std::to_string(v) + " is out of range (valid: " + std::to_string(min_value) + " to 1000000)");
    }
    return static_cast<int>(v);
  }

  std::optional<Reader> table(const std::string& key) const {
    const toml::node* n = find(key);
    if (!n) return std::nullopt;
    if (!n->is_table()) fail(key, "expected a table, got " + type_name(*n));
    return Reader(*n->as_table(), *ctx_, key_path(key));
  }

  // An array of tables ([[key]] or key = [{...}, ...]); empty when absent.
  std::vector<Reader> tables(const std::string& key) const {
    std::vector<Reader> out;
    const toml::node* n = find(key);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(key, "expected an array of tables ([[" + key_path(key) + "]]), got " + type_name(*n));
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = a->get(i)->as_table();
      if (!t) fail(key, "element " + std::to_string(i) + " is a " + type_name(*a->get(i)) + ", expected a table");
      out.emplace_back(*t, *ctx_, key_path(key) + "[" + std::to_string(i) + "]");
    }
    return out;
  }

  // ---- range checks (messages name the key as written and its unit) ----

  // > 0; infinity allowed when `allow_infinite`.
  double positive(const Number& n, bool allow_infinite = false) const {
    if (!(n.si > 0.0) || (!allow_infinite && std::isinf(n.si))) {
      fail(n.key, format_number(n.raw) + " is out of range (valid: > 0 " + n.unit->label +
                      (allow_infinite ? ", or inf" : ", finite") + ")");
    }
    return n.si;
  }
  double non_negative(const Number& n) const {
    if (!(n.si >= 0.0) || std::isinf(n.si)) {
      fail(n.key, format_number(n.raw) + " is out of range (valid: >= 0 " + n.unit->label + ", finite)");
    }
    return n.si;
  }
  double finite(const Number& n) const {
    if (!std::isfinite(n.si)) fail(n.key, format_number(n.raw) + " is not valid (valid: a finite number)");
    return n.si;
  }
  Eigen::Vector3d unit_vector(const Vector& v) const {
    const double len = v.si.norm();
    if (!(len > 0.0)) fail(v.key, "[0, 0, 0] has no direction (valid: a non-zero 3-vector; it is normalised)");
    return v.si / len;
  }

 private:
  // "'speed' [m/s] or 'speed_mm_per_s' [mm/s]"
  static std::string spellings(const std::string& base, const Family& family) {
    std::string out;
    for (std::size_t i = 0; i < family.size(); ++i) {
      out += (i == 0 ? "" : " or ") + ("'" + base + family[i].suffix + "' [" + family[i].label + "]");
    }
    return out;
  }

  const toml::table* table_;
  const Context* ctx_;
  std::string path_;
  std::vector<std::string> valid_;
};

// ---- frames ----

geometry::RigidTransform parse_frame(const Reader& r) {
  Reader t = r;
  t.declare({{"translation", &kLength}, {"axis"}, {"angle", &kAngle}});
  geometry::RigidTransform x;
  if (auto v = t.vector("translation", kLength)) x.translation = v->si;
  const std::optional<Vector> axis = t.vector("axis", kDimensionless);
  const std::optional<Number> angle = t.quantity("angle", kAngle);
  if (angle && !axis) t.fail("", "'" + angle->key + "' needs 'axis' (the rotation axis, a non-zero 3-vector)");
  if (axis && !angle) t.fail("axis", "needs 'angle' or 'angle_deg' (the rotation about it)");
  if (angle) x = geometry::RigidTransform::from_axis_angle(t.unit_vector(*axis), t.finite(*angle), x.translation);
  return x;
}

// ---- mesh ----

template <class P>
struct ParamSpec {
  enum Kind { kPositiveLength, kNonNegativeLength, kLength, kPositiveAngle, kNonNegativeAngle, kCount, kPoint,
              kDirection };
  const char* name;
  Kind kind;
  double P::*number = nullptr;
  int P::*count = nullptr;
  Eigen::Vector3d P::*vector = nullptr;
  int min_count = 1;
};

// Reads a generator's parameters over its defaults; `extra` declares keys the caller reads itself.
template <class P>
P read_params(Reader& r, const std::vector<ParamSpec<P>>& specs, const std::vector<KeyDecl>& extra = {}) {
  std::vector<KeyDecl> decls{{"generator"}};
  decls.insert(decls.end(), extra.begin(), extra.end());
  for (const ParamSpec<P>& s : specs) {
    switch (s.kind) {
      case ParamSpec<P>::kPositiveLength:
      case ParamSpec<P>::kNonNegativeLength:
      case ParamSpec<P>::kLength:
      case ParamSpec<P>::kPoint: decls.push_back({s.name, &kLength}); break;
      case ParamSpec<P>::kPositiveAngle:
      case ParamSpec<P>::kNonNegativeAngle: decls.push_back({s.name, &kAngle}); break;
      case ParamSpec<P>::kCount:
      case ParamSpec<P>::kDirection: decls.push_back({s.name}); break;
    }
  }
  r.declare(decls);
  P p;  // the generator's defaults
  for (const ParamSpec<P>& s : specs) {
    switch (s.kind) {
      case ParamSpec<P>::kPositiveLength:
        if (auto q = r.quantity(s.name, kLength)) p.*s.number = r.positive(*q);
        break;
      case ParamSpec<P>::kNonNegativeLength:
        if (auto q = r.quantity(s.name, kLength)) p.*s.number = r.non_negative(*q);
        break;
      case ParamSpec<P>::kLength:
        if (auto q = r.quantity(s.name, kLength)) p.*s.number = r.finite(*q);
        break;
      case ParamSpec<P>::kPositiveAngle:
        if (auto q = r.quantity(s.name, kAngle)) p.*s.number = r.positive(*q);
        break;
      case ParamSpec<P>::kNonNegativeAngle:
        if (auto q = r.quantity(s.name, kAngle)) p.*s.number = r.non_negative(*q);
        break;
      case ParamSpec<P>::kCount:
        if (auto n = r.integer(s.name, s.min_count)) p.*s.count = *n;
        break;
      case ParamSpec<P>::kPoint:
        if (auto v = r.vector(s.name, kLength)) p.*s.vector = v->si;
        break;
      case ParamSpec<P>::kDirection:
        if (auto v = r.vector(s.name, kDimensionless)) p.*s.vector = r.unit_vector(*v);
        break;
    }
  }
  return p;
}

template <class P>
MeshGenerator read_generator(Reader& r, const std::vector<ParamSpec<P>>& specs) {
  return MeshGenerator{read_params(r, specs)};
}

// The keys every cutter blade shares (geometry::BladeProfileParams), for a parameter struct derived from it.
template <class P>
std::vector<ParamSpec<P>> blade_profile_specs() {
  using S = ParamSpec<P>;
  return {{"width", S::kPositiveLength, &P::width},
          {"height", S::kPositiveLength, &P::height},
          {"thickness", S::kPositiveLength, &P::thickness},
          {"wedge_angle", S::kPositiveAngle, &P::wedge_angle},
          {"edge_radius", S::kNonNegativeLength, &P::edge_radius},
          {"edge_segments", S::kCount, nullptr, &P::edge_segments},
          {"width_segments", S::kCount, nullptr, &P::width_segments}};
}

// blade_profile_specs plus `more`.
template <class P>
std::vector<ParamSpec<P>> blade_specs(std::initializer_list<ParamSpec<P>> more) {
  std::vector<ParamSpec<P>> specs = blade_profile_specs<P>();
  specs.insert(specs.end(), more.begin(), more.end());
  return specs;
}

MeshGenerator parse_generator(Reader& r, const std::string& name) {
  using namespace geometry;
  using Blade = ParamSpec<ShearBladeParams>;
  using Indenter = ParamSpec<BendingIndenterParams>;
  using Supports = ParamSpec<BendingSupportsParams>;
  using Plate = ParamSpec<SupportPlateParams>;
  using Slotted = ParamSpec<SlottedSupportParams>;
  using Cyl = ParamSpec<CylinderParams>;
  using Box = ParamSpec<BoxParams>;
  if (name == "shear_blade") {
    return read_generator<ShearBladeParams>(
        r, {{"width", Blade::kPositiveLength, &ShearBladeParams::width},
            {"height", Blade::kPositiveLength, &ShearBladeParams::height},
            {"thickness", Blade::kPositiveLength, &ShearBladeParams::thickness},
            {"wedge_angle", Blade::kPositiveAngle, &ShearBladeParams::wedge_angle},
            {"edge_radius", Blade::kNonNegativeLength, &ShearBladeParams::edge_radius},
            {"edge_segments", Blade::kCount, nullptr, &ShearBladeParams::edge_segments},
            {"width_segments", Blade::kCount, nullptr, &ShearBladeParams::width_segments}});
  }
  if (name == "bending_indenter") {
    return read_generator<BendingIndenterParams>(
        r, {{"nose_radius", Indenter::kPositiveLength, &BendingIndenterParams::nose_radius},
            {"thickness", Indenter::kPositiveLength, &BendingIndenterParams::thickness},
            {"width", Indenter::kPositiveLength, &BendingIndenterParams::width},
            {"height", Indenter::kPositiveLength, &BendingIndenterParams::height},
            {"nose_segments", Indenter::kCount, nullptr, &BendingIndenterParams::nose_segments, nullptr, 2},
            {"width_segments", Indenter::kCount, nullptr, &BendingIndenterParams::width_segments}});
  }
  if (name == "bending_supports") {
    return read_generator<BendingSupportsParams>(
        r, {{"span", Supports::kPositiveLength, &BendingSupportsParams::span},
            {"radius", Supports::kPositiveLength, &BendingSupportsParams::radius},
            {"length", Supports::kPositiveLength, &BendingSupportsParams::length},
            {"segments", Supports::kCount, nullptr, &BendingSupportsParams::segments, nullptr, 3},
            {"length_segments", Supports::kCount, nullptr, &BendingSupportsParams::length_segments}});
  }
  if (name == "support_plate") {
    return read_generator<SupportPlateParams>(
        r, {{"length", Plate::kPositiveLength, &SupportPlateParams::length},
            {"width", Plate::kPositiveLength, &SupportPlateParams::width},
            {"thickness", Plate::kPositiveLength, &SupportPlateParams::thickness}});
  }
  if (name == "slotted_support") {
    return read_generator<SlottedSupportParams>(
        r, {{"length", Slotted::kPositiveLength, &SlottedSupportParams::length},
            {"width", Slotted::kPositiveLength, &SlottedSupportParams::width},
            {"thickness", Slotted::kPositiveLength, &SlottedSupportParams::thickness},
            {"slot_width", Slotted::kPositiveLength, &SlottedSupportParams::slot_width}});
  }
  if (name == "cylinder") {
    return read_generator<CylinderParams>(
        r, {{"radius", Cyl::kPositiveLength, &CylinderParams::radius},
            {"length", Cyl::kPositiveLength, &CylinderParams::length},
            {"center", Cyl::kPoint, nullptr, nullptr, &CylinderParams::center},
            {"axis", Cyl::kDirection, nullptr, nullptr, &CylinderParams::axis},
            {"segments", Cyl::kCount, nullptr, &CylinderParams::segments, nullptr, 3},
            {"length_segments", Cyl::kCount, nullptr, &CylinderParams::length_segments}});
  }
  if (name == "box") {
    return read_generator<BoxParams>(r, {{"min", Box::kPoint, nullptr, nullptr, &BoxParams::min_corner},
                                         {"max", Box::kPoint, nullptr, nullptr, &BoxParams::max_corner}});
  }
  if (name == "straight_blade") return read_generator(r, blade_profile_specs<BladeProfileParams>());
  if (name == "inclined_blade") {
    using S = ParamSpec<InclinedBladeParams>;
    return read_generator(r, blade_specs<InclinedBladeParams>(
                                 {{"sliding_angle", S::kNonNegativeAngle, &InclinedBladeParams::sliding_angle}}));
  }
  if (name == "vnotch_blade") {
    using S = ParamSpec<VNotchBladeParams>;
    return read_generator(
        r, blade_specs<VNotchBladeParams>({{"notch_angle", S::kPositiveAngle, &VNotchBladeParams::notch_angle}}));
  }
  if (name == "serrated_blade") {
    using S = ParamSpec<SerratedBladeParams>;
    return read_generator(
        r, blade_specs<SerratedBladeParams>(
               {{"serration_pitch", S::kPositiveLength, &SerratedBladeParams::serration_pitch},
                {"serration_depth", S::kPositiveLength, &SerratedBladeParams::serration_depth}}));
  }
  if (name == "scissor_blade") {
    using S = ParamSpec<ScissorBladeParams>;
    ScissorBladeParams p = read_params(
        r,
        blade_specs<ScissorBladeParams>({{"gap", S::kNonNegativeLength, &ScissorBladeParams::gap},
                                         {"opening_angle", S::kNonNegativeAngle, &ScissorBladeParams::opening_angle},
                                         {"pivot_offset", S::kNonNegativeLength, &ScissorBladeParams::pivot_offset}}),
        {{"which"}});
    const std::optional<std::string> which = r.string("which", {"lower", "upper"});
    if (!which) {
      r.fail("which", "missing required key (valid: lower, upper: the blade at x < 0 with its edge up, or at x > 0 "
                      "with its edge down)");
    }
    p.side = *which == "upper" ? ScissorSide::kUpper : ScissorSide::kLower;
    return MeshGenerator{p};
  }
  using Anvil = ParamSpec<AnvilParams>;
  return read_generator<AnvilParams>(r, {{"length", Anvil::kPositiveLength, &AnvilParams::length},
                                         {"width", Anvil::kPositiveLength, &AnvilParams::width},
                                         {"thickness", Anvil::kPositiveLength, &AnvilParams::thickness},
                                         {"top_z", Anvil::kLength, &AnvilParams::top_z}});
}

const std::vector<std::string>& generator_names() {
  static const std::vector<std::string> kNames{"shear_blade",    "bending_indenter", "bending_supports",
                                               "support_plate",  "slotted_support",  "cylinder",
                                               "box",            "straight_blade",   "inclined_blade",
                                               "vnotch_blade",   "serrated_blade",   "scissor_blade",
                                               "anvil"};
  return kNames;
}

geometry::Axis parse_axis(const Reader& r, const std::string& text, const std::string& key) {
  static const std::vector<std::pair<std::string, geometry::Axis>> kAxes{
      {"+x", geometry::Axis::kPosX}, {"x", geometry::Axis::kPosX}, {"-x", geometry::Axis::kNegX},
      {"+y", geometry::Axis::kPosY}, {"y", geometry::Axis::kPosY}, {"-y", geometry::Axis::kNegY},
      {"+z", geometry::Axis::kPosZ}, {"z", geometry::Axis::kPosZ}, {"-z", geometry::Axis::kNegZ}};
  for (const auto& [name, axis] : kAxes) {
    if (name == text) return axis;
  }
  r.fail(key, "'" + text + "' is not an axis (valid: +x, -x, +y, -y, +z, -z)");
}

MeshSource parse_mesh(Reader r) {
  if (r.has("generator")) {
    const std::string name = *r.string("generator", generator_names());
    MeshGenerator g = parse_generator(r, name);
    try {
      (void)generate_mesh(g);  // the generator's own range checks (e.g. edge radius against thickness)
    } catch (const geometry::MeshError& e) {
      r.fail("", e.what());
    }
    return g;
  }
  if (!r.has("file")) {
    r.fail("", "needs 'file' (a mesh file: STL, OBJ, PLY, glTF) or 'generator' (one of " +
                   join(generator_names()) + ")");
  }
  r.declare({{"file"}, {"units"}, {"scale"}, {"axes"}});
  MeshFile f;
  const std::string file = *r.string("file");
  static const std::vector<std::pair<std::string, double>> kUnits{
      {"m", 1.0}, {"cm", 1e-2}, {"mm", 1e-3}, {"um", 1e-6}, {"in", 0.0254}};
  double unit = 1.0;
  if (auto u = r.string("units", {"m", "cm", "mm", "um", "in"})) {
    for (const auto& [name, factor] : kUnits) {
      if (name == *u) unit = factor;
    }
  }
  double scale = 1.0;
  if (auto s = r.quantity("scale", kDimensionless)) scale = r.positive(*s);
  f.load.unit_scale = unit * scale;
  if (const toml::node* n = r.find("axes")) {
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) r.fail("axes", "expected an array of 3 axis names such as [\"+x\", \"-z\", \"+y\"]");
    geometry::Axis axes[3];
    int used[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i) {
      const toml::node* e = a->get(static_cast<std::size_t>(i));
      if (!e->is_string()) r.fail("axes", "element " + std::to_string(i) + " must be a string such as \"+x\"");
      axes[i] = parse_axis(r, *e->value<std::string>(), "axes");
      ++used[static_cast<int>(axes[i]) / 2];
    }
    if (used[0] != 1 || used[1] != 1 || used[2] != 1) {
      r.fail("axes", "must name each file axis (x, y, z) once, e.g. [\"+x\", \"-z\", \"+y\"] for a y-up file");
    }
    f.load.axes = geometry::AxisRemap{axes[0], axes[1], axes[2]};
  }
  fs::path path(file);
  if (path.is_relative()) path = r.context().base_dir / path;
  path = path.lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    r.fail("file", "mesh file '" + file + "' not found (looked for '" + path.string() +
                       "'; relative paths are taken from the TOML file's folder)");
  }
  f.path = path;
  return f;
}

// ---- material ----

ToolMaterial parse_material(const Reader& parent) {
  const toml::node* n = parent.find("material");
  if (!n) return tool_material_preset("steel");
  if (n->is_string()) {
    const std::string name = *parent.string("material", tool_material_preset_names());
    return tool_material_preset(name);
  }
  if (!n->is_table()) {
    parent.fail("material", "expected a preset name (one of " + join(tool_material_preset_names()) +
                                ") or a [material] table, got " + type_name(*n));
  }
  Reader r = *parent.table("material");
  r.declare({{"preset"}, {"name"}, {"density", &kDensity}, {"youngs_modulus", &kModulus}, {"poisson_ratio"},
             {"stalk_contact"}});
  ToolMaterial m;
  const std::optional<std::string> preset = r.string("preset", tool_material_preset_names());
  if (preset) m = tool_material_preset(*preset);
  const std::optional<Number> density = r.quantity("density", kDensity);
  const std::optional<Number> modulus = r.quantity("youngs_modulus", kModulus);
  const std::optional<Number> poisson = r.quantity("poisson_ratio", kDimensionless);
  if (!preset && !(density && modulus && poisson)) {
    r.fail("", "without 'preset' (one of " + join(tool_material_preset_names()) +
                   ") give all of density, youngs_modulus and poisson_ratio");
  }
  if (auto name = r.string("name")) {
    m.material.name = *name;
  } else if (!preset) {
    m.material.name = "custom";
  }
  if (density) m.material.density = r.positive(*density);
  if (modulus) m.material.youngs_modulus = r.positive(*modulus);
  if (poisson) {
    const double nu = poisson->si;
    if (!(nu > -1.0 && nu < 0.5)) r.fail(poisson->key, format_number(nu) + " is out of range (valid: -1 < nu < 0.5)");
    m.material.poisson_ratio = nu;
  }
  if (std::optional<Reader> c = r.table("stalk_contact")) {
    c->declare({{"restitution"}, {"static_friction"}, {"rolling_friction"}, {"rolling_model"}});
    dem::InteractionProperties p = m.stalk_contact.value_or(dem::InteractionProperties{});
    if (auto e = c->quantity("restitution", kDimensionless)) {
      if (!(e->si > 0.0 && e->si <= 1.0)) c->fail(e->key, format_number(e->si) + " is out of range (valid: 0 < e <= 1)");
      p.restitution = e->si;
    }
    if (auto f = c->quantity("static_friction", kDimensionless)) {
      if (!(f->si >= 0.0) || std::isinf(f->si)) c->fail(f->key, format_number(f->si) + " is out of range (valid: >= 0)");
      p.static_friction = f->si;
    }
    if (auto f = c->quantity("rolling_friction", kDimensionless)) {
      if (!(f->si >= 0.0) || std::isinf(f->si)) c->fail(f->key, format_number(f->si) + " is out of range (valid: >= 0)");
      p.rolling_friction = f->si;
    }
    if (auto model = c->string("rolling_model", {"edem_standard", "type_a"})) {
      p.rolling_model = *model == "type_a" ? dem::RollingModel::kTypeA : dem::RollingModel::kEdemStandard;
    }
    m.stalk_contact = p;
  }
  return m;
}

// ---- motion ----

struct ParsedMotion {
  Motion motion;
  double duration = kInfinity;  // [s] explicit segment duration, infinity when not given
  std::optional<Eigen::Vector3d> travel_direction;
};

MotionFrame parse_motion_frame(const Reader& r) {
  const std::optional<std::string> f = r.string("frame", {"world", "tool"});
  return f && *f == "tool" ? MotionFrame::kTool : MotionFrame::kWorld;
}

// Speed profile keys with the given base names (speed/acceleration/... or angular_...), limit key `limit`.
SpeedProfile parse_profile(const Reader& r, const std::string& prefix, const Family& speed, const Family& accel,
                           const std::string& limit, const Family& limit_family) {
  SpeedProfile p;
  p.speed = r.positive(r.required_quantity(prefix + "speed", speed));
  if (auto a = r.quantity(prefix + "acceleration", accel)) p.acceleration = r.positive(*a, true);
  p.deceleration = p.acceleration;
  if (auto b = r.quantity(prefix + "deceleration", accel)) p.deceleration = r.positive(*b, true);
  if (auto d = r.quantity(limit, limit_family)) p.distance = r.positive(*d, true);
  if (auto t = r.quantity("delay", kTime)) p.delay = r.non_negative(*t);
  return p;
}

ParsedMotion parse_motion(Reader r, bool top_level) {
  static const std::vector<std::string> kTypes{"fixed", "linear", "rotation", "keyframes", "sequence"};
  if (!r.has("type")) r.fail("type", "missing required key 'type' (valid: " + join(kTypes) + ")");
  const std::string type = *r.string("type", kTypes);
  std::vector<KeyDecl> keys{{"type"}, {"duration", &kTime}};
  if (top_level) keys.push_back({"travel_direction"});
  if (type == "linear") {
    keys.insert(keys.end(), {{"direction"}, {"frame"}, {"speed", &kSpeed}, {"acceleration", &kAcceleration},
                             {"deceleration", &kAcceleration}, {"distance", &kLength}, {"delay", &kTime}});
  } else if (type == "rotation") {
    keys.insert(keys.end(), {{"pivot", &kLength}, {"axis"}, {"frame"}, {"angular_speed", &kAngularSpeed},
                             {"angular_acceleration", &kAngularAcceleration},
                             {"angular_deceleration", &kAngularAcceleration}, {"angle", &kAngle},
                             {"delay", &kTime}});
  } else if (type == "keyframes") {
    keys.insert(keys.end(), {{"axis"}, {"frame"}, {"keys"}});
  } else if (type == "sequence") {
    keys.push_back({"segments"});
  }
  r.declare(keys);

  ParsedMotion out;
  if (auto d = r.quantity("duration", kTime)) out.duration = r.positive(*d);
  if (top_level) {
    if (auto v = r.vector("travel_direction", kDimensionless)) out.travel_direction = r.unit_vector(*v);
  }
  const std::string where = r.where();
  if (type == "linear") {
    LinearMotion m;
    if (auto v = r.vector("direction", kDimensionless)) m.direction = r.unit_vector(*v);
    m.frame = parse_motion_frame(r);
    m.profile = parse_profile(r, "", kSpeed, kAcceleration, "distance", kLength);
    out.motion = Motion::linear(m, where);
  } else if (type == "rotation") {
    RotationMotion m;
    const std::optional<Vector> pivot = r.vector("pivot", kLength);
    if (!pivot) r.fail("pivot", "missing required key (give 'pivot' [m] or 'pivot_mm' [mm], a point on the axis)");
    m.pivot = pivot->si;
    const std::optional<Vector> axis = r.vector("axis", kDimensionless);
    if (!axis) r.fail("axis", "missing required key (the rotation axis, a non-zero 3-vector, right-handed)");
    m.axis = r.unit_vector(*axis);
    m.frame = parse_motion_frame(r);
    m.profile = parse_profile(r, "angular_", kAngularSpeed, kAngularAcceleration, "angle", kAngle);
    out.motion = Motion::rotation(m, where);
  } else if (type == "keyframes") {
    KeyframeMotion m;
    if (auto v = r.vector("axis", kDimensionless)) m.axis = r.unit_vector(*v);
    m.frame = parse_motion_frame(r);
    const std::vector<Reader> key_tables = r.tables("keys");
    if (key_tables.empty()) {
      r.fail("keys", "missing or empty (valid: one [[" + r.key_path("keys") + "]] table or more)");
    }
    for (std::size_t j = 0; j < key_tables.size(); ++j) {
      Reader k = key_tables[j];
      k.declare({{"time", &kTime}, {"offset", &kLength}, {"angle", &kAngle}});
      Keyframe key;
      key.time = k.non_negative(k.required_quantity("time", kTime));
      if (auto v = k.vector("offset", kLength)) key.offset = v->si;
      if (auto a = k.quantity("angle", kAngle)) key.angle = k.finite(*a);
      if (j > 0 && !(key.time > m.keys.back().time)) {
        const std::optional<Number> t = k.quantity("time", kTime);
        k.fail(t->key, format_number(t->raw) + " is not after " + key_tables[j - 1].key_path(t->key) + " = " +
                           format_number(m.keys.back().time / t->unit->factor) +
                           " (valid: strictly increasing times)");
      }
      if (key.time == 0.0 && !(key.offset.isZero(0.0) && key.angle == 0.0)) {
        k.fail("", "a key at time 0 is the start pose: its offset must be [0, 0, 0] and its angle 0 (the "
                   "motion starts where the tool is; move the tool with [world_from_tool] instead)");
      }
      m.keys.push_back(key);
    }
    out.motion = Motion::keyframes(m, where);
  } else if (type == "sequence") {
    const std::vector<Reader> segments = r.tables("segments");
    if (segments.empty()) {
      r.fail("segments", "missing or empty (valid: one [[" + r.key_path("segments") + "]] table or more)");
    }
    std::vector<SequenceSegment> parts;
    for (std::size_t k = 0; k < segments.size(); ++k) {
      ParsedMotion p = parse_motion(segments[k], false);
      SequenceSegment s{p.motion, p.duration};
      const double d = std::isinf(s.duration) ? s.motion.natural_duration() : s.duration;
      if (k + 1 < segments.size() && !std::isfinite(d)) {
        segments[k].fail("", "this " + s.motion.kind_name() +
                                 " segment never ends, so the next one would never start (valid: give it a "
                                 "'duration', or a 'distance' / 'angle' limit)");
      }
      parts.push_back(s);
    }
    out.motion = Motion::sequence(std::move(parts), where);
  }
  return out;
}

}  // namespace

ToolSpec parse_tool_table(const toml::table& table, const std::string& source_name, const fs::path& base_dir,
                          const std::string& key_prefix) {
  const Context ctx{source_name, base_dir};
  Reader top(table, ctx, key_prefix);
  top.declare({{"name"}, {"reference_point", &kLength}, {"mesh"}, {"material"}, {"tool_from_mesh"},
               {"world_from_tool"}, {"motion"}});
  ToolSpec spec;
  spec.source = source_name;
  if (auto name = top.string("name")) {
    spec.name = *name;
  } else {
    const std::string stem = fs::path(source_name).stem().string();
    spec.name = stem.empty() ? "tool" : stem;
  }
  if (auto p = top.vector("reference_point", kLength)) spec.reference_point = p->si;
  const std::optional<Reader> mesh = top.table("mesh");
  if (!mesh) top.fail("mesh", "missing required table [mesh] (a 'file' or a 'generator')");
  spec.mesh = parse_mesh(*mesh);
  spec.material = parse_material(top);
  if (auto f = top.table("tool_from_mesh")) spec.tool_from_mesh = parse_frame(*f);
  geometry::RigidTransform world_from_tool;
  if (auto f = top.table("world_from_tool")) world_from_tool = parse_frame(*f);
  Motion motion;
  std::optional<Eigen::Vector3d> travel_direction;
  if (auto m = top.table("motion")) {
    ParsedMotion p = parse_motion(*m, true);
    motion = std::isinf(p.duration) ? p.motion : Motion::sequence({{p.motion, p.duration}}, m->where());
    travel_direction = p.travel_direction;
  }
  spec.kinematics = Kinematics(motion, world_from_tool);
  if (travel_direction) spec.kinematics.set_travel_direction(*travel_direction);
  return spec;
}

ToolSpec parse_tool_toml(std::string_view toml_text, const std::string& source_name, const fs::path& base_dir) {
  toml::table table;
  try {
    table = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": TOML syntax error: " << e.description();
    throw ToolError(s.str());
  }
  return parse_tool_table(table, source_name, base_dir);
}

ToolSpec load_tool_toml(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ToolError(path.string() + ": tool file not found or not readable");
  std::ostringstream text;
  text << in.rdbuf();
  fs::path base = path.parent_path();
  if (base.empty()) base = ".";
  return parse_tool_toml(text.str(), path.string(), base);
}

}  // namespace stalklab::effectors
