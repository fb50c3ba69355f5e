// Shear protocol and severance detection.
#include <gtest/gtest.h>

#include <cstdio>

#include <cmath>

#include "dem/simulation.h"
#include "lab/shear_test.h"
#include "lab/severance.h"

namespace stalklab::lab {
namespace {

// Two bonded 3x3x3 blocks joined by bonds across x = 0 (a chain of particles 2r apart).
std::shared_ptr<const dem::Model> two_blocks() {
  dem::ModelBuilder b;
  const auto m = b.add_material({"stalk", 867.5, 3.25e8, 0.26});
  b.set_interaction(m, m, {0.5, 0.5, 0.0});
  const double r = 0.2e-3;
  for (int ix = -3; ix < 3; ++ix)
    for (int iy = 0; iy < 3; ++iy)
      for (int iz = 0; iz < 3; ++iz) b.add_particle({(ix + 0.5) * 2 * r, iy * 2 * r, iz * 2 * r}, r, m);
  b.bond_material(m, dem::BondParams{});
  return b.build();
}

TEST(Severance, SplitGraphCountsOnlyOnceThePiecesHaveMovedApart) {
  auto model = two_blocks();
  dem::Simulation sim(model, dem::SimulationSettings{});
  sim.initialize();
  Severance s = detect_severance(sim);
  EXPECT_EQ(s.pieces, 1);
  EXPECT_FALSE(s.severed());
  // Break every bond across x = 0: two pieces, still touching.
  for (int b = 0; b < model->n_bonds(); ++b) {
    const double xi = model->initial_position[model->bond_i[b]].x, xj = model->initial_position[model->bond_j[b]].x;
    if ((xi < 0) != (xj < 0)) sim.state().bond_broken[b] = 1;
  }
  s = detect_severance(sim);
  EXPECT_EQ(s.pieces, 2);
  EXPECT_TRUE(s.split);
  EXPECT_FALSE(s.apart);
  EXPECT_FALSE(s.severed());
  // Move the x > 0 piece away by a tenth of a radius: severed.
  for (int i = 0; i < model->n_particles(); ++i)
    if (sim.state().position[i].x > 0) sim.state().position[i].x += 0.02e-3;
  s = detect_severance(sim);
  EXPECT_TRUE(s.severed());
  EXPECT_EQ(s.piece_sizes, (std::vector<int>{27, 27}));
  // A single particle knocked loose is debris, not a piece.
  auto model2 = two_blocks();
  dem::Simulation sim2(model2, dem::SimulationSettings{});
  sim2.initialize();
  for (int b = 0; b < model2->n_bonds(); ++b)
    if (model2->bond_i[b] == 0 || model2->bond_j[b] == 0) sim2.state().bond_broken[b] = 1;
  sim2.state().position[0].x -= 0.1e-3;
  s = detect_severance(sim2);
  EXPECT_EQ(s.fragments, 2);
  EXPECT_EQ(s.pieces, 1);
  EXPECT_FALSE(s.severed());
}

// A small coarse stalk: fast enough for the suite.
ShearSpec small_spec() {
  ShearSpec s;
  s.stalk.length = 6e-3;
  s.stalk.particle_radius = 0.35e-3;
  s.blade_speed = 1.0;
  s.curve_points = 120;
  return s;
}

// Weak bonds: the blade cuts through and the pieces part; the calibrated bonds: the stalk is dented (squashed on
// the support) but stays one piece.
TEST(ShearTest, WeakStalkIsSeveredAndStrongStalkIsOnlyDented) {
  ShearSpec weak = small_spec();
  weak.stalk.bond.tensile_strength = 2e6;
  weak.stalk.bond.shear_strength = 2e6;
  const ShearResult cut = run_shear(weak);
  EXPECT_TRUE(cut.severed);
  EXPECT_GT(cut.broken_bonds, 0);
  EXPECT_GT(cut.travel_at_severance, 0.0);
  EXPECT_LE(cut.travel_at_severance, weak.stroke);
  EXPECT_GT(cut.crush_zone_width, 0.0);
  // the run ends stop_after_severance past severance (to within a sample), not at the end of the stroke
  ASSERT_LT(cut.travel_at_severance + weak.stop_after_severance, weak.stroke);
  const double sample = weak.stroke / weak.curve_points;
  EXPECT_GE(cut.travel_end, cut.travel_at_severance + weak.stop_after_severance - 1e-12);
  EXPECT_LE(cut.travel_end, cut.travel_at_severance + weak.stop_after_severance + 2.0 * sample);
  EXPECT_NEAR(cut.curve.back().travel, cut.travel_end, 1e-15);

  ShearSpec strong = small_spec();
  strong.stroke = 1.0e-3;  // a dent: the blade stops well inside the stalk
  const ShearResult dent = run_shear(strong);
  EXPECT_FALSE(dent.severed);
  EXPECT_EQ(dent.curve.back().pieces, 1);
  EXPECT_GT(dent.f_max, 0.0);
  const nlohmann::json j = dent.summary(strong);
  for (const char* key : {"F_max_N", "travel_at_F_max_m", "energy_J", "severed", "travel_at_severance_m",
                          "broken_bonds_by_mode", "particles", "steps", "wall_s", "kinetic_to_work_max",
                          "bond_utilisation_at_F_max"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["travel_at_severance_m"].is_null());
}

// A shaped stalk meets the blade at once: the blade starts at the highest point under it, not at the stalk's
// highest (t = 0.6 on 6 mm puts the thick end's top 0.55 mm above the mid-length's, more than the stroke here).
// The summary names the taper.
TEST(ShearTest, TaperedStalkMeetsTheBladeAtOnceAndItsSummaryNamesTheTaper) {
  ShearSpec s = small_spec();
  s.stalk.taper = 0.6;
  s.stroke = 0.4e-3;
  const ShearResult r = run_shear(s);
  double first_touch = -1.0;
  for (const ShearPoint& p : r.curve)
    if (p.force > 0.0) {
      first_touch = p.travel;
      break;
    }
  EXPECT_GE(first_touch, 0.0) << "the blade never touched the stalk";
  EXPECT_LT(first_touch, 0.05e-3);
  const nlohmann::json j = r.summary(s);
  EXPECT_EQ(j["stalk"]["model_extensions"], nlohmann::json::array({"taper"}));
  EXPECT_DOUBLE_EQ(j["stalk"]["taper"]["t"].get<double>(), 0.6);
  EXPECT_FALSE(run_shear(small_spec()).summary(small_spec())["stalk"].contains("model_extensions"));
}

// The cutting energy is the blade's work: the trapezoid integral of force over travel from the curve agrees with
// it (the curve is sampled, so within a few per cent).
TEST(ShearTest, EnergyIsTheIntegralOfForceOverTravel) {
  ShearSpec spec = small_spec();
  spec.stroke = 1.5e-3;
  spec.curve_points = 400;
  const ShearResult r = run_shear(spec);
  ASSERT_GT(r.energy, 0.0);
  // The work is summed by the engine from the blade's power at every step (Simulation::mesh_work); the curve's
  // interval means (every step's reaction averaged between two points) times the travel between them is the same
  // sum taken independently, exact where the speed is constant and off only in the ramp's first 0.2 mm, where the
  // blade has barely touched (measured: 3e-6 relative; bound 0.1 %). The single-step samples' trapezoid is noisier
  // (measured +0.04 %; bound 1 %).
  double means = 0.0, trapezoid = 0.0, previous = 0.0;
  for (std::size_t k = 0; k < r.curve.size(); ++k) {
    means += r.curve[k].force_mean * (r.curve[k].travel - previous);
    if (k > 0) trapezoid += 0.5 * (r.curve[k].force + r.curve[k - 1].force) * (r.curve[k].travel - previous);
    previous = r.curve[k].travel;
  }
  std::printf("blade work %.6g J; interval means %.6g J (%+.3f %%), trapezoid %.6g J (%+.2f %%)\n", r.energy, means,
              100.0 * (means / r.energy - 1.0), trapezoid, 100.0 * (trapezoid / r.energy - 1.0));
  EXPECT_NEAR(means / r.energy, 1.0, 1e-3);
  EXPECT_NEAR(trapezoid / r.energy, 1.0, 0.01);
  // The work at the last point is the same engine sum.
  EXPECT_NEAR(r.curve.back().work / r.energy, 1.0, 1e-9);
}

TEST(ShearTest, CrushZoneWidthIsTheMiddleNinetyPercentSpread) {
  std::vector<dem::BreakEvent> breaks(101);
  for (int k = 0; k <= 100; ++k) breaks[k].position.x = 1e-5 * k;
  EXPECT_NEAR(crush_zone_width(breaks), 0.9e-3, 1e-12);
  EXPECT_EQ(crush_zone_width({}), 0.0);
}

// Selective mass scaling (StalkSpec::fine_mass_scaling) is legitimate only where it changes nothing: on a small
// stalk with a fine zone (r 0.35 mm, zone 0.2 mm: lambda 0.57, the zone's density up to x3.06), the full scaling
// cuts the steps by 1/lambda (~1.75x fewer) and the blade's F_max stays within 2 % of the unscaled run. Measured:
// 6.548 N unscaled, 6.557 N at half the scaling, 6.547 N at full scaling (the raw single-step peaks, 7.10, 7.69
// and 7.55 N, scatter by 8 %: the filter is what makes the comparison meaningful).
TEST(ShearTest, FineZoneMassScalingKeepsTheBladeForce) {
  ShearSpec spec;
  spec.stalk.length = 8e-3;
  spec.stalk.particle_radius = 0.35e-3;
  spec.stalk.bond.radius = 0.3e-3;
  spec.stalk.packing = dem::Packing::kRandomDense;
  spec.stalk.fine_radius = 0.2e-3;
  spec.stalk.fine_width = 2e-3;
  spec.stalk.fine_transition = 0.5e-3;
  spec.blade_speed = 0.1;
  const ShearResult plain = run_shear(spec);
  spec.stalk.fine_mass_scaling = 1.0;
  const ShearResult scaled = run_shear(spec);
  std::printf("F_max %.3f N unscaled (%lld steps), %.3f N with full mass scaling (%lld steps); raw peaks %.3f, %.3f N\n",
              plain.f_max, static_cast<long long>(plain.steps), scaled.f_max, static_cast<long long>(scaled.steps),
              plain.f_max_raw, scaled.f_max_raw);
  EXPECT_TRUE(plain.severed);
  EXPECT_TRUE(scaled.severed);
  EXPECT_LT(static_cast<double>(scaled.steps), 0.7 * static_cast<double>(plain.steps));
  EXPECT_NEAR(scaled.f_max / plain.f_max, 1.0, 0.02);
  EXPECT_LT(plain.kinetic_to_work_max, kQuasiStaticBound);
  const nlohmann::json j = scaled.summary(spec);
  EXPECT_EQ(j["fine_mass_scaling"], 1.0);
  EXPECT_NEAR(j["stalk"]["fine_zone"]["max_mass_factor"].get<double>(), 1.0 / (0.2 * 0.2 / (0.35 * 0.35)), 1e-9);
  EXPECT_EQ(j["peak"], "filtered");
  EXPECT_GE(j["F_max_raw_N"].get<double>(), 0.0);
}

TEST(ShearTest, BadSpecNamesTheKey) {
  ShearSpec s = small_spec();
  s.rig.slot = 0.1e-3;
  try {
    run_shear(s);
    FAIL() << "accepted a slot narrower than the blade";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("shear.slot"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stalklab::lab
