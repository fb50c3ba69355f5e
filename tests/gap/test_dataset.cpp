// The gap diagnosis's bench data: the manifest (comments, quoting, case, covariates, metadata filled from the
// protocol), the three curve formats with their units and sign conventions, every error's FILE:LINE and column,
// and the bundled examples (examples/gap/formats; tests run in the source root).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "gap/dataset.h"
#include "tests/apps/test_files.h"

namespace stalklab::gap {
namespace {
namespace fs = std::filesystem;

constexpr double kGramForce = 9.80665e-3;  // [N]
constexpr double kInch = 0.0254;           // [m]
constexpr double kPoundForce = 4.4482216152605;  // [N]

// A file in a test's folder (tests/apps/test_files.h fresh_dir), with the given text.
fs::path write_file(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name, std::ios::binary) << text;
  return dir / name;
}

// The message of the DataError `f` throws; fails the test when it throws none.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no DataError thrown";
  return {};
}

#define EXPECT_HAS(message, part) EXPECT_NE((message).find(part), std::string::npos) << (message)

// ---- curve formats ----

TEST(GapCurve, TwoColumnWithUnitsInTheHeaderIsConvertedToSi) {
  const Curve c = parse_curve("displacement_mm,force_N\n0,0\n0.5,1.25\n1.0,2.5\n", "a.csv");
  EXPECT_EQ(c.format, "two-column");
  EXPECT_EQ(c.source, "a.csv");
  ASSERT_EQ(c.force.size(), 3u);
  EXPECT_DOUBLE_EQ(c.displacement[1], 0.5e-3);
  EXPECT_DOUBLE_EQ(c.force[2], 2.5);
}

TEST(GapCurve, InchesAndKilonewtonsAndPoundsForceAndComments) {
  // Brackets, a force column first, comments and blank lines between the rows.
  const Curve c = parse_curve("# exported by hand\nload [kN],extension [in]\n\n0,0\n0.002,0.01\n# pause\n0.004,0.02\n",
                              "b.csv");
  ASSERT_EQ(c.force.size(), 3u);
  EXPECT_DOUBLE_EQ(c.displacement[2], 0.02 * kInch);
  EXPECT_DOUBLE_EQ(c.force[2], 4.0);
  const Curve d = parse_curve("Displacement (cm),Force (lbf)\n0,0\n0.1,1\n", "c.csv");
  EXPECT_DOUBLE_EQ(d.displacement[1], 1e-3);
  EXPECT_DOUBLE_EQ(d.force[1], kPoundForce);
  const Curve e = parse_curve("travel (\xC2\xB5m),force (mN)\n0,0\n500,750\n", "d.csv");  // µm
  EXPECT_DOUBLE_EQ(e.displacement[1], 0.5e-3);
  EXPECT_DOUBLE_EQ(e.force[1], 0.75);
}

TEST(GapCurve, DisplacementColumnIsTheNamedOneElseTheFirst) {
  const Curve named = parse_curve("F (N),deflection (mm)\n0,0\n2,1\n", "e.csv");
  EXPECT_DOUBLE_EQ(named.force[1], 2.0);
  EXPECT_DOUBLE_EQ(named.displacement[1], 1e-3);
  const Curve unnamed = parse_curve("x (mm),y (N)\n0,0\n1,2\n", "f.csv");
  EXPECT_DOUBLE_EQ(unnamed.displacement[1], 1e-3);
  EXPECT_DOUBLE_EQ(unnamed.force[1], 2.0);
}

TEST(GapCurve, TensionPositiveExportIsFlippedSoThatThePeakIsPositive) {
  // Compression recorded as negative load and negative extension (a tension-positive frame).
  const Curve c = parse_curve("extension_mm,load_N\n0,0\n-0.1,-1\n-0.2,-3\n-0.3,-4\n-0.4,-1\n-0.5,0.2\n", "g.csv");
  EXPECT_DOUBLE_EQ(c.force[3], 4.0);
  EXPECT_DOUBLE_EQ(c.force[5], -0.2);
  EXPECT_DOUBLE_EQ(c.displacement[3], 0.3e-3);
  // A position column that starts away from zero becomes travel from the first point.
  const Curve p = parse_curve("position_mm,force_N\n12,0\n12.5,1\n13,2\n", "h.csv");
  EXPECT_DOUBLE_EQ(p.displacement[0], 0.0);
  EXPECT_DOUBLE_EQ(p.displacement[2], 1e-3);
}

TEST(GapCurve, TextureAnalyserExportWithHeaderLinesTabsAndGrams) {
  const std::string text =
      "\"Stalk 7\"\n"
      "Test Mode: Compression\n"
      "Force (g)\tDistance (mm)\tTime (sec)\n"
      "0.0\t0.000\t0.00\n"
      "102.0\t0.100\t0.05\n"
      "204.0\t0.200\t0.10\n";
  const Curve c = parse_curve(text, "ta.txt");
  EXPECT_EQ(c.format, "texture-analyser");
  ASSERT_EQ(c.force.size(), 3u);
  EXPECT_DOUBLE_EQ(c.force[2], 204.0 * kGramForce);
  EXPECT_DOUBLE_EQ(c.displacement[2], 0.2e-3);
  // A units row under the header, comma separated, kilograms-force.
  const Curve k = parse_curve("Batch A\nTime,Distance,Force\nsec,mm,kg\n0,0,0\n1,0.5,0.1\n", "ta2.csv");
  EXPECT_EQ(k.format, "texture-analyser");
  EXPECT_DOUBLE_EQ(k.force[1], 0.1 * 9.80665);
  EXPECT_DOUBLE_EQ(k.displacement[1], 0.5e-3);
}

TEST(GapCurve, BluehillRawCsvWithKeyValueLinesUnitsRowAndQuotedNumbers) {
  const std::string text =
      "General : Method name,\"Stalk bend\"\r\n"
      "General : Sample ID,\"K12\"\r\n"
      "Specimen notes : ,\"left vine, 3.6 mm\"\r\n"
      "Time,Extension,Load\r\n"
      "(s),(in),(lbf)\r\n"
      "\"0.000\",\"0.00000\",\"0.000\"\r\n"
      "\"0.500\",\"0.01000\",\"0.500\"\r\n"
      "\"1.000\",\"0.02000\",\"1.000\"\r\n";
  const Curve c = parse_curve(text, "bh.csv");
  EXPECT_EQ(c.format, "bluehill");
  ASSERT_EQ(c.force.size(), 3u);
  EXPECT_DOUBLE_EQ(c.displacement[2], 0.02 * kInch);
  EXPECT_DOUBLE_EQ(c.force[1], 0.5 * kPoundForce);
}

TEST(GapCurve, BundledExamplesOfEachFormatParse) {
  const Curve two = load_curve("examples/gap/formats/two_column.csv");
  EXPECT_EQ(two.format, "two-column");
  ASSERT_EQ(two.force.size(), 10u);
  EXPECT_DOUBLE_EQ(two.force[7], 4.31);
  EXPECT_DOUBLE_EQ(two.displacement[7], 0.35e-3);

  const Curve ta = load_curve("examples/gap/formats/texture_analyser.txt");
  EXPECT_EQ(ta.format, "texture-analyser");
  ASSERT_EQ(ta.force.size(), 10u);
  EXPECT_DOUBLE_EQ(ta.force[7], 439.5 * kGramForce);
  EXPECT_DOUBLE_EQ(ta.displacement[7], 0.35e-3);

  const Curve bh = load_curve("examples/gap/formats/bluehill.csv");
  EXPECT_EQ(bh.format, "bluehill");
  ASSERT_EQ(bh.force.size(), 8u);
  EXPECT_DOUBLE_EQ(bh.force[5], 8.62);  // 0.00862 kN
  EXPECT_DOUBLE_EQ(bh.displacement[5], 0.25e-3);
}

TEST(GapCurve, ErrorsNameTheFileLineColumnAndWhatWouldBeValid) {
  std::string m = error_of([] { parse_curve("displacement_mm,force_oz\n0,0\n1,1\n", "u.csv"); });
  EXPECT_HAS(m, "u.csv:1");
  EXPECT_HAS(m, "force_oz");
  EXPECT_HAS(m, "'oz'");
  EXPECT_HAS(m, "known: N, kN, mN, gf (g), kgf (kg), lbf");

  m = error_of([] { parse_curve("Time,Extension,Load\n(s),(furlong),(N)\n0,0,0\n1,1,1\n", "v.csv"); });
  EXPECT_HAS(m, "v.csv:2");  // the unit came from the units row
  EXPECT_HAS(m, "'Extension'");
  EXPECT_HAS(m, "known: mm, m, cm, um (µm), in");

  m = error_of([] { parse_curve("displacement,force\n0,0\n1,1\n", "w.csv"); });
  EXPECT_HAS(m, "w.csv:1");
  EXPECT_HAS(m, "no displacement unit");

  m = error_of([] { parse_curve("displacement_mm,force_N\n0,0\n0.1,abc\n", "x.csv"); });
  EXPECT_HAS(m, "x.csv:3");
  EXPECT_HAS(m, "'force_N'");
  EXPECT_HAS(m, "'abc' is not a number");

  m = error_of([] { parse_curve("displacement_mm\tforce_N\n0\t0\n0,1\t1,5\n", "y.csv"); });
  EXPECT_HAS(m, "y.csv:3");
  EXPECT_HAS(m, "decimal comma");

  m = error_of([] { parse_curve("Time (s),Force (N)\n0,0\n1,1\n", "z.csv"); });
  EXPECT_HAS(m, "z.csv:1");
  EXPECT_HAS(m, "no displacement column");

  m = error_of([] { parse_curve("0,0\n1,1\n", "n.csv"); });
  EXPECT_HAS(m, "n.csv:1");
  EXPECT_HAS(m, "header");

  m = error_of([] { parse_curve("# nothing but words\nhello\n", "e.csv"); });
  EXPECT_HAS(m, "e.csv");
  EXPECT_HAS(m, "no rows of numbers");

  m = error_of([] { parse_curve("displacement_mm,force_N\n0,0\n1\n", "s.csv"); });
  EXPECT_HAS(m, "s.csv:3");
  EXPECT_HAS(m, "1 cells");

  m = error_of([] { load_curve("examples/gap/formats/no_such_curve.csv"); });
  EXPECT_HAS(m, "no_such_curve.csv");
  EXPECT_HAS(m, "not found");
}

TEST(GapCurve, WriteCurveCsvRoundTripsAtFullPrecisionAndLeavesNoTemporary) {
  const fs::path dir = test::fresh_dir("gap_write");
  Curve c;
  c.source = "sim";
  c.format = "simulated";
  for (int i = 0; i < 50; ++i) {
    c.displacement.push_back(1e-5 * i + 1e-9 / 3.0);
    c.force.push_back(std::sin(0.1 * i) / 7.0 + 1.0);
  }
  const fs::path file = dir / "curve.csv";
  write_curve_csv(c, file);
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  EXPECT_EQ(test::read_text(file).substr(0, 24), "displacement_mm,force_N\n");
  const Curve back = load_curve(file);
  ASSERT_EQ(back.force.size(), c.force.size());
  for (std::size_t i = 0; i < c.force.size(); ++i) {
    EXPECT_EQ(back.force[i], c.force[i]);  // shortest round-trip representation: exact
    // Travel from the first point, through mm and back: a few ulps.
    EXPECT_NEAR(back.displacement[i], c.displacement[i] - c.displacement[0], 1e-18);
  }
}

// ---- manifest ----

const char* const kManifest =
    "# bench of March: bending and shear\n"
    "\n"
    "Sample,TEST,F_max_n,Sigma_C_MPa,Diameter_MM,span_mm,speed_mm_per_s,length_mm,moisture_pct,batch,position\n"
    "b1,bend,5.1,7.2,3.6,30,2,44,81.5,A,1\n"
    "# a re-run sample\n"
    "b2,Bend,4.8,,3.7,30,2,44,,\"A, re-run\",2\n"
    "s1,shear,8.7,,,,,,79.0,B,top\n";

TEST(GapManifest, ParsesCommentsQuotesCaseAndCovariates) {
  const Dataset d = parse_manifest(kManifest, "bench/m.csv");
  ASSERT_EQ(d.samples.size(), 3u);
  const Sample& b1 = d.samples[0];
  EXPECT_EQ(b1.id, "b1");
  EXPECT_EQ(b1.test, TestKind::kBend);
  EXPECT_EQ(b1.line, 4);
  ASSERT_TRUE(b1.f_max.has_value());
  EXPECT_DOUBLE_EQ(*b1.f_max, 5.1);
  ASSERT_TRUE(b1.sigma_c.has_value());
  EXPECT_DOUBLE_EQ(*b1.sigma_c, 7.2e6);  // MPa -> Pa
  EXPECT_DOUBLE_EQ(b1.diameter, 3.6e-3);
  EXPECT_DOUBLE_EQ(b1.span, 30e-3);
  EXPECT_DOUBLE_EQ(b1.speed, 2e-3);
  EXPECT_DOUBLE_EQ(b1.length, 44e-3);
  EXPECT_TRUE(b1.filled.empty());
  EXPECT_FALSE(b1.curve.has_value());

  EXPECT_EQ(d.samples[1].test, TestKind::kBend);
  EXPECT_EQ(d.samples[1].line, 6);
  EXPECT_FALSE(d.samples[1].sigma_c.has_value());
  EXPECT_EQ(d.samples[2].test, TestKind::kShear);

  // moisture_pct: numbers with one missing; batch: labels (one quoted, with a comma); position: "1", "2", "top".
  EXPECT_EQ(d.numeric_covariates, std::vector<std::string>({"moisture_pct"}));
  EXPECT_EQ(d.group_covariates, std::vector<std::string>({"batch", "position"}));
  EXPECT_DOUBLE_EQ(b1.numeric.at("moisture_pct"), 81.5);
  EXPECT_EQ(d.samples[1].numeric.count("moisture_pct"), 0u);
  EXPECT_EQ(d.samples[1].labels.at("batch"), "A, re-run");
  EXPECT_EQ(d.samples[0].labels.at("position"), "1");
  EXPECT_EQ(d.samples[2].labels.at("position"), "top");
}

TEST(GapManifest, MissingMetadataIsFilledFromTheProtocolAndReported) {
  const Dataset d = parse_manifest(kManifest, "bench/m.csv");
  const Sample& s1 = d.samples[2];
  const ProtocolDefaults defaults;
  EXPECT_DOUBLE_EQ(s1.diameter, defaults.diameter);
  EXPECT_DOUBLE_EQ(s1.speed, defaults.speed);
  EXPECT_DOUBLE_EQ(s1.length, defaults.length);
  EXPECT_DOUBLE_EQ(s1.span, defaults.span);
  // The span is a bending setting: filled for the shear sample, not reported.
  EXPECT_EQ(s1.filled, std::vector<std::string>({"diameter_mm", "speed_mm_per_s", "length_mm"}));
  ASSERT_EQ(d.warnings.size(), 3u);
  EXPECT_EQ(d.warnings[0], "bench/m.csv:7: sample s1: diameter_mm missing, 3.68 mm (protocol default) used");
  EXPECT_EQ(d.warnings[1], "bench/m.csv:7: sample s1: speed_mm_per_s missing, 2 mm/s (protocol default) used");
  EXPECT_EQ(d.warnings[2], "bench/m.csv:7: sample s1: length_mm missing, 43.84 mm (protocol default) used");

  // A bending sample without a span column gets the default span, reported; other defaults can be given.
  ProtocolDefaults other;
  other.span = 40e-3;
  const Dataset e = parse_manifest("sample,test,F_max_N,diameter_mm,speed_mm_per_s,length_mm\nx,bend,3,3.5,2,40\n",
                                   "n.csv", other);
  EXPECT_DOUBLE_EQ(e.samples[0].span, 40e-3);
  EXPECT_EQ(e.samples[0].filled, std::vector<std::string>({"span_mm"}));
  ASSERT_EQ(e.warnings.size(), 1u);
  EXPECT_EQ(e.warnings[0], "n.csv:2: sample x: span_mm missing, 40 mm (protocol default) used");
}

TEST(GapManifest, CurvesAreReadRelativeToTheManifestAndLeaveFMaxEmpty) {
  const Dataset d = load_manifest("examples/gap/formats/manifest.csv");
  ASSERT_EQ(d.samples.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(d.samples[i].curve.has_value()) << d.samples[i].id;
    EXPECT_FALSE(d.samples[i].f_max.has_value()) << d.samples[i].id;  // the diagnosis takes it from the curve
  }
  EXPECT_EQ(d.samples[0].curve->format, "two-column");
  EXPECT_EQ(d.samples[1].curve->format, "texture-analyser");
  EXPECT_EQ(d.samples[2].curve->format, "bluehill");
  EXPECT_EQ(d.samples[2].labels.at("batch"), "B, north row");
  EXPECT_FALSE(d.samples[3].curve.has_value());
  EXPECT_DOUBLE_EQ(*d.samples[3].f_max, 8.9);
  EXPECT_EQ(d.samples[3].filled, std::vector<std::string>({"diameter_mm", "length_mm"}));
  EXPECT_EQ(d.numeric_covariates, std::vector<std::string>({"moisture_pct"}));
  EXPECT_EQ(d.group_covariates, std::vector<std::string>({"batch"}));
}

TEST(GapManifest, MissingValueMarkersAndEmptyColumns) {
  const Dataset d = parse_manifest(
      "sample,test,F_max_N,sigma_c_MPa,moisture,notes\n"
      "a,bend,3,,80.5,\n"
      "b,bend,NA,6.5,81,\n"
      "c,shear,4,,N/A,\n"
      "d,shear,5,na,NaN,\n",
      "na.csv");
  EXPECT_FALSE(d.samples[1].f_max.has_value());
  EXPECT_EQ(d.numeric_covariates, std::vector<std::string>({"moisture"}));
  EXPECT_TRUE(d.group_covariates.empty());
  EXPECT_EQ(d.samples[2].numeric.count("moisture"), 0u);
  EXPECT_TRUE(std::any_of(d.warnings.begin(), d.warnings.end(), [](const std::string& w) {
    return w.find("na.csv:1: column 'notes' has no values") != std::string::npos;
  }));
}

TEST(GapManifest, ErrorsNameTheFileLineColumnAndWhatWouldBeValid) {
  const char* const head = "sample,test,file,F_max_N,diameter_mm\n";
  std::string m = error_of([&] { parse_manifest(std::string(head) + "a,bend,,3,3.6\nb,tension,,3,3.6\n", "m.csv"); });
  EXPECT_HAS(m, "m.csv:3");
  EXPECT_HAS(m, "column test");
  EXPECT_HAS(m, "'tension'");
  EXPECT_HAS(m, "valid: bend, shear");

  m = error_of([&] { parse_manifest(std::string(head) + "# c\na,bend,,,3.6\n", "m.csv"); });
  EXPECT_HAS(m, "m.csv:3");
  EXPECT_HAS(m, "sample 'a'");
  EXPECT_HAS(m, "column file");
  EXPECT_HAS(m, "F_max_N or sigma_c_MPa");

  m = error_of([&] { parse_manifest(std::string(head) + "a,bend,,3,3.6\nb,bend,,3,3.6\na,shear,,4,3.6\n", "m.csv"); });
  EXPECT_HAS(m, "m.csv:4");
  EXPECT_HAS(m, "column sample");
  EXPECT_HAS(m, "duplicate id 'a'");
  EXPECT_HAS(m, "first at line 2");

  m = error_of([&] { parse_manifest(std::string(head) + "a,bend,,3.4 N,3.6\n", "m.csv"); });
  EXPECT_HAS(m, "m.csv:2");
  EXPECT_HAS(m, "column F_max_N");
  EXPECT_HAS(m, "'3.4 N' is not a number");

  m = error_of([&] { parse_manifest(std::string(head) + "a,bend,,3,-1\n", "m.csv"); });
  EXPECT_HAS(m, "m.csv:2");
  EXPECT_HAS(m, "column diameter_mm");
  EXPECT_HAS(m, "not positive");

  m = error_of([&] { parse_manifest(std::string(head) + "a,bend,,3\n", "m.csv"); });
  EXPECT_HAS(m, "m.csv:2");
  EXPECT_HAS(m, "4 cells");

  m = error_of([&] { parse_manifest(std::string(head) + "a,bend,\"x,3,3.6\n", "m.csv"); });
  EXPECT_HAS(m, "m.csv:2");
  EXPECT_HAS(m, "not closed");

  m = error_of([] { parse_manifest("# only\nsample,file\na,x.csv\n", "h.csv"); });
  EXPECT_HAS(m, "h.csv:2");
  EXPECT_HAS(m, "'test'");
  EXPECT_HAS(m, "required: sample, test");

  m = error_of([] { parse_manifest("sample,test,diameter_mm\na,bend,3\n", "h.csv"); });
  EXPECT_HAS(m, "h.csv:1");
  EXPECT_HAS(m, "'file', 'F_max_N', 'sigma_c_MPa'");

  m = error_of([] { parse_manifest("sample,test,F_max_N,Sample\na,bend,3,b\n", "h.csv"); });
  EXPECT_HAS(m, "h.csv:1");
  EXPECT_HAS(m, "appears twice");

  m = error_of([] { parse_manifest("sample,test,F_max_N\n", "h.csv"); });
  EXPECT_HAS(m, "no samples");

  // A curve file that is not there: the resolved path; one in a unit the reader does not know: the curve's own
  // FILE:LINE after the manifest's.
  const fs::path dir = test::fresh_dir("gap_manifest_errors");
  write_file(dir, "oz.csv", "displacement_mm,force_oz\n0,0\n1,1\n");
  const fs::path manifest = write_file(dir, "m.csv", "sample,test,file\n# first\na,bend,missing.csv\n");
  m = error_of([&] { load_manifest(manifest); });
  EXPECT_HAS(m, manifest.string() + ":3");
  EXPECT_HAS(m, "column file");
  EXPECT_HAS(m, "not found: " + (dir / "missing.csv").string());

  write_file(dir, "m.csv", "sample,test,file\na,bend,oz.csv\n");
  m = error_of([&] { load_manifest(manifest); });
  EXPECT_HAS(m, manifest.string() + ":2");
  EXPECT_HAS(m, (dir / "oz.csv").string() + ":1");
  EXPECT_HAS(m, "'force_oz'");
  EXPECT_HAS(m, "known: N, kN, mN, gf (g), kgf (kg), lbf");

  m = error_of([&] { load_manifest(dir / "none.csv"); });
  EXPECT_HAS(m, "none.csv");
  EXPECT_HAS(m, "cannot read the manifest");
}

TEST(GapManifest, SelectSamplesByIdTestNumericAndGroupColumns) {
  const Dataset d = parse_manifest(kManifest, "bench/m.csv");
  EXPECT_EQ(select_samples(d, "test", "bend"), std::vector<int>({0, 1}));
  EXPECT_EQ(select_samples(d, "TEST", "shear"), std::vector<int>({2}));
  EXPECT_EQ(select_samples(d, "sample", "b2"), std::vector<int>({1}));
  EXPECT_EQ(select_samples(d, "batch", "B"), std::vector<int>({2}));
  EXPECT_EQ(select_samples(d, "batch", "A, re-run"), std::vector<int>({1}));
  EXPECT_EQ(select_samples(d, "moisture_pct", "79"), std::vector<int>({2}));
  EXPECT_TRUE(select_samples(d, "batch", "Z").empty());
  const std::string m = error_of([&] { select_samples(d, "colour", "red"); });
  EXPECT_HAS(m, "'colour'");
  EXPECT_HAS(m, "sample, test, moisture_pct, batch, position");
  EXPECT_HAS(error_of([&] { select_samples(d, "moisture_pct", "wet"); }), "'wet' is not a number");
}

}  // namespace
}  // namespace stalklab::gap
