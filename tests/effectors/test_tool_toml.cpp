// Tool descriptions in TOML: every example loads and builds; unit conversion, path resolution and frames;
// bad input gives a ToolError naming the file and the key (and what would be valid), never a crash.
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "effectors/tool.h"
#include "geometry/mesh_generators.h"
#include "geometry/mesh_loader.h"
#include "tests/effectors/effectors_test_util.h"
#include "common/units.h"

namespace stalklab::effectors {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

// The ToolError message for `text` parsed as "bad.toml" (empty if it parsed).
std::string error_of(const std::string& text, const fs::path& base_dir = fs::temp_directory_path()) {
  try {
    (void)parse_tool_toml(text, "bad.toml", base_dir);
  } catch (const ToolError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kBox = "[mesh]\ngenerator = \"box\"\n";

void expect_error(const std::string& text, const std::vector<std::string>& parts) {
  const std::string message = error_of(text);
  SCOPED_TRACE("TOML:\n" + text + "\nmessage: " + message);
  ASSERT_FALSE(message.empty()) << "accepted";
  EXPECT_EQ(message.rfind("bad.toml:", 0), 0u) << "does not start with the file name";
  for (const std::string& p : parts) EXPECT_NE(message.find(p), std::string::npos) << "missing '" << p << "'";
}

// ---- the examples ----

TEST(ToolToml, EveryExampleLoadsAndBuilds) {
  const fs::path dir = test::source_dir() / "examples" / "tools";
  int n = 0;
  std::vector<std::string> kinds;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".toml") continue;
    ++n;
    SCOPED_TRACE(e.path().string());
    ToolSpec spec;
    ASSERT_NO_THROW(spec = load_tool_toml(e.path()));
    Tool tool;
    ASSERT_NO_THROW(tool = build_tool(spec));
    EXPECT_GT(tool.mesh->num_triangles(), 0);
    EXPECT_TRUE(tool.report.closed()) << tool.report.summary();
    EXPECT_TRUE(tool.report.consistently_wound()) << tool.report.summary();
    ASSERT_TRUE(spec.material.stalk_contact.has_value());
    kinds.push_back(spec.kinematics.motion().kind_name());
    const dem::MeshBody body = to_mesh_body(tool, 1);
    EXPECT_EQ(body.name, spec.name);
    EXPECT_EQ(body.material, 1);
    EXPECT_TRUE(std::isfinite(body.max_speed));
    const bool fixed = spec.kinematics.motion().kind() == Motion::Kind::kFixed;
    EXPECT_EQ(static_cast<bool>(body.motion), !fixed);
    EXPECT_EQ(body.max_speed > 0.0, !fixed);
    if (body.motion) {
      const dem::MeshMotion m0 = body.motion(0.0);
      EXPECT_LE((m0.world_from_mesh.translation - body.world_from_mesh.translation).norm(), 0.0);
      for (double t = 0.0; t < 4.0; t += 0.05) {
        const dem::MeshMotion m = body.motion(t);
        ASSERT_TRUE(m.world_from_mesh.translation.allFinite() && m.velocity.allFinite());
        ASSERT_TRUE(m.world_from_mesh.is_rigid(1e-12));
      }
    }
  }
  EXPECT_GE(n, 8);
  for (const char* kind : {"fixed", "linear", "rotation", "keyframes", "sequence"}) {
    EXPECT_NE(std::find(kinds.begin(), kinds.end(), kind), kinds.end()) << "no example of " << kind;
  }
}

TEST(ToolToml, RigExamplesPlaceTheRigAroundTheStalk) {
  const fs::path dir = test::source_dir() / "examples" / "tools";
  const Tool indenter = build_tool(load_tool_toml(dir / "rig_bend_indenter.toml"));
  // The paper's stroke: 6 mm at 2 mm/s, 3 s; the nose starts 0.05 mm above the 3.68 mm stalk.
  EXPECT_NEAR(indenter.spec.kinematics.end_time(), 3.0, 1e-12);
  EXPECT_NEAR(indenter.spec.kinematics.travel(3.0), 6e-3, 1e-15);
  EXPECT_NEAR(indenter.spec.kinematics.at(0.0).world_from_tool.translation.z(), 1.89e-3, 1e-15);
  const Tool supports = build_tool(load_tool_toml(dir / "rig_bend_supports.toml"));
  const geometry::Aabb box = supports.mesh->bounding_box();
  EXPECT_NEAR(box.max.z() + supports.spec.kinematics.start().translation.z(), -1.84e-3, 1e-9);
  EXPECT_NEAR(box.extent().x(), 30e-3 + 4e-3, 1e-8);  // span + 2 radii
}

TEST(ToolToml, ScissorBladeTurnsAboutItsPivot) {
  const Tool scissor = build_tool(load_tool_toml(test::source_dir() / "examples/tools/scissor_blade.toml"));
  const Eigen::Vector3d pivot(21.92e-3, -12e-3, 0.0);
  for (double t : {0.0, 0.5, 1.0, 3.0}) {
    EXPECT_LE((reference_point_world(scissor, t) - pivot).norm(), 1e-15);
  }
  // Closes 45 deg: the edge centre (12 mm from the pivot) goes from +30 deg to -15 deg about x.
  const dem::MeshMotion end = mesh_motion_at(scissor.spec.kinematics, scissor.spec.tool_from_mesh, 10.0);
  const double deg = units::kDegree;
  EXPECT_LE((end.world_from_mesh.translation - (pivot + 12e-3 * Eigen::Vector3d(0, std::cos(15 * deg),
                                                                              -std::sin(15 * deg))))
                .norm(),
            1e-14);
  // The bound holds the edge tip: 22 mm + bevel from the pivot at 20 deg/s.
  EXPECT_NEAR(max_point_speed(scissor.spec.kinematics, scissor.reach), 20 * deg * scissor.reach, 1e-15);
}

// The cutter-blade generators (geometry/blade_generators.h): each loads from TOML with its own keys, builds a
// clean solid, and refuses its bad values naming the key.
TEST(ToolToml, CutterBladeGeneratorsLoadAndBuild) {
  struct Case {
    const char* generator;
    const char* keys;
  };
  const Case cases[] = {
      {"straight_blade", "width_mm = 10\nthickness_mm = 0.5\nwedge_angle_deg = 30\nedge_radius_mm = 0.1\n"
                         "edge_segments = 6\nwidth_segments = 10\n"},
      {"inclined_blade", "sliding_angle_deg = 30\nheight_mm = 20\n"},
      {"vnotch_blade", "notch_angle_deg = 60\n"},
      {"serrated_blade", "serration_pitch_mm = 1\nserration_depth_mm = 0.5\n"},
      {"scissor_blade", "which = \"upper\"\ngap_mm = 0.1\nopening_angle_deg = 40\npivot_offset_mm = 1\n"
                        "wedge_angle_deg = 45\n"},
      {"scissor_blade", "which = \"lower\"\n"},
      {"anvil", "length_mm = 20\nwidth_mm = 16\nthickness_mm = 5\ntop_z_mm = -4\n"},
  };
  for (const Case& c : cases) {
    const std::string text = std::string("[mesh]\ngenerator = \"") + c.generator + "\"\n" + c.keys;
    SCOPED_TRACE(text);
    ToolSpec spec;
    ASSERT_NO_THROW(spec = parse_tool_toml(text, "cut.toml", "."));
    EXPECT_EQ(mesh_generator_name(std::get<MeshGenerator>(spec.mesh)), c.generator);
    Tool tool;
    ASSERT_NO_THROW(tool = build_tool(spec));
    EXPECT_TRUE(tool.report.closed()) << tool.report.summary();
    EXPECT_TRUE(tool.report.consistently_wound()) << tool.report.summary();
    EXPECT_EQ(tool.report.n_degenerate, 0) << tool.report.summary();
  }
  const double deg = units::kDegree;
  const auto generator = [](const std::string& keys) {
    return std::get<MeshGenerator>(parse_tool_toml("[mesh]\n" + keys, "cut.toml", ".").mesh);
  };
  const MeshGenerator inclined = generator("generator = \"inclined_blade\"\nsliding_angle_deg = 30\nwidth_mm = 8\n");
  EXPECT_NEAR(std::get<geometry::InclinedBladeParams>(inclined).sliding_angle, 30 * deg, 1e-15);
  EXPECT_EQ(std::get<geometry::InclinedBladeParams>(inclined).width, 8e-3);
  const MeshGenerator upper = generator("generator = \"scissor_blade\"\nwhich = \"upper\"\ngap_mm = 0.1\n");
  EXPECT_EQ(std::get<ScissorBladeParams>(upper).side, geometry::ScissorSide::kUpper);
  EXPECT_EQ(std::get<ScissorBladeParams>(upper).gap, 0.1e-3);
  const geometry::Aabb anvil = generate_mesh(generator("generator = \"anvil\"\ntop_z_mm = -4\n")).bounding_box();
  EXPECT_EQ(anvil.max.z(), -4e-3);
  const geometry::Aabb serrated =
      generate_mesh(generator("generator = \"serrated_blade\"\nserration_pitch_mm = 2\n")).bounding_box();
  EXPECT_EQ(serrated.min.z(), 0.0);

  expect_error("[mesh]\ngenerator = \"scissor_blade\"\n",
               {"bad.toml:mesh.which: missing required key", "lower, upper"});
  expect_error("[mesh]\ngenerator = \"scissor_blade\"\nwhich = \"middle\"\n",
               {"bad.toml:mesh.which: 'middle' is not valid (valid: lower, upper)"});
  expect_error("[mesh]\ngenerator = \"inclined_blade\"\nsliding_angle_deg = 80\n",
               {"bad.toml:mesh: make_inclined_blade: sliding_angle", "[0, 75 deg]"});
  expect_error("[mesh]\ngenerator = \"inclined_blade\"\nsliding_angle_deg = -5\n",
               {"bad.toml:mesh.sliding_angle_deg: -5 is out of range (valid: >= 0 deg"});
  expect_error("[mesh]\ngenerator = \"serrated_blade\"\nserration_pich_mm = 1\n",
               {"bad.toml:mesh.serration_pich_mm: unknown key", "did you mean 'serration_pitch_mm'"});
  expect_error("[mesh]\ngenerator = \"vnotch_blade\"\nnotch_angle_deg = 10\n",
               {"bad.toml:mesh: make_vnotch_blade: height"});
  expect_error("[mesh]\ngenerator = \"anvil\"\nwhich = \"upper\"\n", {"bad.toml:mesh.which: unknown key"});
}

// ---- conversions, paths, frames ----

TEST(ToolToml, UnitsAreConvertedOnce) {
  const ToolSpec s = parse_tool_toml(std::string(kBox) + R"(
[motion]
type = "linear"
speed_mm_per_s = 2
acceleration_mm_per_s2 = 100
distance_mm = 6
delay = 0.5
)",
                                     "t.toml", ".");
  // Ramp up 20 ms over 0.02 mm, and down the same (the deceleration defaults to the acceleration).
  EXPECT_NEAR(s.kinematics.end_time(), 0.5 + 6e-3 / 2e-3 + 2e-3 / 100e-3, 1e-14);
  EXPECT_NEAR(s.kinematics.at(1.5).velocity.z(), -2e-3, 1e-18);
  EXPECT_EQ(s.name, "t");  // default name: the file's stem
  const ToolSpec r = parse_tool_toml(std::string(kBox) + R"(
[world_from_tool]
translation_mm = [1, 2, 3]
axis = [0, 0, 1]
angle_deg = 90
[motion]
type = "rotation"
pivot = [0, 0, 0]
axis = [0, 0, 1]
angular_speed_deg_per_s = 90
angle_deg = 45
)",
                                     "r.toml", ".");
  EXPECT_NEAR(r.kinematics.end_time(), 0.5, 1e-15);
  EXPECT_NEAR(r.kinematics.at(0.1).angular_velocity.z(), std::numbers::pi / 2, 1e-15);
  EXPECT_LE((r.kinematics.start().translation - Eigen::Vector3d(1e-3, 2e-3, 3e-3)).norm(), 1e-18);
  EXPECT_LE((r.kinematics.start().apply_vector(Eigen::Vector3d::UnitX()) - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

TEST(ToolToml, RelativeMeshFileResolvesAgainstTheTomlFolderWithUnitsAndAxes) {
  TempDir dir("relative");
  fs::create_directories(dir / "tools");
  fs::create_directories(dir / "meshes");
  // A box written in millimetres with y up: file x 0..10, y 0..20, z 0..30.
  geometry::write_stl_binary(geometry::make_box({0, 0, 0}, {10, 20, 30}), dir / "meshes" / "box_mm.stl");
  test::write_text(dir / "tools" / "t.toml", R"(
name = "box"
[mesh]
file = "../meshes/box_mm.stl"
units = "mm"
scale = 2
axes = ["+x", "-z", "+y"]
)");
  const Tool tool = build_tool(load_tool_toml(dir / "tools" / "t.toml"));
  const geometry::Aabb b = tool.mesh->bounding_box();
  // StalkLab x = file x, y = -file z, z = file y; metres = 2 * 1e-3 * file units.
  EXPECT_LE((b.min - Eigen::Vector3d(0, -0.06, 0)).norm(), 1e-12);
  EXPECT_LE((b.max - Eigen::Vector3d(0.02, 0, 0.04)).norm(), 1e-12);
  EXPECT_TRUE(tool.report.closed());
  EXPECT_TRUE(tool.report.consistently_wound());
}

TEST(ToolToml, MaterialPresetsAndOverrides) {
  const ToolSpec s = parse_tool_toml(std::string(kBox) + R"(
[material]
preset = "steel"
name = "hard_steel"
youngs_modulus_GPa = 210
)",
                                     "m.toml", ".");
  EXPECT_EQ(s.material.material.name, "hard_steel");
  EXPECT_EQ(s.material.material.youngs_modulus, 210e9);
  EXPECT_EQ(s.material.material.density, 7850.0);
  ASSERT_TRUE(s.material.stalk_contact.has_value());
  EXPECT_EQ(s.material.stalk_contact->static_friction, 0.268);
  const ToolSpec c = parse_tool_toml("material = \"pla\"\n" + std::string(kBox), "m.toml", ".");
  EXPECT_EQ(c.material.material.name, "pla");
  EXPECT_FALSE(c.material.stalk_contact.has_value());
  EXPECT_THROW(tool_material_preset("wood"), ToolError);
}

// ---- bad input: each message names the file and the key ----

TEST(ToolToml, UnknownKeysAreErrorsListingTheValidOnes) {
  expect_error("speed = 1\n" + std::string(kBox), {"bad.toml:speed: unknown key 'speed'", "valid: name"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"linear\"\nspeed_mm_per_sec = 2\n",
               {"bad.toml:motion.speed_mm_per_sec: unknown key", "did you mean 'speed_mm_per_s'", "distance_mm",
                "(line 5)"});
  expect_error(std::string(kBox) + R"(
[motion]
type = "sequence"
[[motion.segments]]
type = "fixed"
duration = 1
[[motion.segments]]
type = "linear"
speed_mm_per_s = 1
pivot_mm = [0, 0, 0]
)",
               {"bad.toml:motion.segments[1].pivot_mm: unknown key"});
  expect_error("[mesh]\ngenerator = \"shear_blade\"\nwidth_mm = 10\nwedge_angle = 0.3\nedge_radius_inch = 1\n",
               {"bad.toml:mesh.edge_radius_inch: unknown key", "edge_radius_mm"});
  // A top-level key written after a [table] header lands in that table: the message says so.
  expect_error(std::string(kBox) + "material = \"steel\"\n", {"bad.toml:mesh.material: unknown key", "top-level"});
  expect_error("[mesh]\nfile = \"x.stl\"\nwidth_mm = 3\n", {"bad.toml:mesh.width_mm: unknown key", "valid: file"});
}

TEST(ToolToml, WrongTypesAreErrors) {
  expect_error(std::string(kBox) + "[motion]\ntype = \"linear\"\nspeed_mm_per_s = \"fast\"\n",
               {"bad.toml:motion.speed_mm_per_s: expected a number [mm/s], got string"});
  expect_error(std::string(kBox) + "motion = 3\n", {"bad.toml:mesh.motion"});  // (lands in [mesh])
  expect_error("motion = 3\n" + std::string(kBox), {"bad.toml:motion: expected a table"});
  expect_error(std::string(kBox) + "[world_from_tool]\ntranslation_mm = [1, 2]\n",
               {"bad.toml:world_from_tool.translation_mm: expected an array of 3 numbers"});
  expect_error("[mesh]\ngenerator = \"shear_blade\"\nedge_segments = 2.5\n",
               {"bad.toml:mesh.edge_segments: expected an integer"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"spin\"\n",
               {"bad.toml:motion.type: 'spin' is not valid (valid: fixed, linear, rotation, keyframes, sequence)"});
  expect_error("material = 7\n" + std::string(kBox), {"bad.toml:material: expected a preset name"});
  expect_error("material = \"wood\"\n" + std::string(kBox), {"bad.toml:material: 'wood' is not valid", "steel"});
}

TEST(ToolToml, OutOfRangeValuesNameTheValidRange) {
  expect_error(std::string(kBox) + "[motion]\ntype = \"linear\"\nspeed_mm_per_s = -2\n",
               {"bad.toml:motion.speed_mm_per_s: -2 is out of range (valid: > 0 mm/s"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"linear\"\nspeed_mm_per_s = 2\ndelay = -1\n",
               {"bad.toml:motion.delay: -1 is out of range (valid: >= 0 s"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"rotation\"\npivot = [0, 0, 0]\naxis = [0, 0, 0]\n"
                                   "angular_speed = 1\n",
               {"bad.toml:motion.axis: [0, 0, 0] has no direction"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"linear\"\nspeed = 1\nspeed_mm_per_s = 2\n",
               {"bad.toml:motion.speed_mm_per_s: give one of 'speed' and 'speed_mm_per_s'"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"linear\"\ndistance_mm = 2\n",
               {"bad.toml:motion.speed: missing required key", "'speed_mm_per_s' [mm/s]"});
  expect_error("[mesh]\ngenerator = \"shear_blade\"\nthickness_mm = 0.3\nedge_radius_mm = 1\n",
               {"bad.toml:mesh: make_shear_blade: edge_radius"});
  expect_error("[mesh]\ngenerator = \"shear_blade\"\nwidth_mm = 0\n", {"bad.toml:mesh.width_mm: 0 is out of range"});
  expect_error("[mesh]\nfile = \"x.stl\"\naxes = [\"+x\", \"-x\", \"z\"]\n", {"bad.toml:mesh.axes"});
  expect_error("[material]\ndensity = 1000\n" + std::string(kBox), {"bad.toml:material: without 'preset'"});
  expect_error("[material]\npreset = \"steel\"\npoisson_ratio = 0.5\n" + std::string(kBox),
               {"bad.toml:material.poisson_ratio: 0.5 is out of range"});
  expect_error("[material]\npreset = \"steel\"\n[material.stalk_contact]\nrestitution = 0\n" + std::string(kBox),
               {"bad.toml:material.stalk_contact.restitution: 0 is out of range (valid: 0 < e <= 1)"});
  expect_error(std::string(kBox) + "[tool_from_mesh]\nangle_deg = 10\n", {"bad.toml:tool_from_mesh: 'angle_deg' needs 'axis'"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"sequence\"\n[[motion.segments]]\ntype = \"linear\"\n"
                                   "speed = 1\n[[motion.segments]]\ntype = \"fixed\"\nduration = 1\n",
               {"bad.toml:motion.segments[0]: this linear segment never ends"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"sequence\"\n", {"bad.toml:motion.segments: missing or empty"});
  expect_error("[mesh]\ngenerator = \"sphere\"\n", {"bad.toml:mesh.generator: 'sphere' is not valid", "shear_blade"});
  expect_error("name = \"x\"\n", {"bad.toml:mesh: missing required table [mesh]"});
  expect_error("[mesh]\nunits = \"mm\"\n", {"bad.toml:mesh: needs 'file'", "'generator'"});
}

TEST(ToolToml, KeyframeTimesMustIncrease) {
  const std::string keys = std::string(kBox) + R"(
[motion]
type = "keyframes"
[[motion.keys]]
time = 0.2
offset_mm = [0, 0, -1]
[[motion.keys]]
time = 0.2
offset_mm = [0, 0, -2]
)";
  expect_error(keys, {"bad.toml:motion.keys[1].time: 0.2 is not after motion.keys[0].time = 0.2",
                      "strictly increasing"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"keyframes\"\n[[motion.keys]]\ntime = 0\noffset_mm = [0, 0, 1]\n",
               {"bad.toml:motion.keys[0]: a key at time 0 is the start pose"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"keyframes\"\n", {"bad.toml:motion.keys: missing or empty"});
  expect_error(std::string(kBox) + "[motion]\ntype = \"keyframes\"\n[[motion.keys]]\noffset_mm = [0, 0, 1]\n",
               {"bad.toml:motion.keys[0].time: missing required key"});
}

TEST(ToolToml, MissingMeshFileNamesTheTomlFileAndThePath) {
  TempDir dir("missing");
  const fs::path toml = dir / "cutter.toml";
  test::write_text(toml, "[mesh]\nfile = \"blades/nope.stl\"\n");
  try {
    (void)load_tool_toml(toml);
    FAIL() << "accepted a missing mesh file";
  } catch (const ToolError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(toml.string() + ":mesh.file:"), std::string::npos) << m;
    EXPECT_NE(m.find("blades/nope.stl"), std::string::npos) << m;
    EXPECT_NE(m.find((dir.path() / "blades" / "nope.stl").string()), std::string::npos) << m;
  }
  EXPECT_THROW(load_tool_toml(dir / "no_such_tool.toml"), ToolError);
}

TEST(ToolToml, SyntaxErrorsGiveLineAndColumn) {
  const std::string m = error_of("[mesh]\ngenerator = \"box\n");
  EXPECT_NE(m.find("bad.toml:2:"), std::string::npos) << m;
  EXPECT_NE(m.find("TOML syntax error"), std::string::npos) << m;
}

TEST(ToolToml, UnreadableMeshIsAToolErrorNamingTheToml) {
  TempDir dir("unreadable");
  test::write_text(dir / "junk.stl", "this is not a mesh");
  test::write_text(dir / "t.toml", "[mesh]\nfile = \"junk.stl\"\n");
  const ToolSpec spec = load_tool_toml(dir / "t.toml");
  try {
    (void)build_tool(spec);
    FAIL() << "built a tool from junk";
  } catch (const ToolError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "t.toml").string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stalklab::effectors
