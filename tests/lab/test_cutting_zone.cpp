// The cutting zone placed along the tools' swept paths (lab/cutting_zone.h): the swept extent against closed forms
// (a blade's thickness, an inclined plane clipped to the stalk's box), and where place_cutting_zone puts the zone
// and when it leaves it alone.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include "effectors/tool.h"
#include "lab/cutting_zone.h"
#include "lab/design_file.h"
#include "lab/picking.h"
#include "lab/shear_test.h"

namespace stalklab::lab {
namespace {

// The shear protocol's blade (0.3 mm thick along x), its edge 3 mm above the stalk's axis at x = x0, moving -z
// at 0.1 m/s for 8 mm (through the 3.68 mm stalk and out below).
effectors::ToolSpec protocol_blade_at(double x0) {
  effectors::ToolSpec t;
  t.name = "blade";
  t.mesh = effectors::MeshGenerator{ShearRigSpec::default_blade()};
  effectors::LinearMotion m;
  m.direction = -Eigen::Vector3d::UnitZ();
  m.profile.speed = 0.1;
  m.profile.distance = 8e-3;
  t.kinematics = effectors::Kinematics(effectors::Motion::linear(m),
                                       geometry::RigidTransform::from_translation({x0, 0.0, 3e-3}));
  return t;
}

// A cutting zone as calibrate targets writes it: 1 mm wide, graded over 0.5 mm, for cutting protocols only.
dem::StalkSpec zoned_stalk() {
  dem::StalkSpec s;
  s.packing = dem::Packing::kRandomDense;
  s.fine_radius = 0.06e-3;
  s.fine_width = 1e-3;
  s.fine_transition = 0.5e-3;
  s.fine_zone_cutting_only = true;
  return s;
}

TEST(CuttingZone, TheProtocolBladeSweepsItsThicknessAndGetsTheCalibratedZone) {
  const effectors::Tool blade = effectors::build_tool(protocol_blade_at(12e-3));
  const SweptExtent e = swept_extent(blade, 2.04e-3, 43.84e-3, 0.1);
  ASSERT_TRUE(e.touches);
  const double t = ShearRigSpec::default_blade().thickness;
  EXPECT_NEAR(e.x_min, 12e-3 - 0.5 * t, 1e-12);
  EXPECT_NEAR(e.x_max, 12e-3 + 0.5 * t, 1e-12);
  EXPECT_GE(e.poses, 161);  // 8 mm in steps of at most 0.05 mm
  EXPECT_EQ(protocol_blade_thickness(), t);

  ZonePlacement p;
  const dem::StalkSpec placed = place_cutting_zone(zoned_stalk(), {blade}, 0.1, p);
  ASSERT_TRUE(p.placed) << p.note;
  EXPECT_NEAR(placed.fine_centre, 12e-3, 1e-12);
  EXPECT_NEAR(placed.fine_width, 1e-3, 1e-12);  // the protocol's blade: the calibrated width exactly
  EXPECT_EQ(placed.fine_radius, 0.06e-3);
  EXPECT_NE(p.note.find("centred at 12.000 mm"), std::string::npos) << p.note;
}

// One large triangle in the plane x = z tan(phi), through the origin: inside the box |y|, |z| <= h it spans
// x in [-h tan(phi), h tan(phi)] exactly, whatever its size outside (the clipping, not its vertices, sets it).
TEST(CuttingZone, AnInclinedFaceCountsOnlyWhereItIsInsideTheStalksBox) {
  const double phi = 0.3, h = 2e-3, big = 50e-3;
  std::vector<Eigen::Vector3d> v = {{-big * std::tan(phi), -big, -big},
                                    {-big * std::tan(phi), big, -big},
                                    {big * std::tan(phi), 0.0, big}};
  effectors::Tool tool;
  tool.spec.kinematics = effectors::Kinematics(effectors::Motion::fixed(),
                                               geometry::RigidTransform::from_translation({20e-3, 0.0, 0.0}));
  tool.mesh = std::make_shared<geometry::TriangleMesh>(v, std::vector<geometry::Triangle>{{0, 1, 2}});
  const SweptExtent e = swept_extent(tool, h, 43.84e-3, 0.01);
  ASSERT_TRUE(e.touches);
  EXPECT_EQ(e.poses, 1);  // a fixed tool
  EXPECT_NEAR(e.x_min, 20e-3 - h * std::tan(phi), 1e-12);
  EXPECT_NEAR(e.x_max, 20e-3 + h * std::tan(phi), 1e-12);
  // Moved clear of the box (above it by 1 mm more than its reach): nothing.
  tool.spec.kinematics = effectors::Kinematics(effectors::Motion::fixed(),
                                               geometry::RigidTransform::from_translation({20e-3, 0.0, 60e-3}));
  EXPECT_FALSE(swept_extent(tool, h, 43.84e-3, 0.01).touches);
}

TEST(CuttingZone, ZonesThatAreGivenOrServeEveryProtocolStayWhereTheyAre) {
  const effectors::Tool blade = effectors::build_tool(protocol_blade_at(12e-3));
  ZonePlacement p;
  dem::StalkSpec s = zoned_stalk();
  s.fine_zone_cutting_only = false;
  EXPECT_LT(place_cutting_zone(s, {blade}, 0.1, p).fine_centre, 0.0);
  EXPECT_FALSE(p.placed);
  s = zoned_stalk();
  s.fine_centre = 30e-3;
  EXPECT_EQ(place_cutting_zone(s, {blade}, 0.1, p).fine_centre, 30e-3);
  EXPECT_FALSE(p.placed);
  EXPECT_FALSE(place_cutting_zone(dem::StalkSpec{}, {blade}, 0.1, p).has_fine_zone());
  EXPECT_EQ(p.note, "no fine zone");
  // A fixed tool (an anvil) sweeps nothing: the zone stays at mid-length.
  effectors::ToolSpec fixed = protocol_blade_at(12e-3);
  fixed.kinematics = effectors::Kinematics(effectors::Motion::fixed(), fixed.kinematics.start());
  EXPECT_LT(place_cutting_zone(zoned_stalk(), {effectors::build_tool(fixed)}, 0.1, p).fine_centre, 0.0);
  EXPECT_FALSE(p.placed);
  EXPECT_NE(p.note.find("no moving tool"), std::string::npos) << p.note;
}

// Two blades (a scissor-like pair 2 mm apart) span one zone over both; a blade near the stalk's end gets its zone
// moved inward so that the zone and its grading stay on the stalk.
TEST(CuttingZone, TwoBladesShareOneZoneAndAZoneStaysOnTheStalk) {
  const double t = ShearRigSpec::default_blade().thickness;
  ZonePlacement p;
  const dem::StalkSpec two = place_cutting_zone(
      zoned_stalk(), {effectors::build_tool(protocol_blade_at(10e-3)), effectors::build_tool(protocol_blade_at(12e-3))},
      0.1, p);
  ASSERT_TRUE(p.placed);
  EXPECT_NEAR(two.fine_centre, 11e-3, 1e-12);
  EXPECT_NEAR(two.fine_width, 2e-3 + t + (1e-3 - t), 1e-12);
  const dem::StalkSpec end = place_cutting_zone(zoned_stalk(), {effectors::build_tool(protocol_blade_at(0.4e-3))}, 0.1, p);
  ASSERT_TRUE(p.placed);
  EXPECT_NEAR(end.fine_centre, 0.5e-3 + 0.5e-3, 1e-12);  // half the width plus the transition from x = 0
  EXPECT_NO_THROW(end.validate());
}

// A picking spec gets its zone placed the way run_picking places it; a design's [stalk] fine_zone_centre_mm keeps
// the zone where it says instead.
TEST(CuttingZone, PickingPlacesTheZoneAndADesignCanFixIt) {
  PickingSpec spec;
  spec.stalk = zoned_stalk();
  spec.tools = {protocol_blade_at(18e-3)};
  ZonePlacement p;
  const PickingSpec placed = with_cutting_zone_placed(spec, p);
  ASSERT_TRUE(p.placed) << p.note;
  EXPECT_NEAR(placed.stalk.fine_centre, 18e-3, 1e-12);
  EXPECT_LT(spec.stalk.fine_centre, 0.0);  // the given spec is left alone

  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "stalklab_cutting_zone_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "zoned.toml") << "[stalk]\npacking = \"random\"\n[fine_zone]\nparticle_radius_mm = 0.06\n"
                                       "width_mm = 1\ntransition_mm = 0.5\nprotocols = \"cutting\"\n";
  const std::string tool = "\n[[tools]]\nname = \"blade\"\n[tools.mesh]\ngenerator = \"shear_blade\"\n"
                           "[tools.world_from_tool]\ntranslation_mm = [18, 0, 3]\n[tools.motion]\ntype = \"linear\"\n"
                           "direction = [0, 0, -1]\nspeed_mm_per_s = 100\ndistance_mm = 8\n";
  const Design fixed = parse_design_toml("[design]\nname = \"d\"\n[stalk]\nfile = \"zoned.toml\"\nfine_zone_centre_mm = 25\n" + tool,
                                         "d.toml", dir);
  EXPECT_NEAR(fixed.spec.stalk.fine_centre, 25e-3, 1e-15);
  with_cutting_zone_placed(fixed.spec, p);
  EXPECT_FALSE(p.placed);
  try {
    parse_design_toml("[design]\nname = \"d\"\n[stalk]\nfine_zone_centre_mm = 25\n" + tool, "d.toml", dir);
    ADD_FAILURE() << "a zone centre for a stalk without a zone was accepted";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find("fine_zone_centre_mm"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace stalklab::lab
