// The configuration reader: an unknown key is refused with a suggestion, the valid keys (exactly those the code looked
// up) and its line; wrong types and out-of-range values name the key as written, its unit and what would be valid;
// sub-tables and arrays of tables are read by child readers that do the same.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/reader.h"

namespace stalklab::config {
namespace {

using Strings = std::vector<std::string>;

// The ConfigError message of `fn` ("" when it did not throw).
template <class Fn>
std::string error_of(Fn&& fn) {
  try {
    fn();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// A file's top-level table and its reader; messages name it f.toml.
struct File {
  explicit File(const std::string& text) : table(parse_toml(text, "f.toml")), r(table, "f.toml") {}
  File(const File&) = delete;  // r points into table
  toml::table table;
  Reader r;
};

void expect_parts(const std::string& message, const Strings& parts) {
  SCOPED_TRACE("message: " + message);
  ASSERT_FALSE(message.empty()) << "no error";
  for (const std::string& p : parts) EXPECT_NE(message.find(p), std::string::npos) << "missing '" << p << "'";
}

TEST(ConfigReader, UnknownKeyGetsSuggestionValidKeysAndLine) {
  const File f("speed_mm_per_s = 2\nwidht_mm = 3\n");
  const Reader& r = f.r;
  ASSERT_TRUE(r.quantity("speed", kSpeed));
  EXPECT_FALSE(r.quantity("width", kLength));
  expect_parts(error_of([&] { r.finish(); }),
               {"f.toml:widht_mm: unknown key 'widht_mm' (did you mean 'width_mm'? ",
                "valid: speed, speed_mm_per_s, width, width_mm)", "(line 2)"});
}

TEST(ConfigReader, FarOffKeyGetsNoSuggestionButTheUnitSpellings) {
  const File f("[mesh]\nedge_radius_inch = 0.01\nzzzzzz = 1\n");
  const Reader mesh = *f.r.table("mesh");
  (void)mesh.quantity("edge_radius", kLength);
  (void)mesh.quantity("zeta_angle", kAngle);
  const std::string m = error_of([&] { mesh.finish(); });
  // toml++ keeps keys in order: edge_radius_inch comes first, with its quantity's spellings.
  expect_parts(m, {"f.toml:mesh.edge_radius_inch: unknown key", "did you mean 'edge_radius_mm'?",
                   "'edge_radius' is written 'edge_radius' [m] or 'edge_radius_mm' [mm]", "(line 2)"});
  const toml::table u = parse_toml("zzzzzz = 1\n", "g.toml");
  const Reader g(u, "g.toml");
  (void)g.quantity("zeta_angle", kAngle);
  const std::string n = error_of([&] { g.finish(); });
  expect_parts(n, {"g.toml:zzzzzz: unknown key 'zzzzzz' (valid: zeta_angle, zeta_angle_deg)"});
  EXPECT_EQ(n.find("did you mean"), std::string::npos) << n;
  EXPECT_EQ(n.find("is written"), std::string::npos) << n;
}

TEST(ConfigReader, AKeyNeverReadIsReportedAndAReadOneIsNot) {
  const File f("name = \"a\"\ncount = 3\n");
  const Reader& r = f.r;
  EXPECT_EQ(r.string("name"), "a");
  expect_parts(error_of([&] { r.finish(); }), {"f.toml:count: unknown key 'count' (valid: name)", "(line 2)"});
  EXPECT_EQ(r.integer("count", 0), 3);
  EXPECT_EQ(error_of([&] { r.finish(); }), "");
  EXPECT_EQ(error_of([&] { r.finish(); }), "") << "finish() may be called again";
}

TEST(ConfigReader, ValidKeysAreExactlyTheLookedUpKeysInOrder) {
  const File f("b = 1\n");
  const Reader& r = f.r;
  EXPECT_TRUE(r.has("b"));
  EXPECT_FALSE(r.has("never"));
  EXPECT_TRUE(r.looked_up().empty()) << "a presence test is not a read";
  (void)r.number("b");
  (void)r.quantity("t", kTime);
  (void)r.string("kind");
  (void)r.number("b");  // asked for twice, listed once
  (void)r.table("sub");
  EXPECT_EQ(r.looked_up(), (Strings{"b", "t", "t_ms", "kind", "sub"}));
  // A copy of a reader shares its lookups: whichever copy reads a key, the table counts it as read.
  const Reader copy = r;
  (void)copy.boolean("flag");
  EXPECT_EQ(r.looked_up().back(), "flag");
  const std::string m = error_of([&] {
    const toml::table u = parse_toml("x = 1\n", "g.toml");
    const Reader g(u, "g.toml");
    (void)g.quantity("t", kTime);
    g.finish();
  });
  expect_parts(m, {"valid: t, t_ms)"});
}

TEST(ConfigReader, WrongTypesNameTheKeyAndWhatWasExpected) {
  const File f(
      "speed_mm_per_s = \"fast\"\nn = 2.5\nsub = 3\nmode = \"spin\"\nv_mm = [1, 2]\nw = [1, \"a\", 3]\nflag = 1\n"
      "x = \"a\"\n");
  const Reader& r = f.r;
  expect_parts(error_of([&] { (void)r.quantity("speed", kSpeed); }),
               {"f.toml:speed_mm_per_s: expected a number [mm/s], got string (line 1)"});
  expect_parts(error_of([&] { (void)r.integer("n", 1, 1000); }),
               {"f.toml:n: expected an integer from 1 to 1000, got floating-point (line 2)"});
  expect_parts(error_of([&] { (void)r.table("sub"); }), {"f.toml:sub: expected a table [sub], got integer"});
  expect_parts(error_of([&] { (void)r.tables("sub"); }), {"f.toml:sub: expected an array of tables ([[sub]])"});
  expect_parts(error_of([&] { (void)r.string("mode", {"fixed", "linear"}); }),
               {"f.toml:mode: 'spin' is not valid (valid: fixed, linear)"});
  expect_parts(error_of([&] { (void)r.vector_quantity("v", kLength); }),
               {"f.toml:v_mm: expected an array of 3 numbers [mm], got an array of 2"});
  expect_parts(error_of([&] { (void)r.vector3("w"); }), {"f.toml:w: element 1 is a string, expected a number"});
  expect_parts(error_of([&] { (void)r.boolean("flag"); }), {"f.toml:flag: expected true or false, got integer"});
  expect_parts(error_of([&] { (void)r.number("x", 1.0, "> 0 N"); }), {"f.toml:x: expected a number (> 0 N), got string"});
}

TEST(ConfigReader, OutOfRangeValuesNameTheValidRange) {
  const File f(
      "speed_mm_per_s = -2\ndelay = -1\nfactor = 0\nrepeats = 0\ngravity = 2000\naxis = [0, 0, 0]\nlength = 1\n"
      "length_mm = 1\n");
  const Reader& r = f.r;
  const Quantity speed = *r.quantity("speed", kSpeed);
  EXPECT_DOUBLE_EQ(speed.si, -2e-3);
  expect_parts(error_of([&] { (void)r.positive(speed); }),
               {"f.toml:speed_mm_per_s: -2 is out of range (valid: > 0 mm/s, finite) (line 1)"});
  expect_parts(error_of([&] { (void)r.non_negative(*r.quantity("delay", kTime)); }),
               {"f.toml:delay: -1 is out of range (valid: >= 0 s, finite)"});
  expect_parts(error_of([&] { (void)r.above(*r.number("factor"), 0.0, "0 < factor < 1000"); }),
               {"f.toml:factor: 0 is out of range (valid: 0 < factor < 1000)"});
  expect_parts(error_of([&] { (void)r.integer("repeats", 1, 1000); }),
               {"f.toml:repeats: expected an integer from 1 to 1000, got 0"});
  expect_parts(error_of([&] { (void)r.within(*r.number("gravity"), 0.0, 1000.0, "0 to 1000 m/s^2"); }),
               {"f.toml:gravity: 2000 is out of range (valid: 0 to 1000 m/s^2)"});
  expect_parts(error_of([&] { (void)r.unit_vector(*r.vector_quantity("axis", kDimensionless)); }),
               {"f.toml:axis: [0, 0, 0] has no direction"});
  expect_parts(error_of([&] { (void)r.quantity("length", kLength); }),
               {"f.toml:length_mm: give one of 'length' and 'length_mm', not both"});
  expect_parts(error_of([&] { (void)r.require(r.quantity("width", kLength), "width", kLength); }),
               {"f.toml:width: missing required key (give 'width' [m] or 'width_mm' [mm])"});
  // In range: the SI value comes back.
  EXPECT_DOUBLE_EQ(r.within(*r.number("factor"), 0.0, 1.0, "0 to 1"), 0.0);
}

TEST(ConfigReader, NestedTablesAndArraysOfTablesNameTheirPath) {
  const File f(R"(name = "tool"
[motion]
type = "keyframes"
[[motion.keys]]
time = 0
[[motion.keys]]
tme = 0.2
[mesh]
generator = "box"
name = "misplaced"
)");
  const Reader& top = f.r;
  (void)top.string("name");
  const Reader motion = *top.table("motion");
  const std::optional<Reader> mesh = top.table("mesh");
  top.finish();
  (void)motion.string("type");
  const std::vector<Reader> keys = motion.tables("keys");
  motion.finish();
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[1].path(), "motion.keys[1]");
  EXPECT_EQ(keys[0].where(), "f.toml:motion.keys[0]");
  (void)keys[0].quantity("time", kTime);
  keys[0].finish();
  (void)keys[1].quantity("time", kTime);
  expect_parts(error_of([&] { keys[1].finish(); }),
               {"f.toml:motion.keys[1].tme: unknown key 'tme' (did you mean 'time'? valid: time, time_ms)",
                "(line 7)"});
  expect_parts(error_of([&] { keys[1].fail("", "a bad key frame"); }), {"f.toml:motion.keys[1]: a bad key frame (line 6)"});
  // A top-level key written after [mesh] lands in [mesh]: the message says so.
  ASSERT_TRUE(mesh);
  (void)mesh->string("generator");
  expect_parts(error_of([&] { mesh->finish(); }),
               {"f.toml:mesh.name: unknown key 'name' (valid: generator)", "'name' is a top-level key",
                "(line 10)"});
}

TEST(ConfigReader, EntriesComeInFileOrderAndCountAsRead) {
  const File f("zeta = 1\nalpha = 2\nmid = 3\n");
  const Reader& r = f.r;
  Strings names;
  for (const auto& [k, n] : r.entries()) names.push_back(k);
  EXPECT_EQ(names, (Strings{"zeta", "alpha", "mid"}));
  EXPECT_EQ(error_of([&] { r.finish(); }), "");
}

TEST(ConfigReader, EmbeddedTableNamesItsPrefixAndSyntaxErrorsTheirLine) {
  const toml::table t = parse_toml("[[tools]]\nwidth = 1\n", "d.toml");
  const Reader tool(*t["tools"].as_array()->get(0)->as_table(), "d.toml", "tools[0]");
  expect_parts(error_of([&] { tool.finish(); }), {"d.toml:tools[0].width: unknown key 'width' (valid: none)"});
  expect_parts(error_of([&] { (void)parse_toml("[mesh]\nx = \"a\n", "s.toml"); }),
               {"s.toml:2:", "TOML syntax error"});
}

}  // namespace
}  // namespace stalklab::config
