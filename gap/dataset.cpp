// Bench data for the gap diagnosis: the manifest and the three curve formats (see dataset.h for the formats).
#include "gap/dataset.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "common/atomic_file.h"
#include "common/units.h"

namespace stalklab::gap {
namespace fs = std::filesystem;
namespace {

// ---- text ----

char lower_char(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

// ASCII lower case (unit and column names; bytes of UTF-8 sequences such as "µ" pass unchanged).
std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = lower_char(c);
  return out;
}

bool iequals(std::string_view a, std::string_view b) { return lower(a) == lower(b); }
bool icontains(std::string_view haystack, std::string_view needle) {
  return lower(haystack).find(lower(needle)) != std::string::npos;
}

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

struct Line {
  std::string_view text;  // without the line break and a trailing '\r'
  int number = 0;         // 1-based
};

// The lines of a text. A UTF-8 byte-order mark (spreadsheet exports write one) is dropped.
std::vector<Line> lines_of(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  std::vector<Line> lines;
  int number = 0;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back({line, ++number});
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return lines;
}

// Blank lines and lines whose first non-blank character is '#' carry no data.
bool is_comment_or_blank(std::string_view line) {
  const std::string_view t = trim(line);
  return t.empty() || t.front() == '#';
}

// Splits a delimited row (RFC 4180 quoting): a double-quoted cell may hold the delimiter, and "" inside it stands
// for one quote; unquoted cells are trimmed. `where` (FILE:LINE) starts the message of a malformed quote.
std::vector<std::string> split_row(std::string_view line, char delimiter, const std::string& where) {
  std::vector<std::string> cells;
  std::size_t i = 0;
  const std::size_t n = line.size();
  const auto blank = [&](char c) { return c != delimiter && (c == ' ' || c == '\t'); };
  while (true) {
    while (i < n && blank(line[i])) ++i;
    std::string cell;
    if (i < n && line[i] == '"') {
      ++i;
      bool closed = false;
      while (i < n) {
        if (line[i] != '"') {
          cell += line[i++];
        } else if (i + 1 < n && line[i + 1] == '"') {
          cell += '"';
          i += 2;
        } else {
          ++i;
          closed = true;
          break;
        }
      }
      if (!closed) throw DataError(where + ": a quoted cell is not closed (a quoted cell ends with \")");
      while (i < n && line[i] != delimiter) {
        if (!blank(line[i]))
          throw DataError(where + ": text after the closing quote of \"" + cell +
                          "\" (write \"\" for a quote inside a quoted cell)");
        ++i;
      }
    } else {
      const std::size_t end = std::min(line.find(delimiter, i), n);
      cell = std::string(trim(line.substr(i, end - i)));
      i = end;
    }
    cells.push_back(std::move(cell));
    if (i >= n) break;
    ++i;  // the delimiter
  }
  return cells;
}

std::string in_quotes(std::string_view s) { return "'" + std::string(s) + "'"; }

std::string join(const std::vector<std::string>& items, const char* separator = ", ") {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? separator : "") + items[i];
  return out;
}

// A finite decimal number filling the whole (trimmed) cell; a leading '+' is allowed.
std::optional<double> parse_number(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && s.front() == '-') return std::nullopt;
  }
  if (s.empty()) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// An empty cell is a missing value; so are the markers statistics packages write for one.
bool is_missing(std::string_view cell) {
  const std::string t = lower(trim(cell));
  return t.empty() || t == "na" || t == "n/a" || t == "nan";
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string read_text(const fs::path& file, const char* what) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError(file.string() + ": cannot read the " + what + " (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---- units ----

constexpr double kStandardGravity = 9.80665;     // [m/s^2] gram- and kilogram-force (3rd CGPM 1901)
constexpr double kPoundForce = 4.4482216152605;  // [N] one lbf (NIST SP 811, exact)
constexpr double kInch = 0.0254;                 // [m] one inch (exact)
constexpr double kMPa = 1e6;                     // [Pa]

struct Unit {
  std::string_view name;  // matched without regard to ASCII case
  double to_si;           // [m] or [N] per unit
};

constexpr Unit kLengthUnits[] = {{"mm", units::kMm},
                                  {"m", 1.0},
                                  {"cm", 1e-2},
                                  {"um", 1e-6},
                                  {"\xC2\xB5m", 1e-6},  // µm, micro sign
                                  {"\xCE\xBCm", 1e-6},  // μm, Greek mu
                                  {"in", kInch},
                                  {"inch", kInch}};
constexpr const char* kLengthUnitList = "mm, m, cm, um (µm), in";

constexpr Unit kForceUnits[] = {{"N", 1.0},
                                {"kN", 1e3},
                                {"mN", 1e-3},
                                {"gf", 1e-3 * kStandardGravity},
                                {"g", 1e-3 * kStandardGravity},
                                {"kgf", kStandardGravity},
                                {"kg", kStandardGravity},
                                {"lbf", kPoundForce}};
constexpr const char* kForceUnitList = "N, kN, mN, gf (g), kgf (kg), lbf";

// Time columns are read past, never converted; their units only let a units row be recognised.
constexpr std::string_view kTimeUnits[] = {"s", "sec", "ms", "min"};

template <std::size_t N>
std::optional<double> find_unit(const Unit (&table)[N], std::string_view name) {
  for (const Unit& u : table)
    if (iequals(u.name, name)) return u.to_si;
  return std::nullopt;
}

bool is_unit_token(std::string_view s) {
  if (find_unit(kLengthUnits, s) || find_unit(kForceUnits, s)) return true;
  return std::any_of(std::begin(kTimeUnits), std::end(kTimeUnits), [&](std::string_view t) { return iequals(t, s); });
}

// The unit a column name carries: `Force (N)`, `extension [in]`, `displacement_mm`; empty when none.
std::string unit_in_name(std::string_view name) {
  const std::size_t open = name.find_last_of("([");
  if (open != std::string_view::npos) {
    const std::size_t close = name.find_first_of(")]", open);
    if (close != std::string_view::npos) return std::string(trim(name.substr(open + 1, close - open - 1)));
  }
  const std::size_t underscore = name.rfind('_');
  if (underscore != std::string_view::npos) return std::string(trim(name.substr(underscore + 1)));
  return {};
}

// A cell of a units row: `(mm)`, `[N]`, or a bare known unit; the unit, or nullopt when the cell is none.
std::optional<std::string> units_row_cell(std::string_view cell) {
  cell = trim(cell);
  if (cell.size() >= 2 && ((cell.front() == '(' && cell.back() == ')') || (cell.front() == '[' && cell.back() == ']')))
    return std::string(trim(cell.substr(1, cell.size() - 2)));
  if (is_unit_token(cell)) return std::string(cell);
  return std::nullopt;
}

// ---- curve columns ----

bool names_force(std::string_view column) { return icontains(column, "force") || icontains(column, "load"); }
bool names_time(std::string_view column) { return icontains(column, "time"); }
bool names_displacement(std::string_view column) {
  for (const char* word : {"displacement", "extension", "deflection", "distance", "position", "travel"})
    if (icontains(column, word)) return true;
  return false;
}

char delimiter_of(std::string_view line) { return line.find('\t') != std::string_view::npos ? '\t' : ','; }

// Whether a row holds at least `at_least` non-empty cells and every non-empty cell passes `is`.
template <class Predicate>
bool every_cell(const std::vector<std::string>& cells, Predicate is, int at_least) {
  int count = 0;
  for (const std::string& c : cells) {
    if (c.empty()) continue;
    if (!is(c)) return false;
    ++count;
  }
  return count >= at_least;
}

// A data row: at least two numbers and nothing else.
bool is_numeric_row(const std::vector<std::string>& cells) {
  return every_cell(cells, [](const std::string& c) { return parse_number(c).has_value(); }, 2);
}

// A row of units below the header (Bluehill's `(s),(mm),(N)`): every non-empty cell a unit.
bool is_units_row(const std::vector<std::string>& cells) {
  return every_cell(cells, [](const std::string& c) { return units_row_cell(c).has_value(); }, 1);
}

std::string column_list(const std::vector<std::string>& header) {
  std::vector<std::string> q;
  for (const std::string& h : header) q.push_back(in_quotes(h));
  return join(q);
}

}  // namespace

const char* to_string(TestKind t) { return t == TestKind::kBend ? "bend" : "shear"; }

// ---- curves ----

Curve parse_curve(std::string_view text, const std::string& name) {
  // Rows that carry text (comments and blank lines dropped), with their cells.
  // A row that does not split (a stray quote) is kept whole: free-text header lines may hold one, and the error
  // is raised only where the row has to be a header or data.
  struct Row {
    Line line;
    std::vector<std::string> cells;
    std::string split_error;
  };
  std::vector<Row> rows;
  for (const Line& l : lines_of(text)) {
    if (is_comment_or_blank(l.text)) continue;
    Row row{l, {}, {}};
    try {
      row.cells = split_row(l.text, delimiter_of(l.text), name + ":" + std::to_string(l.number));
    } catch (const DataError& e) {
      row.cells = {std::string(trim(l.text))};
      row.split_error = e.what();
    }
    rows.push_back(std::move(row));
  }
  const auto where = [&](const Row& r) { return name + ":" + std::to_string(r.line.number); };
  const auto cells_of = [](const Row& r) -> const std::vector<std::string>& {
    if (!r.split_error.empty()) throw DataError(r.split_error);
    return r.cells;
  };

  // The data start at the first numeric row; the row above it is the header, or a units row under the header.
  std::size_t data_begin = 0;
  while (data_begin < rows.size() && !is_numeric_row(rows[data_begin].cells)) ++data_begin;
  if (data_begin == rows.size())
    throw DataError(name + ": no rows of numbers (expected a header such as displacement_mm,force_N, then one " +
                    "point per line)");
  if (data_begin == 0)
    throw DataError(where(rows[0]) + ": numbers before any header (the first line names the columns, e.g. " +
                    "displacement_mm,force_N or Displacement (mm),Force (N))");
  const Row* units_row = nullptr;
  std::size_t header_index = data_begin - 1;
  if (data_begin >= 2 && is_units_row(rows[data_begin - 1].cells)) {
    units_row = &rows[data_begin - 1];
    header_index = data_begin - 2;
  }
  const Row& header = rows[header_index];
  const std::vector<std::string>& columns = cells_of(header);

  // Which column is which.
  const std::size_t kNone = columns.size();
  std::size_t force_col = kNone, disp_col = kNone, time_col = kNone;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (force_col == kNone && names_force(columns[c])) force_col = c;
    else if (disp_col == kNone && names_displacement(columns[c])) disp_col = c;
    else if (time_col == kNone && names_time(columns[c])) time_col = c;
  }
  if (force_col == kNone && columns.size() == 2) force_col = disp_col == 1 ? 0 : 1;
  if (force_col == kNone)
    throw DataError(where(header) + ": no force column among " + column_list(columns) +
                    " (a column named Force or Load, with its unit)");
  if (disp_col == kNone)
    for (std::size_t c = 0; c < columns.size() && disp_col == kNone; ++c)
      if (c != force_col && c != time_col) disp_col = c;
  if (disp_col == kNone)
    throw DataError(where(header) + ": no displacement column among " + column_list(columns) +
                    " (export the distance or extension beside the force; time alone needs the test speed)");

  // Units: in the column name, else in the units row.
  const auto unit_factor = [&](std::size_t c, const Unit* table, std::size_t table_size, const char* quantity,
                               const char* known, const char* example) {
    std::string unit = unit_in_name(columns[c]);
    const Row* from = &header;
    if (unit.empty() && units_row && c < units_row->cells.size()) {
      unit = units_row_cell(units_row->cells[c]).value_or("");
      from = units_row;
    }
    if (unit.empty())
      throw DataError(where(header) + ": column " + in_quotes(columns[c]) + ": no " + quantity +
                      " unit (write it in the name, e.g. " + example + ", or in a units row below the header; known: " +
                      known + ")");
    const Unit* found = std::find_if(table, table + table_size, [&](const Unit& u) { return iequals(u.name, unit); });
    if (found == table + table_size)
      throw DataError(where(*from) + ": column " + in_quotes(columns[c]) + ": unknown " + quantity + " unit " +
                      in_quotes(unit) + " (known: " + known + ")");
    return found->to_si;
  };
  const double disp_factor = unit_factor(disp_col, kLengthUnits, std::size(kLengthUnits), "displacement",
                                         kLengthUnitList, "displacement_mm or Displacement (mm)");
  const double force_factor =
      unit_factor(force_col, kForceUnits, std::size(kForceUnits), "force", kForceUnitList, "force_N or Force (N)");

  Curve curve;
  curve.source = name;
  for (std::size_t r = data_begin; r < rows.size(); ++r) {
    const Row& row = rows[r];
    const std::vector<std::string>& cells = cells_of(row);
    if (cells.size() <= std::max(disp_col, force_col))
      throw DataError(where(row) + ": " + std::to_string(cells.size()) + " cells, the header (line " +
                      std::to_string(header.line.number) + ") has " + std::to_string(columns.size()) + ": " +
                      column_list(columns));
    for (const std::size_t c : {disp_col, force_col}) {
      const std::optional<double> v = parse_number(cells[c]);
      if (!v) {
        const char* hint = cells[c].find(',') != std::string::npos
                               ? " (a decimal comma or digit grouping? export with a decimal point and no grouping)"
                               : " (a decimal number)";
        throw DataError(where(row) + ": column " + in_quotes(columns[c]) + ": " + in_quotes(cells[c]) +
                        " is not a number" + hint);
      }
      (c == disp_col ? curve.displacement : curve.force).push_back(*v * (c == disp_col ? disp_factor : force_factor));
    }
  }

  // Format, for messages and reports: Bluehill's header lines read `General : ...`, `Specimen notes : ...`.
  const auto preamble_end = rows.begin() + static_cast<std::ptrdiff_t>(header_index);
  const bool key_value_preamble = std::any_of(rows.begin(), preamble_end, [](const Row& r) {
    return r.line.text.find(" : ") != std::string_view::npos;
  });
  const bool bluehill_columns = units_row && header_index == 0 && icontains(columns[disp_col], "extension") &&
                                icontains(columns[force_col], "load");
  if (key_value_preamble || bluehill_columns) curve.format = "bluehill";
  else if (header_index == 0 && columns.size() == 2) curve.format = "two-column";
  else curve.format = "texture-analyser";

  // Sign conventions. Tension-positive exports give a compression test negative loads: when the loading part (up
  // to the largest |F|) is mostly negative, the force is flipped so that the peak is positive. Displacement is
  // then the tool's travel from the first point, increasing towards the peak.
  auto& f = curve.force;
  auto& d = curve.displacement;
  std::size_t largest = 0;
  for (std::size_t i = 1; i < f.size(); ++i)
    if (std::abs(f[i]) > std::abs(f[largest])) largest = i;
  double loading_sum = 0.0;
  for (std::size_t i = 0; i <= largest; ++i) loading_sum += f[i];
  if (loading_sum < 0.0)
    for (double& v : f) v = -v;
  const std::size_t peak = static_cast<std::size_t>(std::max_element(f.begin(), f.end()) - f.begin());
  const double origin = d.front();
  const double direction = d[peak] < origin ? -1.0 : 1.0;
  for (double& v : d) v = direction * (v - origin);
  return curve;
}

Curve load_curve(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw DataError(file.string() + ": curve file not found");
  return parse_curve(read_text(file, "curve file"), file.string());
}

void write_curve_csv(const Curve& c, const fs::path& file) {
  if (c.displacement.size() != c.force.size())
    throw DataError(c.source + ": " + std::to_string(c.displacement.size()) + " displacements and " +
                    std::to_string(c.force.size()) + " forces (write_curve_csv needs one of each per point)");
  std::string text = "displacement_mm,force_N\n";
  char buf[64];
  for (std::size_t i = 0; i < c.force.size(); ++i) {
    // Shortest representation that reads back to the same double (full precision).
    char* p = std::to_chars(buf, buf + sizeof buf, units::to_mm(c.displacement[i])).ptr;
    *p++ = ',';
    p = std::to_chars(p, buf + sizeof buf, c.force[i]).ptr;
    *p++ = '\n';
    text.append(buf, p);
  }
  try {
    files::write_file_atomic(file, text);
  } catch (const std::runtime_error& e) {
    throw DataError(e.what());
  }
}

// ---- manifest ----

namespace {

enum class Role { kSample, kTest, kFile, kFMax, kSigmaC, kDiameter, kSpan, kSpeed, kLength, kCovariate };

struct KnownColumn {
  std::string_view name;  // as documented; matched without regard to case
  Role role;
};
constexpr KnownColumn kKnownColumns[] = {
    {"sample", Role::kSample},       {"test", Role::kTest},           {"file", Role::kFile},
    {"F_max_N", Role::kFMax},        {"sigma_c_MPa", Role::kSigmaC},  {"diameter_mm", Role::kDiameter},
    {"span_mm", Role::kSpan},        {"speed_mm_per_s", Role::kSpeed}, {"length_mm", Role::kLength}};

const char* const kRequired = "required: sample, test, and file or F_max_N or sigma_c_MPa";

}  // namespace

Dataset parse_manifest(std::string_view text, const fs::path& manifest, const ProtocolDefaults& defaults) {
  Dataset data;
  data.manifest = manifest;
  const std::string file = manifest.string();
  const auto where = [&](int line) { return file + ":" + std::to_string(line); };

  const std::vector<Line> lines = lines_of(text);
  std::size_t next = 0;
  while (next < lines.size() && is_comment_or_blank(lines[next].text)) ++next;
  if (next == lines.size())
    throw DataError(file + ": no header line (expected e.g. sample,test,file,F_max_N,diameter_mm; " + kRequired + ")");
  const Line& header_line = lines[next++];
  const std::vector<std::string> header = split_row(header_line.text, ',', where(header_line.number));

  // The role of each column; required and metadata names are matched without regard to case.
  std::vector<Role> roles;
  std::vector<std::string> names;  // documented spelling for known columns, the header's for covariates
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c].empty())
      throw DataError(where(header_line.number) + ": column " + std::to_string(c + 1) +
                      " has no name (every column needs one; " + kRequired + ")");
    Role role = Role::kCovariate;
    std::string column_name = header[c];
    for (const KnownColumn& k : kKnownColumns)
      if (iequals(k.name, header[c])) {
        role = k.role;
        column_name = std::string(k.name);
      }
    for (std::size_t e = 0; e < c; ++e)
      if (iequals(names[e], column_name))
        throw DataError(where(header_line.number) + ": column " + in_quotes(header[c]) + " appears twice (columns " +
                        std::to_string(e + 1) + " and " + std::to_string(c + 1) + ")");
    roles.push_back(role);
    names.push_back(column_name);
  }
  const auto has = [&](Role r) { return std::find(roles.begin(), roles.end(), r) != roles.end(); };
  for (const Role r : {Role::kSample, Role::kTest})
    if (!has(r))
      throw DataError(where(header_line.number) + ": the header lacks the column " +
                      in_quotes(r == Role::kSample ? "sample" : "test") + " (" + kRequired + "; columns found: " +
                      column_list(header) + ")");
  if (!has(Role::kFile) && !has(Role::kFMax) && !has(Role::kSigmaC))
    throw DataError(where(header_line.number) + ": the header has none of 'file', 'F_max_N', 'sigma_c_MPa' (" +
                    kRequired + "; columns found: " + column_list(header) + ")");

  std::vector<std::size_t> covariate_cols;
  for (std::size_t c = 0; c < roles.size(); ++c)
    if (roles[c] == Role::kCovariate) covariate_cols.push_back(c);
  // covariate_cells[k][sample]: the raw cell, empty when missing.
  std::vector<std::vector<std::string>> covariate_cells(covariate_cols.size());
  std::map<std::string, int> first_line_of_id;

  for (; next < lines.size(); ++next) {
    const Line& line = lines[next];
    if (is_comment_or_blank(line.text)) continue;
    const std::string at = where(line.number);
    const std::vector<std::string> cells = split_row(line.text, ',', at);
    if (cells.size() != header.size())
      throw DataError(at + ": " + std::to_string(cells.size()) + " cells, the header (line " +
                      std::to_string(header_line.number) + ") has " + std::to_string(header.size()) + ": " +
                      column_list(header) + " (an empty cell is a missing value; quote a cell that holds a comma)");

    Sample s;
    s.line = line.number;
    const auto cell = [&](Role r) -> std::string {
      for (std::size_t c = 0; c < roles.size(); ++c)
        if (roles[c] == r) return is_missing(cells[c]) ? std::string() : cells[c];
      return {};
    };
    // A positive number in a scalar or metadata column; nullopt when the cell is missing.
    const auto positive = [&](Role r, const char* column, const char* meaning) -> std::optional<double> {
      const std::string v = cell(r);
      if (v.empty()) return std::nullopt;
      const std::optional<double> x = parse_number(v);
      if (!x)
        throw DataError(at + ": column " + column + ": " + in_quotes(v) + " is not a number (" + meaning +
                        ", or leave the cell empty)");
      if (*x <= 0.0)
        throw DataError(at + ": column " + column + ": " + in_quotes(v) + " is not positive (" + meaning +
                        ", or leave the cell empty)");
      return x;
    };

    s.id = cell(Role::kSample);
    if (s.id.empty()) throw DataError(at + ": column sample: empty (every row needs a sample id)");
    if (const auto it = first_line_of_id.find(s.id); it != first_line_of_id.end())
      throw DataError(at + ": column sample: duplicate id " + in_quotes(s.id) + " (first at line " +
                      std::to_string(it->second) + "; sample ids are unique)");
    first_line_of_id[s.id] = line.number;

    const std::string test = lower(cell(Role::kTest));
    if (test == "bend") s.test = TestKind::kBend;
    else if (test == "shear") s.test = TestKind::kShear;
    else if (test.empty()) throw DataError(at + ": column test: empty (valid: bend, shear)");
    else throw DataError(at + ": column test: unknown value " + in_quotes(cell(Role::kTest)) + " (valid: bend, shear)");

    s.f_max = positive(Role::kFMax, "F_max_N", "the peak force in N");
    if (const auto sigma = positive(Role::kSigmaC, "sigma_c_MPa", "the bending strength in MPa"))
      s.sigma_c = *sigma * kMPa;

    if (const std::string rel = cell(Role::kFile); !rel.empty()) {
      const fs::path path = (manifest.parent_path() / rel).lexically_normal();
      std::error_code ec;
      if (!fs::is_regular_file(path, ec))
        throw DataError(at + ": column file: curve file not found: " + path.string() +
                        " (paths are relative to the manifest's folder)");
      try {
        s.curve = load_curve(path);
      } catch (const DataError& e) {
        throw DataError(at + ": column file: sample " + in_quotes(s.id) + ": " + e.what());
      }
    }
    if (!s.curve && !s.f_max && !s.sigma_c)
      throw DataError(at + ": sample " + in_quotes(s.id) +
                      ": neither a curve (column file) nor a scalar result (column F_max_N or sigma_c_MPa)");

    // Metadata: the protocol default where the bench did not record it. The span is a bending setting: a shear
    // sample gets the default without a report, since nothing of a shear test reads it.
    struct Meta {
      Role role;
      const char* column;
      const char* meaning;
      double* field;
      double fallback;  // [m] or [m/s]
      const char* unit;
      bool report;
    };
    const Meta metas[] = {
        {Role::kDiameter, "diameter_mm", "the stalk diameter in mm", &s.diameter, defaults.diameter, "mm", true},
        {Role::kSpan, "span_mm", "the support span in mm", &s.span, defaults.span, "mm", s.test == TestKind::kBend},
        {Role::kSpeed, "speed_mm_per_s", "the test speed in mm/s", &s.speed, defaults.speed, "mm/s", true},
        {Role::kLength, "length_mm", "the stalk length in mm", &s.length, defaults.length, "mm", true}};
    for (const Meta& m : metas) {
      if (const auto v = positive(m.role, m.column, m.meaning)) {
        *m.field = units::mm(*v);
        continue;
      }
      *m.field = m.fallback;
      if (!m.report) continue;
      s.filled.emplace_back(m.column);
      data.warnings.push_back(at + ": sample " + s.id + ": " + m.column + " missing, " +
                              format_number(units::to_mm(m.fallback)) + " " + m.unit + " (protocol default) used");
    }

    for (std::size_t k = 0; k < covariate_cols.size(); ++k) {
      const std::string& v = cells[covariate_cols[k]];
      covariate_cells[k].push_back(is_missing(v) ? std::string() : v);
    }
    data.samples.push_back(std::move(s));
  }
  if (data.samples.empty())
    throw DataError(file + ": no samples (one row per sample after the header line " +
                    std::to_string(header_line.number) + ")");

  // Covariates: numeric when every non-empty value is a number, else group labels.
  for (std::size_t k = 0; k < covariate_cols.size(); ++k) {
    const std::string& column = names[covariate_cols[k]];
    const auto& values = covariate_cells[k];
    const bool any = std::any_of(values.begin(), values.end(), [](const std::string& v) { return !v.empty(); });
    if (!any) {
      data.warnings.push_back(where(header_line.number) + ": column " + in_quotes(column) +
                              " has no values; not used as a covariate");
      continue;
    }
    const bool numeric = std::all_of(values.begin(), values.end(),
                                     [](const std::string& v) { return v.empty() || parse_number(v).has_value(); });
    (numeric ? data.numeric_covariates : data.group_covariates).push_back(column);
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (values[i].empty()) continue;
      if (numeric) data.samples[i].numeric[column] = *parse_number(values[i]);
      else data.samples[i].labels[column] = values[i];
    }
  }
  return data;
}

Dataset load_manifest(const fs::path& manifest, const ProtocolDefaults& defaults) {
  return parse_manifest(read_text(manifest, "manifest"), manifest, defaults);
}

std::vector<int> select_samples(const Dataset& d, const std::string& column, const std::string& value) {
  std::vector<int> out;
  const auto select_if = [&](auto&& match) {
    for (std::size_t i = 0; i < d.samples.size(); ++i)
      if (match(d.samples[i])) out.push_back(static_cast<int>(i));
  };
  const auto has = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  if (iequals(column, "sample")) {
    select_if([&](const Sample& s) { return s.id == value; });
  } else if (iequals(column, "test")) {
    select_if([&](const Sample& s) { return iequals(to_string(s.test), value); });
  } else if (has(d.numeric_covariates, column)) {
    const std::optional<double> x = parse_number(value);
    if (!x)
      throw DataError(d.manifest.string() + ": column " + in_quotes(column) + " is numeric; " + in_quotes(value) +
                      " is not a number");
    select_if([&](const Sample& s) {
      const auto it = s.numeric.find(column);
      return it != s.numeric.end() && it->second == *x;
    });
  } else if (has(d.group_covariates, column)) {
    select_if([&](const Sample& s) {
      const auto it = s.labels.find(column);
      return it != s.labels.end() && it->second == value;
    });
  } else {
    std::vector<std::string> valid = {"sample", "test"};
    valid.insert(valid.end(), d.numeric_covariates.begin(), d.numeric_covariates.end());
    valid.insert(valid.end(), d.group_covariates.begin(), d.group_covariates.end());
    throw DataError(d.manifest.string() + ": no column " + in_quotes(column) + " to select on (columns: " +
                    join(valid) + ")");
  }
  return out;
}

}  // namespace stalklab::gap
