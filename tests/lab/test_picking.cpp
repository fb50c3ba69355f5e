// The picking pose (lab/picking.h) and design files (lab/design_file.h): severance on a stalk cut through vs one
// only dented, the energy metric, the force-limited grip, fruit held vs dropped, malformed files named by key,
// the bundled designs and the command-line overrides.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "lab/design_file.h"
#include "lab/picking.h"
#include "common/units.h"

namespace stalklab::lab {
namespace {

// A short coarse stalk (16 mm, r 0.4 mm: a few hundred particles) with a blade at x = 10 mm coming down onto an
// anvil; `blade_distance_mm` sets how far the blade goes (edge 0.2 mm above the stalk at the start).
std::string small_design(double blade_distance_mm, bool gripper, bool anvil = true) {
  std::string s = R"(
[design]
name = "small"
[stalk]
length_mm = 16
particle_radius_mm = 0.4
seed = 3
[scenario]
max_time_ms = 14
observe_after_severance_ms = 3
[fruit]
mass_g = 100
semi_axes_mm = [30, 24, 24]
)";
  if (gripper)
    s += R"(
[gripper]
centre_mm = [4, 0, 0]
closing_axis = [0, 1, 0]
pad_mm = [5, 3, 8]
opening_mm = 4.08
close_speed_mm_per_s = 100
force_N = 4
material = "pla"
[gripper.stalk_contact]
restitution = 0.3
static_friction = 0.6
rolling_friction = 0.05
)";
  s += R"(
[[tools]]
name = "blade"
material = "steel"
[tools.mesh]
generator = "straight_blade"
width_mm = 10
height_mm = 8
thickness_mm = 0.5
wedge_angle_deg = 20
[tools.world_from_tool]
translation_mm = [10, 0, 2.04]
[tools.motion]
type = "linear"
direction = [0, 0, -1]
speed_mm_per_s = 400
acceleration_mm_per_s2 = inf
delay = 0.003
distance_mm = )" + std::to_string(blade_distance_mm) + "\n";
  if (anvil)
    s += R"(
[[tools]]
name = "anvil"
material = "steel"
[tools.mesh]
generator = "anvil"
length_mm = 6
width_mm = 12
thickness_mm = 3
top_z_mm = -1.84
[tools.world_from_tool]
translation_mm = [10, 0, 0]
)";
  return s;
}

Design parse(const std::string& text) { return parse_design_toml(text, "small.toml", "."); }

// The cut-through run with the gripper, shared by the tests that look at it, and beside it the blade's work taken
// apart from the engine's sum: after every step, the particles' force on the blade (mesh body 0: the first tool)
// along its direction of motion (-z) times its travel over the step, summed; the same with the force's magnitude;
// and the engine's own running work of body 0, which identifies the body.
struct CutRun {
  PickingResult result;
  std::vector<double> time, work_from_reaction, magnitude, engine_work;  // [s], [J], [J], [J] after every step
};
const CutRun& cut_run() {
  static const CutRun run = [] {
    CutRun c;
    double travel = 0.0, work = 0.0, mag = 0.0;
    PickingObserver observer;
    observer.step = [&](const dem::Simulation& sim, const PickingStepInfo& info, bool) {
      const double ds = info.travel - travel;
      travel = info.travel;
      work += -sim.mesh_force(0).z * -ds;  // on the particles: -F; the blade moves along -z
      mag += norm(sim.mesh_force(0)) * ds;
      c.time.push_back(info.time);
      c.work_from_reaction.push_back(work);
      c.magnitude.push_back(mag);
      c.engine_work.push_back(sim.mesh_work(0));
    };
    c.result = run_picking(parse(small_design(3.88, true)).spec, observer);
    return c;
  }();
  return run;
}
const PickingResult& cut_with_gripper() { return cut_run().result; }

TEST(Picking, AStalkCutThroughIsSeveredAndOneOnlyDentedIsNot) {
  const PickingResult& cut = cut_with_gripper();
  EXPECT_TRUE(cut.severed);
  EXPECT_GT(cut.broken_bonds, 10);
  EXPECT_GT(cut.time_at_severance, 3e-3);  // not before the blade moved
  EXPECT_GT(cut.travel_at_severance, 0.2e-3);
  EXPECT_LE(cut.travel_at_severance, 3.88e-3 + 1e-9);
  EXPECT_GT(cut.peak_force, 0.5);
  // Dented: the blade stops 0.4 mm into the stalk.
  const PickingResult dent = run_picking(parse(small_design(0.6, true)).spec);
  EXPECT_FALSE(dent.severed);
  EXPECT_LT(dent.time_at_severance, 0.0);
  EXPECT_FALSE(dent.fruit_held.has_value());  // held or dropped is judged after a cut only
  EXPECT_GT(dent.peak_force, 0.0);
  EXPECT_LT(dent.energy, cut.energy);
}

TEST(Picking, GripHoldsAtItsForceLimitAndTheFruitIsHeldOrDropped) {
  const PickingResult& held = cut_with_gripper();
  ASSERT_TRUE(held.severed);
  ASSERT_GE(held.grip_hold_time, 0.0);
  EXPECT_NEAR(held.grip_force_mean / 4.0, 1.0, 0.05);  // within 5 % of the limit over the whole hold
  ASSERT_TRUE(held.fruit_held.has_value());
  EXPECT_TRUE(*held.fruit_held) << "late support " << held.fruit_support_late_max << " N";
  const PickingResult dropped = run_picking(parse(small_design(3.88, false)).spec);
  ASSERT_TRUE(dropped.severed);
  ASSERT_TRUE(dropped.fruit_held.has_value());
  EXPECT_FALSE(*dropped.fruit_held) << "late support " << dropped.fruit_support_late_max << " N";
  EXPECT_LT(dropped.fruit_support_mean, 0.25 * dropped.fruit_weight);
  EXPECT_LT(dropped.fruit_support_late_max, 0.25 * dropped.fruit_weight);
  // In free fall the fruit falls g T^2 / 2 over the window (its loose piece of stalk falls with it).
  const double T = dropped.observed_after_severance;
  EXPECT_GT(dropped.fruit_fall, 0.5 * 0.5 * 9.81 * T * T);
}

// The energy metric is the engine's per-step tool work (checked against F v t on a prescribed-force case in
// tests/effectors/test_tool_in_engine.cpp); here: it is the moving tools' work, the fixed anvil's is zero.
// A gripper closing on the fruit itself (Bullet soft contact between the pads and the ellipsoid): the loop holds
// the mean grip force within 5 % of its set point, the bound the grip on the stalk meets, and the fruit is held.
// The fruit's force on the pads is a mean over each 10 us Bullet step from a contact whose damping answers the pad
// speed at once; it has a filter of its own resolved by that step (effectors/gripper.h, "Extra reaction"), and the
// contact's spring acts in Bullet's velocity solve (effectors/fruit.h). Before, the pads struck the fruit in
// single-step pulses, the speed-clamped loop held the force's median at the set point and its mean sat 11-14 %
// above it (+11.3 % with the scalar bond law, +13.6 % on an AVX-512 build); now the force stays within 1 % of it.
TEST(Picking, AGripperOnTheFruitHoldsItThroughBulletContact) {
  std::string text = small_design(3.88, false);
  text.replace(text.find("[[tools]]"), 0, R"([gripper]
centre_mm = [-30.4, 0, 0]
closing_axis = [0, 1, 0]
pad_mm = [20, 3, 20]
opening_mm = 50
close_speed_mm_per_s = 200
force_N = 5
material = "pla"
grips_fruit = true
drive = "mirrored"

)");
  text.replace(text.find("delay = 0.003"), 13, "delay = 0.006");
  text.replace(text.find("max_time_ms = 14"), 16, "max_time_ms = 16");
  const PickingResult r = run_picking(parse(text).spec);
  ASSERT_GE(r.grip_hold_time, 0.0) << "the pads never reached the set force on the fruit";
  EXPECT_GT(r.grip_hold_time, 4.5e-3);  // 1 mm to the fruit's surface at 0.2 m/s per pad
  EXPECT_NEAR(r.grip_force_mean / 5.0, 1.0, 0.05);
  ASSERT_TRUE(r.severed);
  ASSERT_TRUE(r.fruit_held.has_value());
  EXPECT_TRUE(*r.fruit_held) << "late support " << r.fruit_support_late_max << " N";
}

TEST(Picking, EnergyIsTheMovingToolsWorkAndSummaryKeysCarryUnits) {
  const PickingSpec spec = parse(small_design(3.88, true)).spec;
  const PickingResult& r = cut_with_gripper();
  ASSERT_GT(r.curve.size(), 50u);
  ASSERT_TRUE(r.severed);
  // The cutting energy is the work up to severance: the sample at severance holds it; the whole run's is more.
  bool found = false;
  for (const auto& p : r.curve)
    if (p.time == r.time_at_severance) {
      EXPECT_DOUBLE_EQ(p.work, r.energy);
      found = true;
    }
  EXPECT_TRUE(found);
  EXPECT_GT(r.energy, 0.0);
  // Independently of the engine's sum (Simulation::mesh_work, the power at every step): the force on the blade
  // along its motion times its travel, summed over the steps up to severance (cut_run), is the same work to
  // rounding (measured: 6e-14 relative; bound 1e-9, a sum of ~1e5 terms). A factor, a sign or a lost step fails.
  const CutRun& run = cut_run();
  std::size_t at = 0;
  while (at + 1 < run.time.size() && run.time[at] < r.time_at_severance) ++at;
  ASSERT_DOUBLE_EQ(run.time[at], r.time_at_severance);
  EXPECT_DOUBLE_EQ(run.engine_work[at], r.energy);  // body 0 is the blade
  EXPECT_NEAR(run.work_from_reaction[at] / r.energy, 1.0, 1e-9);
  // The series' cut force is the reaction's magnitude, so its trapezoid over the travel bounds the work from above:
  // measured +16.5 %, the reaction's lateral part (the blade's wedge faces and the stalk hanging under the fruit
  // along x push it sideways). The same magnitude summed at every step gives +16.3 %: the series' single-step
  // samples (one every 14 um of travel) integrate it to 0.12 % (bound 1 %).
  double trapezoid = 0.0;
  for (std::size_t k = 1; k < r.curve.size() && r.curve[k].time <= r.time_at_severance; ++k)
    trapezoid += 0.5 * (r.curve[k].cut_force + r.curve[k - 1].cut_force) * (r.curve[k].travel - r.curve[k - 1].travel);
  std::printf("blade work %.6g J; force x travel %+.1e; trapezoid of |F| over travel %+.2f %%, per step %+.2f %%\n",
              r.energy, run.work_from_reaction[at] / r.energy - 1.0, 100.0 * (trapezoid / r.energy - 1.0),
              100.0 * (run.magnitude[at] / r.energy - 1.0));
  EXPECT_GT(trapezoid, r.energy);
  EXPECT_NEAR(trapezoid / run.magnitude[at], 1.0, 0.01);
  EXPECT_GE(r.tool_work_total, r.energy);
  EXPECT_NEAR(r.curve.back().work, r.tool_work_total, 1e-12 + 1e-9 * r.tool_work_total);
  EXPECT_DOUBLE_EQ(r.tool_work_total, r.tools[0].work);  // the anvil does not move and does no work
  EXPECT_EQ(r.tools[1].work, 0.0);
  // The peak cutting force is that of the cut: no sample up to severance exceeds it, one reaches it.
  double peak = 0.0;
  for (const auto& p : r.curve)
    if (p.time <= r.time_at_severance) peak = std::max(peak, p.cut_force);
  EXPECT_DOUBLE_EQ(peak, r.peak_force);
  const nlohmann::json j = r.summary(spec);
  for (const char* k : {"peak_cutting_force_N", "travel_at_peak_force_m", "cutting_energy_J", "severed",
                        "time_at_severance_s", "travel_at_severance_m", "broken_bonds_by_mode", "crush_zone_width_m",
                        "peak_tool_torque_N_m", "peak_fruit_end_force_N", "peak_vine_end_force_N", "grip_force_mean_N",
                        "grip_slip_max_m", "fruit_held"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["peak_tool_torque_N_m"].is_null());  // no rotary tool
  const std::string csv = r.series_csv();
  EXPECT_EQ(csv.rfind("time_s,travel_m,cut_force_N,", 0), 0u);
}

// Until settle_time the fruit's weight is a load on the end particles ramped up over the first two thirds of it
// (lab/picking.h), and the fruit-end force reads that load: 0 at t = 0, m g from two thirds of settle_time on.
TEST(Picking, TheSettlingLoadRampsToTheFruitsWeightOverTwoThirdsOfTheSettleTime) {
  PickingSpec spec = parse(small_design(3.88, false)).spec;
  ASSERT_GT(spec.settle_time, 0.0);
  spec.max_time = spec.settle_time + 0.5e-3;  // the settling and the fruit's placement; the blade starts at 3 ms
  const PickingResult r = run_picking(spec);
  const double w = r.fruit_weight, ramp_end = 2.0 / 3.0 * spec.settle_time;
  EXPECT_DOUBLE_EQ(w, spec.fruit.mass * spec.gravity);
  int rising = 0, full = 0;
  for (const auto& p : r.curve) {
    if (p.time > spec.settle_time) break;  // the fruit body is placed by the first step from settle_time on
    EXPECT_NEAR(p.fruit_force, w * std::min(1.0, p.time / ramp_end), 1e-12 * w) << "t = " << p.time;
    if (p.time < ramp_end) ++rising;
    else ++full;
  }
  EXPECT_EQ(r.curve.front().fruit_force, 0.0);
  EXPECT_GT(rising, 2);
  EXPECT_GT(full, 0);
}

TEST(Picking, ResultsDoNotDependOnTheThreadCount) {
  PickingSpec spec = parse(small_design(1.5, true, false)).spec;
  spec.max_time = 8e-3;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const PickingResult a = run_picking(spec);
  omp_set_num_threads(2);
  const PickingResult b = run_picking(spec);
  omp_set_num_threads(saved);
  ASSERT_EQ(a.curve.size(), b.curve.size());
  for (std::size_t i = 0; i < a.curve.size(); ++i) {
    EXPECT_EQ(a.curve[i].cut_force, b.curve[i].cut_force);
    EXPECT_EQ(a.curve[i].grip_force, b.curve[i].grip_force);
    EXPECT_EQ(a.curve[i].fruit_drop, b.curve[i].fruit_drop);
  }
}

void expect_error(const std::string& text, const std::string& needle) {
  try {
    (void)parse(text);
    ADD_FAILURE() << "no error; expected one containing '" << needle << "'";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(DesignFile, MalformedFilesAreRejectedNamingFileAndKey) {
  const std::string ok = small_design(3.88, true);
  EXPECT_NO_THROW((void)parse(ok));
  expect_error(ok + "\n[extra]\nx = 1\n", "small.toml:extra: unknown key 'extra'");
  expect_error("[design]\nname = \"x\"\n", "small.toml:tools: expected one or more [[tools]]");
  std::string bad = ok;
  bad.replace(bad.find("force_N = 4"), 11, "force_N = -1");
  expect_error(bad, "small.toml:gripper.force_N: -1 is out of range");
  bad = ok;
  bad.replace(bad.find("mass_g = 100"), 12, "mass_kg = 1");
  expect_error(bad, "small.toml:fruit.mass_kg: unknown key 'mass_kg'");
  bad = ok;
  bad.replace(bad.find("seed = 3"), 8, "seeds = 3");
  expect_error(bad, "small.toml:stalk.seeds");
  bad = ok;
  bad.replace(bad.find("generator = \"anvil\""), 19, "generator = \"anvill\"");
  expect_error(bad, "small.toml:tools[1].mesh.generator");
  bad = ok;
  bad.replace(bad.find("semi_axes_mm = [30, 24, 24]"), 27, "semi_axes_mm = [30, 24]");
  expect_error(bad, "small.toml:fruit.semi_axes_mm: expected an array of three numbers");
  expect_error("[design\n", "small.toml:1:");
  // Only fixed tools: nothing cuts.
  bad = ok;
  const auto m0 = bad.find("[tools.motion]"), m1 = bad.find("\n", bad.find("distance_mm"));
  bad.erase(m0, m1 - m0);
  expect_error(bad, "no moving tool");
}

TEST(DesignFile, TheBundledDesignsLoadAndTheOverridesApply) {
  const auto files = bundled_designs();
  ASSERT_GE(files.size(), 6u);
  bool scissors = false;
  for (const auto& f : files) {
    const Design d = load_design_toml(f);
    EXPECT_FALSE(d.spec.name.empty());
    EXPECT_FALSE(d.spec.description.empty()) << f;
    if (d.spec.name != "scissors") continue;
    scissors = true;
    // A wedge override reaches both blades of the pair; a sliding angle has nothing to apply to.
    Design w = d;
    DesignOverrides o;
    o.wedge_angle = units::radians(40.0);
    apply_overrides(w, o);
    for (const auto& t : w.spec.tools) {
      const auto& gen = std::get<effectors::MeshGenerator>(t.mesh);
      EXPECT_NEAR(std::get<effectors::ScissorBladeParams>(gen).wedge_angle, o.wedge_angle.value(), 1e-15);
    }
    DesignOverrides s;
    s.sliding_angle = 0.5;
    Design x = d;
    EXPECT_THROW(apply_overrides(x, s), DesignError);
    // Blade speed: the lead cutter's travel rate at the stalk becomes the one asked for.
    Design v = d;
    DesignOverrides sp;
    sp.blade_speed = 0.1;
    apply_overrides(v, sp);
    const double t_mid = 0.003 + 0.5 * (v.spec.tools[0].kinematics.end_time() - 0.003);
    const double h = 1e-6;
    const double rate = (lead_travel(v.spec, t_mid + h) - lead_travel(v.spec, t_mid - h)) / (2 * h);
    EXPECT_NEAR(rate, 0.1, 0.002);
    EXPECT_NEAR(v.spec.max_time, d.spec.max_time * 2.0, 0.1 * d.spec.max_time);  // 200 -> 100 mm/s
    // The stalk's model extensions land in the stalk; a bad one is refused with the design named.
    Design e = d;
    DesignOverrides ext;
    ext.taper = 0.1;
    ext.ovality = 0.05;
    ext.weibull_modulus = 6.0;
    ext.weibull_seed = 9;
    apply_overrides(e, ext);
    EXPECT_EQ(e.spec.stalk.taper, 0.1);
    EXPECT_EQ(e.spec.stalk.ovality, 0.05);
    EXPECT_EQ(e.spec.stalk.strength_weibull_modulus, 6.0);
    EXPECT_EQ(e.spec.stalk.strength_weibull_seed, 9u);
    Design bad = d;
    DesignOverrides oval;
    oval.ovality = 0.7;
    try {
      apply_overrides(bad, oval);
      ADD_FAILURE() << "ovality 0.7 accepted";
    } catch (const DesignError& err) {
      EXPECT_NE(std::string(err.what()).find("stalk.ovality"), std::string::npos) << err.what();
    }
  }
  EXPECT_TRUE(scissors);
}

TEST(DesignFile, CoarsenedStalkKeepsTheBondToParticleRatio) {
  dem::StalkSpec s;
  s.particle_radius = 0.2e-3;
  s.bond.radius = 0.18e-3;
  s.bond.normal_stiffness = 3e11;
  const dem::StalkSpec c = coarsened_stalk(s, 0.4e-3);
  EXPECT_DOUBLE_EQ(c.bond.radius / c.particle_radius, s.bond.radius / s.particle_radius);
  // Continuum modulus ~ k_n R_B^2 / r and strength ~ sigma_max R_B^2 / r^2 stay as they were.
  EXPECT_NEAR(c.bond.normal_stiffness * c.bond.radius * c.bond.radius / c.particle_radius,
              s.bond.normal_stiffness * s.bond.radius * s.bond.radius / s.particle_radius, 1e-6 * 3e11 * 0.18e-3);
  EXPECT_EQ(c.bond.tensile_strength, s.bond.tensile_strength);
}

}  // namespace
}  // namespace stalklab::lab
