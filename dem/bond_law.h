// Parallel bond of EDEM's "Hertz-Mindlin with bonding" (Potyondy & Cundall 2004, "A bonded-particle model for
// rock", IJRMMS 41, eqs. 8-12; EDEM Theory Reference Guide). Pure single-bond evaluator used by the bond loop and
// the tests (cf. LAMMPS Bond::single()).
#pragma once

#include <cmath>
#include <cstdint>

#include "dem/vec3.h"

namespace stalklab::dem {

// Shear + twist failure stress. EDEM and PC2004: tau = |F_t|/A + |M_n| R_B / J. The source paper prints
// 2 |M_n| R_B / J; offered as an option, not the default.
enum class ShearCriterion : std::uint8_t { kEdem, kPaperPrinted };

// Tension + bending failure stress. PC2004 eq. 12: sigma = -F_n/A + |M_t| R_B / I with the signed axial force
// (F_n < 0 in tension), so tension adds to bending and compression relieves it (the default). EDEM's API example
// of its bonded-particle model writes the axial term with the force's magnitude, sigma = -|F_n|/A + |M_t| R_B / I:
// axial load of either sign then raises the bending moment a bond can carry, and tension alone never breaks it.
// Offered as an EDEM-compatibility hypothesis (docs/physics.md), not the default.
enum class NormalCriterion : std::uint8_t { kSigned, kAxialMagnitude };

// Dominant mode of a break: which term of the exceeded criterion was larger; kSeparation: the bond was lost because
// its particles moved apart past the separation distance (BondParams::separation_loss_scale), not by stress.
enum class BreakMode : std::uint8_t { kNone = 0, kTension, kShear, kBending, kTorsion, kSeparation };
const char* to_string(BreakMode mode);

// Constants of one bond type (shared by all bonds of a population and radius).
struct BondConstants {
  double radius = 0;        // R_B [m]
  double area = 0;          // A = pi R_B^2 [m^2]
  double polar = 0;         // J = pi R_B^4 / 2 [m^4]; I = J/2
  double kn_area = 0;       // k_n A [N/m]
  double kt_area = 0;       // k_t A [N/m]
  double kn_inertia = 0;    // k_n I = k_n J/2 [N m/rad] (bending)
  double kt_polar = 0;      // k_t J [N m/rad] (twist)
  double sigma_max = 0;     // [Pa]
  double tau_max = 0;       // [Pa]
  double shear_moment_factor = 1.0;  // 1 (EDEM) or 2 (paper as printed)
  double axial_magnitude = 0.0;      // 1: NormalCriterion::kAxialMagnitude (the axial term uses |F_n|); 0: signed
  double separation_scale = 0.0;     // > 0: the bond is lost once its centre distance exceeds this x (R_i + R_j)
  // Derived once, so that the bond loop needs no division by constants.
  double inv_area = 0;      // 1/A [1/m^2]
  double bend_scale = 0;    // R_B / I [1/m^3]
  double twist_scale = 0;   // f R_B / J [1/m^3]
};

// k_n, k_t [N/m^3], R_B [m], strengths [Pa], f = shear_moment_factor.
BondConstants make_bond_constants(double kn, double kt, double radius, double sigma_max, double tau_max,
                                  double shear_moment_factor);

// Viscous bond damping coefficients (all zero unless bond damping is on): 2 zeta sqrt(m* k), 2 zeta sqrt(I* k).
struct BondDamping {
  double normal = 0;        // [N s/m]
  double shear = 0;         // [N s/m]
  double twist = 0;         // [N m s/rad]
  double bend = 0;          // [N m s/rad]
};

// The bond's stored (incremental) quantities, all acting on particle j; rotated with the bond each step.
struct BondMemory {
  double fn = 0;            // normal force along n (negative = tension) [N]
  Vec3 ft;                  // shear force [N]
  double mn = 0;            // twisting moment about n [N m]
  Vec3 mt;                  // bending moment [N m]
  Vec3 normal;              // unit vector i -> j at the last update
};

struct BondKinematics {
  Vec3 xi, xj;              // centres [m]
  Vec3 vi, vj;              // velocities [m/s]
  Vec3 wi, wj;              // angular velocities [rad/s]
  double ri = 0, rj = 0;    // radii [m]
};

struct BondEvaluation {
  Vec3 force_on_j;          // total bond force on j [N] (on i: the opposite)
  Vec3 torque_on_i;         // [N m]
  Vec3 torque_on_j;         // [N m]
  Vec3 contact_point;       // [m]
  Vec3 normal;              // unit i -> j [-]
  double distance = 0;      // centre distance [m]
  bool broken = false;      // the bond failed in this step (classify with bond_stress on the memory)
};

// One step of the bond: rotate the memory with the bond, add the increments
//   dF_n = -v_n k_n A dt  (integrated exactly: F_n = -k_n A (d - d0), the same law with no drift)
//   dF_t = -v_t k_t A dt,  dM_n = -w_n k_t J dt,  dM_t = -w_t k_n (J/2) dt            (PC2004 eq. 8-10)
// evaluate   sigma = -F_n/A + |M_t| R_B / I,   tau = |F_t|/A + f |M_n| R_B / J         (PC2004 eq. 12)
// (with c.axial_magnitude: -|F_n|/A, EDEM's API example) and report a break when sigma >= sigma_max or
// tau >= tau_max, or (c.separation_scale > 0) when the centres lie farther apart than separation_scale (R_i + R_j). With torque_feedback false the bond moments are
// not applied to the particles (reported behaviour of EDEM's internal bond; the moments still grow and count in
// the breakage stresses).
inline BondEvaluation evaluate_bond(const BondConstants& c, double rest_length, const BondDamping& damp, BondMemory& m,
                                    const BondKinematics& k, double dt, bool torque_feedback) {
  BondEvaluation out;
  const Vec3 d = k.xj - k.xi;
  const double dist = std::sqrt(norm2(d));
  const double inv_dist = 1.0 / dist;
  const Vec3 n = inv_dist * d;

  // Rotate the stored shear force and bending moment with the bond: rotation vector phi = tilt of n plus the mean
  // spin about n over the step. Second-order Rodrigues (v + phi x v + 1/2 phi x (phi x v)) keeps the length to
  // O(|phi|^3) per step (|phi| ~ 1e-6 rad in practice); the projection keeps v exactly in the plane normal to n.
  const Vec3 phi = cross(m.normal, n) + (0.5 * dot(k.wi + k.wj, n) * dt) * n;
  auto rotate_tangential = [&](Vec3& v) {
    const Vec3 pv = cross(phi, v);
    v += pv + 0.5 * cross(phi, pv);
    v -= dot(v, n) * n;
  };
  rotate_tangential(m.ft);
  rotate_tangential(m.mt);
  m.normal = n;

  // Relative velocity of the contact point (midway through the gap or overlap).
  const double li = 0.5 * (dist + k.ri - k.rj);
  const double lj = dist - li;
  const Vec3 v = (k.vj + cross(k.wj, (-lj) * n)) - (k.vi + cross(k.wi, li * n));
  const double vn = dot(v, n);
  const Vec3 vt = v - vn * n;
  const Vec3 w = k.wj - k.wi;
  const double wn = dot(w, n);
  const Vec3 wt = w - wn * n;

  m.fn = -c.kn_area * (dist - rest_length);
  m.ft -= (c.kt_area * dt) * vt;
  m.mn -= c.kt_polar * dt * wn;
  m.mt -= (c.kn_inertia * dt) * wt;

  // Breakage test without square roots: sigma >= sigma_max  <=>  |M_t| R/I >= sigma_max + F_n/A (and likewise
  // for tau). Branch-free, so that the bond loop vectorises; the mode is classified afterwards (classify_break).
  const double bend_scale = c.bend_scale, twist_scale = c.twist_scale, inv_area = c.inv_area;
  const double fn_criterion = c.axial_magnitude > 0.0 ? std::abs(m.fn) : m.fn;
  const double sigma_room = c.sigma_max + fn_criterion * inv_area;
  const double tau_room = c.tau_max - std::abs(m.mn) * twist_scale;
  const bool breaks = (sigma_room <= 0.0) | (norm2(m.mt) * bend_scale * bend_scale >= sigma_room * sigma_room) |
                      (tau_room <= 0.0) | (norm2(m.ft) * inv_area * inv_area >= tau_room * tau_room) |
                      ((c.separation_scale > 0.0) & (dist > c.separation_scale * (k.ri + k.rj)));
  out.contact_point = k.xi + li * n;
  out.normal = n;
  out.distance = dist;
  out.broken = breaks;

  // A broken bond transmits nothing from this step on.
  const double keep = breaks ? 0.0 : 1.0;
  const Vec3 force = keep * ((m.fn - damp.normal * vn) * n + m.ft - damp.shear * vt);
  const Vec3 lever = cross(n, force);
  out.force_on_j = force;
  out.torque_on_i = (-li) * lever;
  out.torque_on_j = (-lj) * lever;
  if (torque_feedback) {
    const Vec3 moment = keep * ((m.mn - damp.twist * wn) * n + m.mt - damp.bend * wt);
    out.torque_on_i -= moment;
    out.torque_on_j += moment;
  }
  return out;
}

// Stresses of a bond's memory [Pa] and, for a bond that failed, which term of the exceeded criterion dominated.
struct BondStress {
  double sigma = 0;         // -F_n/A + |M_t| R_B / I (-|F_n|/A with c.axial_magnitude)
  double tau = 0;           // |F_t|/A + f |M_n| R_B / J
  BreakMode mode = BreakMode::kNone;  // the dominant term of the criterion nearer to (or past) failure
  bool failed = false;      // sigma >= sigma_max or tau >= tau_max
};
inline BondStress bond_stress(const BondConstants& c, const BondMemory& m) {
  const double s_axial = -(c.axial_magnitude > 0.0 ? std::abs(m.fn) : m.fn) * c.inv_area;
  const double s_bend = norm(m.mt) * c.bend_scale;
  const double t_shear = norm(m.ft) * c.inv_area, t_twist = std::abs(m.mn) * c.twist_scale;
  BondStress st{s_axial + s_bend, t_shear + t_twist, BreakMode::kNone, false};
  st.failed = st.sigma >= c.sigma_max || st.tau >= c.tau_max;
  if (st.sigma / c.sigma_max >= st.tau / c.tau_max)
    st.mode = s_axial >= s_bend ? BreakMode::kTension : BreakMode::kBending;
  else
    st.mode = t_shear >= t_twist ? BreakMode::kShear : BreakMode::kTorsion;
  return st;
}

// Elastic energy stored in the bond [J]. Without torque feedback the bond's moments act on no particle, so their
// springs take no work from the particles and hold none of the mechanical energy: `with_moments` false leaves them
// out (the forces' springs only).
inline double bond_energy(const BondConstants& c, const BondMemory& m, bool with_moments = true) {
  double e = m.fn * m.fn / c.kn_area;
  if (with_moments) e += norm2(m.mt) / c.kn_inertia;
  if (c.kt_area > 0.0) e += norm2(m.ft) / c.kt_area + (with_moments ? m.mn * m.mn / c.kt_polar : 0.0);
  return 0.5 * e;
}

}  // namespace stalklab::dem
