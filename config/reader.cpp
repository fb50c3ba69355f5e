#include "config/reader.h"

#include <algorithm>
#include <cmath>
#include <locale>
#include <sstream>

namespace stalklab::config {
namespace {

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

std::string line_text(const toml::source_region& where) {
  return where.begin.line > 0 ? " (line " + std::to_string(where.begin.line) + ")" : "";
}

bool contains(const std::vector<std::string>& items, const std::string& s) {
  return std::find(items.begin(), items.end(), s) != items.end();
}

}  // namespace

struct Reader::State {
  const toml::table* table = nullptr;
  std::string source;                   // file name for messages
  std::string path;                     // key path of the table, "" at the top level
  std::shared_ptr<const State> parent;  // the enclosing table's reader, if any (for the misplaced-key hint)
  std::vector<std::string> looked_up;   // keys asked for, in order, each once
  std::vector<std::pair<std::string, const UnitFamily*>> quantities;  // bases asked for with unit spellings
};

toml::table parse_toml(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": TOML syntax error: " << e.description();
    throw ConfigError(s.str());
  }
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string type_name(const toml::node& n) {
  std::ostringstream s;
  s << n.type();
  return s.str();
}

std::string format_number(double v) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << v;
  return s.str();
}

Reader::Reader(const toml::table& table, std::string source, std::string path) : state_(std::make_shared<State>()) {
  state_->table = &table;
  state_->source = std::move(source);
  state_->path = std::move(path);
}

Reader::Reader(const toml::table& table, const Reader& parent, std::string path)
    : Reader(table, parent.source(), std::move(path)) {
  state_->parent = parent.state_;
}

const std::string& Reader::source() const { return state_->source; }
const std::string& Reader::path() const { return state_->path; }
std::string Reader::key_path(const std::string& key) const { return path().empty() ? key : path() + "." + key; }
std::string Reader::where() const { return source() + (path().empty() ? "" : ":" + path()); }

void Reader::fail(const std::string& key, const std::string& message) const {
  const std::string at_key = key.empty() ? path() : key_path(key);
  std::string text = source() + (at_key.empty() ? "" : ":" + at_key) + ": " + message;
  if (!key.empty()) {
    if (const toml::node* at = state_->table->get(key)) text += line_text(at->source());
  } else if (!path().empty()) {
    text += line_text(state_->table->source());
  }
  throw ConfigError(text);
}

bool Reader::has(const std::string& key) const { return state_->table->contains(key); }

void Reader::mark(const std::string& key) const {
  if (!contains(state_->looked_up, key)) state_->looked_up.push_back(key);
}

void Reader::mark_quantity(const std::string& base, const UnitFamily& family) const {
  for (const Unit& u : family) mark(base + u.suffix);
  auto& q = state_->quantities;
  if (std::none_of(q.begin(), q.end(), [&](const auto& e) { return e.first == base; })) q.emplace_back(base, &family);
}

const toml::node* Reader::node(const std::string& key) const {
  mark(key);
  return state_->table->get(key);
}

std::optional<Quantity> Reader::number(const std::string& key, double scale, const std::string& valid) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (!n->is_number()) {
    fail(key, "expected a number" + (valid.empty() ? std::string() : " (" + valid + ")") + ", got " + type_name(*n));
  }
  const double raw = *n->value<double>();
  return Quantity{raw * scale, raw, key, "", scale};
}

std::optional<Reader::Spelling> Reader::spelling(const std::string& base, const UnitFamily& family) const {
  mark_quantity(base, family);
  std::optional<Spelling> out;
  for (const Unit& u : family) {
    const std::string key = base + u.suffix;
    if (!has(key)) continue;
    if (out) fail(key, "give one of '" + out->key + "' and '" + key + "', not both");
    out = Spelling{key, &u};
  }
  return out;
}

std::optional<Quantity> Reader::quantity(const std::string& base, const UnitFamily& family) const {
  const std::optional<Spelling> at = spelling(base, family);
  if (!at) return std::nullopt;
  const toml::node& n = *state_->table->get(at->key);
  if (!n.is_number()) fail(at->key, "expected a number [" + std::string(at->unit->label) + "], got " + type_name(n));
  const double raw = *n.value<double>();
  return Quantity{raw * at->unit->factor, raw, at->key, at->unit->label, at->unit->factor};
}

namespace {

// Three finite numbers times `factor`; `what` names the expected shape in messages, `fail` throws.
template <class Fail>
Eigen::Vector3d three_numbers(const toml::node& n, double factor, const std::string& what, Fail&& fail) {
  const toml::array* a = n.as_array();
  if (!a || a->size() != 3) {
    fail("expected " + what + ", got " + (a ? "an array of " + std::to_string(a->size()) : type_name(n)));
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    const toml::node* e = a->get(static_cast<std::size_t>(i));
    if (!e->is_number()) fail("element " + std::to_string(i) + " is a " + type_name(*e) + ", expected a number");
    v[i] = *e->value<double>() * factor;
  }
  if (!v.allFinite()) fail("every element must be finite");
  return v;
}

}  // namespace

std::optional<Vector3> Reader::vector_quantity(const std::string& base, const UnitFamily& family) const {
  const std::optional<Spelling> at = spelling(base, family);
  if (!at) return std::nullopt;
  const auto fail_here = [&](const std::string& m) { fail(at->key, m); };
  const std::string what = "an array of 3 numbers [" + std::string(at->unit->label) + "]";
  return Vector3{three_numbers(*state_->table->get(at->key), at->unit->factor, what, fail_here), at->key};
}

std::optional<Vector3> Reader::vector3(const std::string& key, double scale) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const auto fail_here = [&](const std::string& m) { fail(key, m); };
  return Vector3{three_numbers(*n, scale, "an array of three numbers", fail_here), key};
}

std::optional<std::string> Reader::string(const std::string& key, const std::vector<std::string>& allowed) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) {
    fail(key, "expected a string" + (allowed.empty() ? std::string() : " (one of " + join(allowed) + ")") +
                  ", got " + type_name(*n));
  }
  std::string s = *n->value<std::string>();
  if (!allowed.empty() && !contains(allowed, s)) fail(key, "'" + s + "' is not valid (valid: " + join(allowed) + ")");
  return s;
}

std::optional<bool> Reader::boolean(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(key, "expected true or false, got " + type_name(*n));
  return *n->value<bool>();
}

std::optional<std::int64_t> Reader::integer(const std::string& key, std::int64_t min_value,
                                            std::int64_t max_value) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const std::string expected = "expected an integer " + (max_value == kNoMax
                                                             ? ">= " + std::to_string(min_value)
                                                             : "from " + std::to_string(min_value) + " to " +
                                                                   std::to_string(max_value));
  if (!n->is_integer()) fail(key, expected + ", got " + type_name(*n));
  const std::int64_t v = n->as_integer()->get();
  if (v < min_value || v > max_value) fail(key, expected + ", got " + std::to_string(v));
  return v;
}

std::optional<Reader> Reader::table(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (!n->is_table()) fail(key, "expected a table [" + key_path(key) + "], got " + type_name(*n));
  return Reader(*n->as_table(), *this, key_path(key));
}

std::vector<Reader> Reader::tables(const std::string& key) const {
  std::vector<Reader> out;
  const toml::node* n = node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "expected an array of tables ([[" + key_path(key) + "]]), got " + type_name(*n));
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::table* t = a->get(i)->as_table();
    if (!t) fail(key, "element " + std::to_string(i) + " is a " + type_name(*a->get(i)) + ", expected a table");
    out.push_back(Reader(*t, *this, key_path(key) + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::vector<std::pair<std::string, const toml::node*>> Reader::entries() const {
  std::vector<std::pair<std::string, const toml::node*>> v;
  for (auto&& [k, n] : *state_->table) {
    v.emplace_back(std::string(k.str()), &n);
    mark(v.back().first);
  }
  // toml++ iterates in key order; a file's order is what its author meant (e.g. the order of sweep parameters)
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    const auto& x = a.second->source().begin;
    const auto& y = b.second->source().begin;
    return x.line != y.line ? x.line < y.line : x.column < y.column;
  });
  return v;
}

Quantity Reader::require(const std::optional<Quantity>& q, const std::string& base, const UnitFamily& family) const {
  if (!q) fail(base, "missing required key (give " + spellings(base, family) + ")");
  return *q;
}

std::string Reader::spellings(const std::string& base, const UnitFamily& family) {
  std::string out;
  for (std::size_t i = 0; i < family.size(); ++i) {
    out += (i == 0 ? "" : " or ") + ("'" + base + family[i].suffix + "' [" + family[i].label + "]");
  }
  return out;
}

void Reader::out_of_range(const Quantity& q, const std::string& valid) const {
  fail(q.key, format_number(q.raw) + " is out of range (valid: " + valid + ")");
}

double Reader::positive(const Quantity& q, bool allow_infinite) const {
  if (!(q.si > 0.0) || (!allow_infinite && std::isinf(q.si))) {
    out_of_range(q, "> 0 " + q.unit + (allow_infinite ? ", or inf" : ", finite"));
  }
  return q.si;
}

double Reader::non_negative(const Quantity& q) const {
  if (!(q.si >= 0.0) || std::isinf(q.si)) out_of_range(q, ">= 0 " + q.unit + ", finite");
  return q.si;
}

double Reader::finite(const Quantity& q) const {
  if (!std::isfinite(q.si)) fail(q.key, format_number(q.raw) + " is not valid (valid: a finite number)");
  return q.si;
}

double Reader::above(const Quantity& q, double min_si, const std::string& valid) const {
  if (!std::isfinite(q.si) || !(q.si > min_si)) out_of_range(q, valid);
  return q.si;
}

double Reader::within(const Quantity& q, double lo_si, double hi_si, const std::string& valid) const {
  if (std::isnan(q.si) || q.si < lo_si || q.si > hi_si) out_of_range(q, valid);
  return q.si;
}

Eigen::Vector3d Reader::unit_vector(const Vector3& v) const {
  const double len = v.si.norm();
  if (!(len > 0.0)) fail(v.key, "[0, 0, 0] has no direction (valid: a non-zero 3-vector; it is normalised)");
  return v.si / len;
}

const std::vector<std::string>& Reader::looked_up() const { return state_->looked_up; }

void Reader::finish() const {
  const std::vector<std::string>& valid = state_->looked_up;
  for (auto&& [k, n] : *state_->table) {
    const std::string name(k.str());
    if (contains(valid, name)) continue;
    std::string hint;
    int best = 1 << 30;
    for (const std::string& v : valid) {
      const int d = edit_distance(name, v);
      if (d < best) {
        best = d;
        hint = v;
      }
    }
    const bool close = best <= std::max<int>(2, static_cast<int>(name.size()) / 3);
    // A key that starts like a quantity's base: its unit spellings (the longest such base).
    std::string units;
    std::size_t longest = 0;
    for (const auto& [base, family] : state_->quantities) {
      if (family->size() > 1 && name.size() > base.size() && name.compare(0, base.size() + 1, base + "_") == 0 && base.size() > longest) {
        longest = base.size();
        units = "'" + base + "' is written " + spellings(base, *family) + "; ";
      }
    }
    std::string text = source() + ":" + key_path(name) + ": unknown key '" + name + "' (" +
                       (close ? "did you mean '" + hint + "'? " : "") + units +
                       "valid: " + (valid.empty() ? std::string("none") : join(valid)) + ")";
    // A key of an enclosing table written after a [header] lands in that header's table.
    for (const State* up = state_->parent.get(); up; up = up->parent.get()) {
      if (!contains(up->looked_up, name)) continue;
      if (up->path.empty()) {
        text += "; '" + name + "' is a top-level key: in TOML a key after a [table] header belongs to that table, "
                "so write top-level keys before the first header";
      } else {
        text += "; '" + name + "' is a key of [" + up->path + "]: in TOML a key after a [table] header belongs to "
                "that table, so write it before the headers of [" + up->path + "]'s sub-tables";
      }
      break;
    }
    text += line_text(k.source());
    throw ConfigError(text);
  }
}

}  // namespace stalklab::config
