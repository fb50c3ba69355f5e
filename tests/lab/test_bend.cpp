// Smoke tests of the three-point bending protocol (the full default run is the main job, not a test).
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include <cmath>
#include <cstdio>

#include "dem/constants.h"
#include "lab/bend_test.h"
#include "lab/loading.h"

namespace stalklab::lab {
namespace {

BendSpec small_spec() {
  BendSpec s;
  s.stalk.length = 14e-3;
  s.rig.span = 10e-3;
  s.stroke = 0.3e-3;
  s.ramp = 0.05e-3;
  s.probe_speed = 0.5;
  s.curve_points = 50;
  return s;
}

TEST(BendTest, ShortStalkGivesAConsistentSummary) {
  const BendSpec spec = small_spec();
  int calls = 0;
  const BendResult r = run_bend(spec, [&](double f, const BendResult&) {
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
    ++calls;
  });
  EXPECT_GT(calls, 10);
  ASSERT_GE(r.curve.size(), 40u);
  EXPECT_GT(r.f_max, 0.0);
  // eq. (9) of the paper
  EXPECT_DOUBLE_EQ(r.sigma_c, 8.0 * r.f_max * spec.rig.span / (dem::kPi * std::pow(spec.stalk.diameter, 3)));
  EXPECT_NEAR(r.curve.back().deflection, spec.stroke, 0.01 * spec.stroke);
  EXPECT_FALSE(r.stopped_at_failure);  // nothing failed: the whole stroke
  EXPECT_DOUBLE_EQ(r.travel_end, r.curve.back().deflection);
  // The force grows with deflection in the elastic range.
  EXPECT_GT(r.curve.back().force, r.curve[r.curve.size() / 2].force);
  EXPECT_LT(r.kinetic_to_work_max, 1.0);
  // The probe's work (the engine's sum of its power at every step, Simulation::mesh_work) against the curve taken
  // independently: the interval means (every step's reaction averaged between two samples) times the travel between
  // them (measured +0.045 %, +0.056 % over the constant-speed part past 0.1 mm: of the order of one step's work at
  // the end, F v dt = 0.073 % of W, as the two sums take the force a step apart; bound 0.2 %), and the single-step
  // samples' trapezoid (measured +0.16 %; bound 1 %). A factor 2 in the work, or a sign, fails.
  double means = 0.0, trapezoid = 0.0, previous = 0.0;
  for (std::size_t k = 0; k < r.curve.size(); ++k) {
    means += r.curve[k].force_mean * (r.curve[k].deflection - previous);
    if (k > 0) trapezoid += 0.5 * (r.curve[k].force + r.curve[k - 1].force) * (r.curve[k].deflection - previous);
    previous = r.curve[k].deflection;
  }
  std::printf("probe work %.6g J; interval means %.6g J (%+.3f %%), trapezoid %.6g J (%+.2f %%)\n", r.curve.back().work,
              means, 100.0 * (means / r.curve.back().work - 1.0), trapezoid,
              100.0 * (trapezoid / r.curve.back().work - 1.0));
  EXPECT_NEAR(means / r.curve.back().work, 1.0, 2e-3);
  EXPECT_NEAR(trapezoid / r.curve.back().work, 1.0, 0.01);
  const nlohmann::json j = r.summary(spec);
  for (const char* key : {"F_max_N", "sigma_c_Pa", "particles", "bonds", "steps", "dt_s", "wall_s",
                          "kinetic_to_work_max", "broken_bonds", "probe_speed_m_per_s", "density_scale",
                          "kinetic_to_work_to_peak_max", "quasi_static"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["particles"].get<int>(), r.particles);
  EXPECT_DOUBLE_EQ(j["particle_steps"].get<double>(), static_cast<double>(r.particles) * static_cast<double>(r.steps));
  // The headline is the filtered peak; the raw one is the largest sample, and --raw-peak swaps them.
  double largest = 0.0;
  for (const CurvePoint& p : r.curve) largest = std::max(largest, p.force);
  EXPECT_DOUBLE_EQ(r.f_max_raw, largest);
  EXPECT_DOUBLE_EQ(r.f_max, r.filtered.force);
  EXPECT_EQ(j["peak"], "filtered");
  BendSpec raw = spec;
  raw.raw_peak = true;
  const BendResult rr = run_bend(raw);
  EXPECT_DOUBLE_EQ(rr.f_max, r.f_max_raw);  // the same run otherwise (deterministic)
  EXPECT_DOUBLE_EQ(rr.filtered.force, r.filtered.force);
}

// Quasi-static is decided up to the peak (lab/loading.h kQuasiStaticBound): the fragments' motion after it is
// reported beside it (the whole run's maximum) but does not decide. Ratios past 10 % of the stroke only.
TEST(BendTest, QuasiStaticIsDecidedUpToThePeak) {
  const double stroke = 1.0;
  auto point = [](double travel, double kinetic, double work) {
    CurvePoint p;
    p.deflection = travel;
    p.kinetic = kinetic;
    p.work = work;
    return p;
  };
  auto travel = [](const CurvePoint& p) { return p.deflection; };
  // Before 10 %: ignored (0.9); loading: 0.02 and 0.04; after the peak at 0.5: 0.3.
  const std::vector<CurvePoint> curve = {point(0.05, 0.9, 1.0), point(0.2, 0.02, 1.0), point(0.5, 0.08, 2.0),
                                         point(0.7, 0.9, 3.0)};
  const KineticToWork k = kinetic_to_work(curve, stroke, 0.5, travel);
  EXPECT_DOUBLE_EQ(k.to_peak_max, 0.04);
  EXPECT_DOUBLE_EQ(k.max, 0.3);
  EXPECT_TRUE(k.quasi_static());
  // The same curve with its peak at the last point: the 0.3 now lies in the loading.
  const KineticToWork late = kinetic_to_work(curve, stroke, 0.7, travel);
  EXPECT_DOUBLE_EQ(late.to_peak_max, 0.3);
  EXPECT_FALSE(late.quasi_static());
  // Exactly at the bound counts as quasi-static.
  const KineticToWork at = kinetic_to_work(std::vector<CurvePoint>{point(0.5, kQuasiStaticBound, 1.0)}, stroke, 1.0,
                                           travel);
  EXPECT_TRUE(at.quasi_static());
}

// Restitution 1 at every contact leaves no contact dashpot: every pair's damping coefficient is zero.
TEST(BendTest, ElasticContactsHaveNoDashpots) {
  const dem::StalkModel elastic = dem::build_stalk(with_elastic_contacts(small_spec().stalk));
  const dem::StalkModel plain = dem::build_stalk(small_spec().stalk);
  for (const auto& c : elastic.model->pair) EXPECT_EQ(c.damping, 0.0);
  int damped = 0;
  for (const auto& c : plain.model->pair) damped += c.damping != 0.0;
  EXPECT_GT(damped, 0);
}

// A stalk that fails ends its run once the force has stayed below half its peak for stop_after_failure of travel,
// and that run is the full-stroke run up to there: the same curve samples, the same peak. On this stalk the
// folded halves never carry the intact stalk's peak again, so the whole stroke gives the same F_max.
TEST(BendTest, StopAfterFailureKeepsTheFullStrokePeak) {
  BendSpec spec = small_spec();
  spec.stalk.particle_radius = 0.3e-3;
  spec.stalk.bond.radius = 0.27e-3;
  spec.stalk.bond.tensile_strength = 4e6;
  spec.stalk.bond.shear_strength = 1e6;
  spec.stroke = 1e-3;
  spec.curve_points = 100;
  spec.stop_after_failure = 0.2e-3;
  const BendResult stopped = run_bend(spec);
  spec.stop_after_failure = -1.0;
  const BendResult full = run_bend(spec);
  ASSERT_GT(full.broken_bonds, 10) << "the stalk must fail for this test to mean anything";
  EXPECT_FALSE(full.stopped_at_failure);
  EXPECT_TRUE(stopped.stopped_at_failure);
  std::printf("peak %.3f N at %.3f mm; stopped at %.3f mm of %.1f mm\n", full.f_max, full.deflection_at_f_max * 1e3,
              stopped.travel_end * 1e3, spec.stroke * 1e3);
  EXPECT_LT(stopped.travel_end, 0.8 * spec.stroke);
  EXPECT_GE(stopped.travel_end, stopped.deflection_at_f_max + 0.2e-3);
  EXPECT_LT(stopped.steps, full.steps);
  EXPECT_EQ(stopped.f_max, full.f_max);
  EXPECT_EQ(stopped.deflection_at_f_max, full.deflection_at_f_max);
  ASSERT_LE(stopped.curve.size(), full.curve.size());
  for (std::size_t i = 0; i < stopped.curve.size(); ++i) ASSERT_EQ(stopped.curve[i].force, full.curve[i].force) << i;
  // Every sample over the last 0.2 mm is below half the peak; bonds had broken.
  for (const CurvePoint& p : stopped.curve) {
    if (p.deflection > stopped.travel_end - 0.2e-3 + 1e-12) {
      EXPECT_LT(p.force, 0.5 * stopped.f_max) << p.deflection;
    }
  }
  const nlohmann::json j = stopped.summary(spec);
  EXPECT_TRUE(j["stopped_at_failure"].get<bool>());
  EXPECT_DOUBLE_EQ(j["travel_end_m"].get<double>(), stopped.travel_end);
  EXPECT_TRUE(full.summary(spec)["stop_after_failure_m"].is_null());
}

// The elastic slope of the small-deflection curve matches a simply supported Euler–Bernoulli beam within the
// spread the stalk's discreteness and the contact indentation allow (a loose sanity band, not a calibration).
TEST(BendTest, ElasticSlopeIsThatOfTheBondedBeamOrder) {
  const BendSpec spec = small_spec();
  const BendResult r = run_bend(spec);
  const CurvePoint& a = r.curve[r.curve.size() / 2];
  const CurvePoint& b = r.curve.back();
  const double slope = (b.force - a.force) / (b.deflection - a.deflection);
  EXPECT_GT(slope, 100.0);   // N/m
  EXPECT_LT(slope, 1e6);
}

// The fine zone keeps the modulus (dem::ModelBuilder::set_bond_scale): a stalk packed 0.7 times finer over the
// middle 4 mm of a 10 mm span bends like the uniform stalk. That middle carries 78 % of the beam's compliance
// (the integral of M^2 over |x| < 0.2 L3 under a central load), so bonds that kept k_n and k_t would soften it by
// about a quarter (the zone's modulus would fall to 0.7 E). The tolerance, 12 %, is the packing scatter: two
// packings of the zone gave +9 % and -1.5 %.
TEST(BendTest, FineZoneKeepsTheElasticSlope) {
  BendSpec spec = small_spec();
  spec.stalk.packing = dem::Packing::kRandomDense;
  spec.stalk.bond.radius = 0.18e-3;
  auto slope = [](const BendResult& r) {
    const CurvePoint& a = r.curve[r.curve.size() / 2];
    const CurvePoint& b = r.curve.back();
    return (b.force - a.force) / (b.deflection - a.deflection);
  };
  const BendResult uniform = run_bend(spec);
  spec.stalk.fine_radius = 0.14e-3;
  spec.stalk.fine_width = 4e-3;
  spec.stalk.fine_transition = 0.0;  // a sharp zone: exactly the middle 4 mm
  const BendResult fine = run_bend(spec);
  EXPECT_GT(fine.particles, uniform.particles + 500);
  EXPECT_LT(fine.broken_bonds, fine.bonds / 200);  // elastic: a few bonds at the probe at most
  std::printf("elastic slope: uniform %.1f N/mm, with the fine zone %.1f N/mm\n", slope(uniform) * 1e-3,
              slope(fine) * 1e-3);
  EXPECT_NEAR(slope(fine) / slope(uniform), 1.0, 0.12);
}

// The mesh rig (triangulated cylinders and a round-nosed probe mesh) and the analytic-wall rig load the stalk
// alike: the force-deflection curves agree within 2 % (issue acceptance: F_max within 2 %).
TEST(BendTest, MeshRigAgreesWithTheAnalyticRig) {
  BendSpec spec = small_spec();
  spec.geometry = RigGeometry::kWalls;
  const BendResult walls = run_bend(spec);
  spec.geometry = RigGeometry::kMesh;
  const BendResult mesh = run_bend(spec);
  ASSERT_EQ(walls.curve.size(), mesh.curve.size());
  EXPECT_NEAR(mesh.f_max / walls.f_max, 1.0, 0.02);
  const std::size_t half = walls.curve.size() / 2;
  EXPECT_NEAR(mesh.curve[half].force / walls.curve[half].force, 1.0, 0.02);
  EXPECT_EQ(mesh.summary(spec)["rig_geometry"], "mesh");
}

// The first-order Richardson extrapolation is exact for a figure linear in the speed, and leaves a quadratic
// term's quarter: f = a + b v + c v^2 gives a - c v^2 / 2.
TEST(BendTest, LinearZeroSpeedLimitIsExactForALinearLaw) {
  const double a = 3.41e6, b = 1.5e7, c = 4e7, v = 0.1;
  EXPECT_NEAR(linear_zero_speed_limit(a + b * v, a + b * v / 2), a, 1e-9 * a);
  EXPECT_NEAR(linear_zero_speed_limit(a + c * v * v, a + c * v * v / 4), a - c * v * v / 2, 1e-9 * a);
}

// The filtered peak (lab/loading.h filtered_peak) against closed forms. A smooth peak F0 (1 - ((x - x0)/w)^2) with a
// ringing of amplitude a and wavelength lambda on top: the raw maximum reads about F0 + a, while a centred
// moving average over exactly one wavelength removes the sine and leaves the parabola averaged over the window,
// F0 (1 - (W/w)^2 / 12) at x0 (the mean of -u^2 over [-W/2, W/2] is -W^2/12).
TEST(BendTest, FilteredPeakRemovesRingingAndKeepsTheSmoothPeak) {
  const double f0 = 3.0, x0 = 2.4e-3, w = 2e-3, a = 0.3, lambda = 0.1e-3;
  std::vector<double> travel, force;
  double raw = 0.0;
  for (int k = 0; k <= 6000; ++k) {  // 1 um spacing over 6 mm
    const double x = 1e-6 * k, u = (x - x0) / w;
    travel.push_back(x);
    force.push_back(f0 * (1.0 - u * u) + a * std::sin(2.0 * dem::kPi * x / lambda));
    raw = std::max(raw, force.back());
  }
  const FilteredPeak p = filtered_peak(travel, force, lambda);
  const double expected = f0 * (1.0 - (lambda / w) * (lambda / w) / 12.0);
  EXPECT_GT(raw, f0 + 0.9 * a);
  EXPECT_NEAR(p.force, expected, 2e-3 * f0);  // the window holds 101 points, not a continuum
  EXPECT_NEAR(p.travel, x0, 0.5 * lambda);  // the flat top: a residual of a/101 moves the maximum by ~20 um
  // A zero window is the samples themselves; a window wider than the curve, its mean.
  const FilteredPeak none = filtered_peak(travel, force, 0.0);
  EXPECT_DOUBLE_EQ(none.force, raw);
  const FilteredPeak all = filtered_peak({0.0, 1.0, 2.0}, {1.0, 5.0, 3.0}, 10.0);
  EXPECT_DOUBLE_EQ(all.force, 3.0);
}

TEST(BendTest, BadSpecNamesTheKey) {
  BendSpec s = small_spec();
  s.probe_speed = -1;
  try {
    run_bend(s);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bend.probe_speed"), std::string::npos) << e.what();
  }
  s = small_spec();
  s.stop_after_failure = 0.0;
  try {
    run_bend(s);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bend.stop_after_failure"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stalklab::lab
