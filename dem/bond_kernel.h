// The bond loop of Simulation::compute_forces, kLanes bonds at a time (dem/simd.h: 8 with AVX-512, 4 with AVX2;
// builds narrower than four lanes do all bonds with the scalar law). Each lane computes exactly the law of the
// scalar path, to rounding:
//   - the parallel bond of evaluate_bond (dem/bond_law.h): Potyondy & Cundall 2004 eqs. 8-12, stored vectors
//     rotated with the bond, branch-free breakage test;
//   - the Hertz–Mindlin contact of the pair where the spheres overlap (dem/hertz_mindlin.h: Hertz 1882,
//     Mindlin 1949, EDEM damping and Coulomb cap), as a masked computation instead of a branch, because about
//     half of the bonded pairs of a loaded FCC stalk overlap at random.
// Particle data are gathered by index, the bond arrays read as contiguous blocks. Rare work (a bond breaking,
// rolling resistance) is handed back to scalar code per lane.
//
// The kernel always takes the same bonds (whole blocks from bond 0; the caller does the rest with the scalar law),
// so the result does not depend on the thread count.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dem/bond_law.h"
#include "dem/constants.h"
#include "dem/material.h"
#include "dem/model.h"
#include "dem/simd.h"
#include "dem/state.h"
#include "dem/vec3.h"

namespace stalklab::dem::simd {

// Output slots of the bond loop (Simulation's per-bond buffers) and the per-bond damping (null when off).
struct BondSlots {
  Vec3* force;              // (n_bonds) on j [N]
  Vec3* torque;             // (2 n_bonds) on i at 2b, on j at 2b + 1 [N m]
  Vec3* contact_history;    // (n_bonds) tangential spring of the pair's Hertz contact [m]
  std::uint8_t* mode;       // (n_bonds) 1 for a bond that broke in this step
  Vec3* point;              // (n_bonds) contact point of a breaking bond [m]
  const BondDamping* damp;  // (n_bonds) or null
};

// Bonds [0, kLanes * (n_bonds / kLanes)); returns the number that broke in this step. `rolling(b, normal, li, lj,
// f_n, torque_i, torque_j)` adds the rolling resistance of bond b's overlapping pair (called only for lanes whose
// pair has rolling friction, and only when dt > 0).
template <class Rolling>
int bond_blocks(const Model& m, State& s, const BondSlots& out, double dt, bool torque_feedback,
                const Rolling& rolling) {
  const int n_blocks = m.n_bonds() / kLanes;
  const int n_materials = m.n_materials();
  const Vec3* x = s.position.data();
  const Vec3* v = s.velocity.data();
  const Vec3* w = s.angular_velocity.data();
  const double* radius = m.radius.data();
  const int* material = m.material.data();
  const BondConstants* types = m.bond_types.data();
  const ContactCoefficients* pairs = m.pair.data();
  // Per-bond strength factors (bond-strength scatter) or null: without them the loop reads no extra array.
  const double* strength_factor = m.bond_strength_factor.empty() ? nullptr : m.bond_strength_factor.data();
  const D half = splat(0.5), zero = splat(0.0), one = splat(1.0), vdt = splat(dt);
  const Mask feedback(torque_feedback);
  // Whether any bond type uses EDEM's axial-magnitude criterion or separation loss (else those steps are skipped).
  bool axial_magnitude = false, separation = false;
  for (const BondConstants& t : m.bond_types) {
    axial_magnitude = axial_magnitude || t.axial_magnitude > 0.0;
    separation = separation || t.separation_scale > 0.0;
  }

  int new_breaks = 0;
#pragma omp parallel for schedule(static) reduction(+ : new_breaks) if (m.n_bonds() >= kParallelMin)
  for (int blk = 0; blk < n_blocks; ++blk) {
    const int b0 = blk * kLanes;
    const int* bi = m.bond_i.data() + b0;
    const int* bj = m.bond_j.data() + b0;
    const D3 xi = gather3(x, bi), xj = gather3(x, bj);
    const D3 vi = gather3(v, bi), vj = gather3(v, bj);
    const D3 wi = gather3(w, bi), wj = gather3(w, bj);
    const D ri = gather(radius, bi), rj = gather(radius, bj);
    const Mask intact = zero_flags(s.bond_broken.data() + b0);

    // Bond constants of the block (one type for all lanes in a single-population stalk).
    const int* type = m.bond_type.data() + b0;
    const bool same_type = uniform(type);
    auto constant = [&](double BondConstants::*member) { return field(types, type, same_type, member); };
    const D kn_area = constant(&BondConstants::kn_area), kt_area = constant(&BondConstants::kt_area);
    const D kn_inertia = constant(&BondConstants::kn_inertia), kt_polar = constant(&BondConstants::kt_polar);
    D sigma_max = constant(&BondConstants::sigma_max), tau_max = constant(&BondConstants::tau_max);
    if (strength_factor) {  // each bond's own strengths: its type's times its factor (Model::bond_strength_factor)
      const D factor = load(strength_factor + b0);
      sigma_max = sigma_max * factor;
      tau_max = tau_max * factor;
    }
    const D inv_area = constant(&BondConstants::inv_area), bend_scale = constant(&BondConstants::bend_scale);
    const D twist_scale = constant(&BondConstants::twist_scale);
    D damp_normal = zero, damp_shear = zero, damp_twist = zero, damp_bend = zero;
    if (out.damp) {
      const BondDamping* row = out.damp + b0;
      damp_normal = D([&](auto k) { return row[k].normal; });
      damp_shear = D([&](auto k) { return row[k].shear; });
      damp_twist = D([&](auto k) { return row[k].twist; });
      damp_bend = D([&](auto k) { return row[k].bend; });
    }

    // ---- the parallel bond: evaluate_bond, kLanes lanes ----
    const D3 d = xj - xi;
    const D dist = stdx::sqrt(dot(d, d));
    const D3 n = (one / dist) * d;

    // Rotate the stored shear force and bending moment with the bond (second-order Rodrigues about
    // phi = tilt of n + mean spin about n over the step, then projection onto the plane normal to n).
    const D3 n_old = load3(&s.bond_normal[b0]);
    const D3 phi = cross(n_old, n) + (half * dot(wi + wj, n) * vdt) * n;
    auto rotate_tangential = [&](D3 t) {
      const D3 pt = cross(phi, t);
      t = t + pt + half * cross(phi, pt);
      return t - dot(t, n) * n;
    };
    const D3 ft_old = load3(&s.bond_ft[b0]), mt_old = load3(&s.bond_mt[b0]);
    D3 ft = rotate_tangential(ft_old), mt = rotate_tangential(mt_old);

    // Relative velocity of the contact point, midway through the gap or overlap: li + lj = dist.
    const D li = half * (dist + ri - rj);
    const D lj = dist - li;
    const D3 vrel = (vj - lj * cross(wj, n)) - (vi + li * cross(wi, n));
    const D vn = dot(vrel, n);
    const D3 vt = vrel - vn * n;
    const D3 wrel = wj - wi;
    const D wn = dot(wrel, n);
    const D3 wt = wrel - wn * n;

    // F_n = -k_n A (d - d0) (exact integral of dF_n = -v_n k_n A dt); dF_t = -v_t k_t A dt;
    // dM_n = -w_n k_t J dt; dM_t = -w_t k_n (J/2) dt   (PC2004 eqs. 8-10)
    const D rest = load(&m.bond_rest_length[b0]);
    const D fn = -kn_area * (dist - rest);
    ft = ft - (kt_area * vdt) * vt;
    const D mn = load(&s.bond_mn[b0]) - kt_polar * vdt * wn;
    mt = mt - (kn_inertia * vdt) * wt;

    // sigma = -F_n/A + |M_t| R_B/I >= sigma_max  or  tau = |F_t|/A + f |M_n| R_B/J >= tau_max   (PC2004 eq. 12),
    // squared as in evaluate_bond so that no square root is needed.
    // EDEM's axial-magnitude criterion and separation loss (bond_law.h) only in models that use them.
    D fn_criterion = fn;
    if (axial_magnitude) fn_criterion = select(zero < constant(&BondConstants::axial_magnitude), fn, stdx::abs(fn));
    const D sigma_room = sigma_max + fn_criterion * inv_area;
    const D tau_room = tau_max - stdx::abs(mn) * twist_scale;
    Mask breaks = (sigma_room <= zero) || (sigma_room * sigma_room <= dot(mt, mt) * bend_scale * bend_scale) ||
                  (tau_room <= zero) || (tau_room * tau_room <= dot(ft, ft) * inv_area * inv_area);
    if (separation) {
      const D scale = constant(&BondConstants::separation_scale);
      breaks = breaks || ((zero < scale) && (scale * (ri + rj) < dist));
    }
    const Mask transmits = intact && !breaks;  // a broken bond transmits nothing from the step it breaks on
    D3 force = zero_unless(transmits, (fn - damp_normal * vn) * n + ft - damp_shear * vt);
    const D3 moment = zero_unless(transmits && feedback, (mn - damp_twist * wn) * n + mt - damp_bend * wt);

    // An intact bond keeps its updated memory (a broken one keeps its last, for the break log).
    store_where(intact, &s.bond_fn[b0], fn);
    store_where(intact, &s.bond_mn[b0], mn);
    store3(&s.bond_ft[b0], select(intact, ft_old, ft));
    store3(&s.bond_mt[b0], select(intact, mt_old, mt));
    store3(&s.bond_normal[b0], select(intact, n_old, n));

    // ---- Hertz–Mindlin of the pair where the spheres overlap (hertz_mindlin, masked) ----
    const Mask touching = dist < ri + rj;
    D fn_contact = zero;
    Mask rolls(false);  // lanes that also feel rolling resistance
    if (any(touching)) {
      int pair[kLanes];
      for (int k = 0; k < kLanes; ++k) pair[k] = material[bi[k]] * n_materials + material[bj[k]];
      const bool same_pair = uniform(pair);
      auto coefficient = [&](double ContactCoefficients::*member) { return field(pairs, pair, same_pair, member); };
      const D e_star = coefficient(&ContactCoefficients::e_star), g_star = coefficient(&ContactCoefficients::g_star);
      const D damping = coefficient(&ContactCoefficients::damping);
      const D shear_to_normal = coefficient(&ContactCoefficients::shear_to_normal);
      const D static_friction = coefficient(&ContactCoefficients::static_friction);
      const D rolling_friction = coefficient(&ContactCoefficients::rolling_friction);
      if (dt > 0.0) rolls = touching && (zero < rolling_friction);

      const D overlap = zero_unless(touching, ri + rj - dist);  // 0 where not touching
      const D sqrt_rd = stdx::sqrt(load(&m.bond_r_eff[b0]) * overlap);
      const D s_n = splat(2.0) * e_star * sqrt_rd;   // S_n = 2 E* sqrt(R* d)   (Mindlin 1949)
      const D s_t = splat(8.0) * g_star * sqrt_rd;   // S_t = 8 G* sqrt(R* d)

      // Rotate the stored spring with the contact frame: project onto the tangent plane, keep its length.
      D3 h = load3(&out.contact_history[b0]);
      const D h2 = dot(h, h);
      h = h - dot(h, n) * n;
      const D p2 = dot(h, h);
      h = stdx::sqrt(select(zero < p2, one, h2 / p2)) * h;
      h = h + vdt * vt;

      // F_n = (2/3) S_n d - 2 sqrt(5/6) beta sqrt(S_n m*) v_n = 4/3 E* sqrt(R*) d^1.5 + damping   (Hertz; EDEM)
      const D damp_n = damping * stdx::sqrt(s_n * load(&m.bond_m_eff[b0]));
      fn_contact = splat(2.0 / 3.0) * s_n * overlap - damp_n * vn;
      D3 ft_contact = (zero - s_t) * h - (damp_n * shear_to_normal) * vt;
      // Coulomb: |F_t| <= mu_s F_n; on slip the spring is reset to the cap.
      const D cap = static_friction * stdx::max(fn_contact, zero);
      const D ft2 = dot(ft_contact, ft_contact);
      const Mask slips = touching && (cap * cap < ft2);
      if (any(slips)) {
        ft_contact = select(slips, ft_contact, zero_unless(slips, cap / stdx::sqrt(ft2)) * ft_contact);
        const D minus_inv_st = zero_unless(slips && (zero < s_t), splat(-1.0) / s_t);
        h = select(slips, h, minus_inv_st * ft_contact);
      }
      store3(&out.contact_history[b0], zero_unless(touching, h));
      force = force + zero_unless(touching, fn_contact * n + ft_contact);
    } else {
      store3(&out.contact_history[b0], {zero, zero, zero});  // no contact: history reset
    }

    // Bond and contact forces act at the same point: one lever for both; the bond moments act as couples.
    const D3 lever = cross(n, force);
    D3 torque_i = (zero - li) * lever - moment;
    D3 torque_j = (zero - lj) * lever + moment;

    // Rolling resistance (rare: not between stalk particles by default), lane by lane in scalar code.
    if (any(rolls)) {
      Vec3 ti[kLanes], tj[kLanes];
      for (int k = 0; k < kLanes; ++k) {
        ti[k] = {torque_i.x[k], torque_i.y[k], torque_i.z[k]};
        tj[k] = {torque_j.x[k], torque_j.y[k], torque_j.z[k]};
        if (rolls[k])
          rolling(b0 + k, Vec3{n.x[k], n.y[k], n.z[k]}, double(li[k]), double(lj[k]), double(fn_contact[k]), ti[k],
                  tj[k]);
      }
      torque_i = load3(ti);
      torque_j = load3(tj);
    }

    store3(&out.force[b0], force);
    store3_pairs(&out.torque[2 * static_cast<std::size_t>(b0)], torque_i, torque_j);

    // Bonds failing in this step: flagged for the break log, with their contact point xi + li n.
    const Mask new_broken = intact && breaks;
    if (any(new_broken)) {
      const D3 point = xi + li * n;
      for (int k = 0; k < kLanes; ++k) {
        if (!new_broken[k]) continue;
        s.bond_broken[b0 + k] = 1;
        out.mode[b0 + k] = 1;  // classified when logged
        out.point[b0 + k] = {point.x[k], point.y[k], point.z[k]};
        ++new_breaks;
      }
    }
  }
  return new_breaks;
}

}  // namespace stalklab::dem::simd
