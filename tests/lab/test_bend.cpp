// Smoke tests of the three-point bending protocol (the full default run is the main job, not a test).
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include <cmath>
#include <cstdio>

#include "dem/constants.h"
#include "lab/bend_test.h"
#include "lab/loading.h"
#include "lab/tensile_test.h"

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

// The elastic slope of a slender stalk in the rig is that of a simply supported Timoshenko beam under a central
// load, with the modulus and Poisson's ratio the tensile protocol (lab/tensile_test.h) measures on the same stalk:
//   w = F L^3 / (48 E I) + F L / (4 kappa G A),  I = pi D^4 / 64,  A = pi D^2 / 4,  G = E / (2 (1 + nu)),
//   kappa = 6 (1 + nu) / (7 + 6 nu)  (a circular section's shear coefficient).
// The default stalk (random packing, r 0.2 mm) made slender: D 2 mm over a 16 mm span (L/D = 8; the shear term is
// 3 % of w; on the 10 mm span of the 3.68 mm stalk above it is 22 % and beam theory barely applies), 969 particles.
// The probe runs at the protocol's 0.05 m/s (the stroke's kinetic-to-work ratio 0.034, under kQuasiStaticBound's
// 0.05; at 0.025 m/s the slope moved by 0.02 %) through 0.3 mm, far below failure (no bond breaks; the nominal
// bending stress 8 F L / (pi D^3) reaches 0.75 MPa against the bonds' 16 MPa); the slopes are fitted over the
// second half of the stroke, past the ramp and the contacts' seating. The probe's travel includes the contacts'
// indentation at the probe and the supports, so the beam's own deflection is measured as well: the mean vertical
// displacement of the particles near the axis (|z| < D/4) within 2 r of mid-span, less that of the same near the two
// supports. Measured on packings of seeds 1, 2, 3: the beam's slope over the Timoshenko value 1.033, 0.982, 0.966 (E
// 5.60e7, 5.59e7, 5.70e7 Pa; nu 0.198, 0.192, 0.201); the probe's 0.987, 0.943, 0.919, the indentation taking 4.4, 4.0
// and 4.9 % of the probe's travel. The tolerance, 15 %, is four times that scatter (+-3.4 % about 0.994): a factor 2 in
// E, in I or in the measured stiffness fails, and so would the deep stalk above (at 0.05 m/s its probe slope read 0.50
// of the Timoshenko value, its beam deflection's 1.11).
TEST(BendTest, ElasticSlopeIsThatOfATimoshenkoBeamWithTheTensileModulus) {
  BendSpec spec;
  spec.stalk.length = 18e-3;
  spec.stalk.diameter = 2e-3;
  spec.rig.span = 16e-3;
  spec.stroke = 0.3e-3;
  spec.ramp = 0.05e-3;
  spec.curve_points = 100;
  const double L = spec.rig.span, D = spec.stalk.diameter, r = spec.stalk.particle_radius;
  // The beam's deflection at every step: (probe travel, mid-span axis deflection below the supports').
  std::vector<int> mid, support_a, support_b;
  std::vector<double> step_travel, step_deflection;
  auto on_step = [&](const dem::Simulation& sim, double, double travel, bool) {
    const std::vector<dem::Vec3>& x0 = sim.model().initial_position;
    const std::vector<dem::Vec3>& x = sim.state().position;
    if (mid.empty()) {
      double lo = x0[0].x, hi = x0[0].x;
      for (const dem::Vec3& p : x0) lo = std::min(lo, p.x), hi = std::max(hi, p.x);
      const double x_mid = 0.5 * (lo + hi);  // the rig's (lab/three_point_rig.h)
      for (int i = 0; i < static_cast<int>(x0.size()); ++i) {
        if (std::abs(x0[i].z) > 0.25 * D) continue;
        if (std::abs(x0[i].x - x_mid) < 2.0 * r) mid.push_back(i);
        if (std::abs(x0[i].x - (x_mid - 0.5 * L)) < 2.0 * r) support_a.push_back(i);
        if (std::abs(x0[i].x - (x_mid + 0.5 * L)) < 2.0 * r) support_b.push_back(i);
      }
    }
    auto dz = [&](const std::vector<int>& set) {
      double sum = 0.0;
      for (int i : set) sum += x[i].z - x0[i].z;
      return sum / static_cast<double>(set.size());
    };
    step_travel.push_back(travel);
    step_deflection.push_back(0.5 * (dz(support_a) + dz(support_b)) - dz(mid));
  };
  const BendResult bend = run_bend(spec, {}, on_step);
  ASSERT_GT(mid.size(), 10u);
  ASSERT_GT(std::min(support_a.size(), support_b.size()), 10u);
  EXPECT_EQ(bend.broken_bonds, 0);
  EXPECT_TRUE(bend.quasi_static) << bend.kinetic_to_work_to_peak_max;
  // Force against the probe's travel and against the beam's deflection at the samples of the second half.
  std::vector<double> travel, deflection, force;
  std::size_t k = 0;
  for (const CurvePoint& p : bend.curve) {
    while (k < step_travel.size() && step_travel[k] < p.deflection) ++k;
    ASSERT_LT(k, step_travel.size());
    ASSERT_EQ(step_travel[k], p.deflection);  // the sample's step
    if (p.deflection < 0.5 * spec.stroke) continue;
    travel.push_back(p.deflection);
    deflection.push_back(step_deflection[k]);
    force.push_back(p.force_mean);  // the mean since the previous sample: a lag of half an interval, not a slope
  }
  ASSERT_GT(force.size(), 40u);
  const LineFit probe = fit_line(travel, force), beam = fit_line(deflection, force);
  // E and nu from the tensile protocol on the same stalk (its grips, its 0.01 m/s; strain 1e-3, elastic).
  TensileSpec tensile;
  tensile.stalk = spec.stalk;
  tensile.strain = 1e-3;
  tensile.curve_points = 60;
  const TensileResult t = run_tensile(tensile);
  EXPECT_EQ(t.broken_bonds, 0);
  const double E = t.youngs_modulus, nu = t.poisson_ratio;
  const double G = E / (2.0 * (1.0 + nu)), kappa = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu);
  const double I = dem::kPi * std::pow(D, 4) / 64.0, A = dem::kPi * D * D / 4.0;
  const double bending = L * L * L / (48.0 * E * I), shear = L / (4.0 * kappa * G * A);  // [m/N]
  const double k_beam = 1.0 / (bending + shear);
  std::printf("tensile E %.4g Pa, nu %.3f; Timoshenko %.4g N/m (shear %.1f %% of w); beam %.4g N/m (%.3f), probe "
              "%.4g N/m (%.3f), indentation %.1f %% of the travel; kinetic/work %.3f; %d particles, %lld steps\n",
              E, nu, k_beam, 100.0 * shear / (bending + shear), beam.slope, beam.slope / k_beam, probe.slope,
              probe.slope / k_beam, 100.0 * (1.0 - probe.slope / beam.slope), bend.kinetic_to_work_to_peak_max,
              bend.particles, static_cast<long long>(bend.steps));
  EXPECT_GT(probe.r2, 0.999);
  EXPECT_GT(beam.r2, 0.999);
  EXPECT_NEAR(beam.slope / k_beam, 1.0, 0.15);
  // The indentation only adds compliance, and a small share on this slender stalk (measured 4.0-4.9 %).
  EXPECT_LT(probe.slope, beam.slope);
  EXPECT_GT(probe.slope, 0.9 * beam.slope);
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
