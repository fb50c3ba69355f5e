#include "dem/simulation.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "dem/bond_kernel.h"
#include "dem/bond_law.h"
#include "dem/hertz_mindlin.h"

namespace stalklab::dem {
namespace {

inline bool is_zero(const Vec3& v) { return v.x == 0.0 && v.y == 0.0 && v.z == 0.0; }

// q <- exp(omega dt) q. Below 1e-2 rad per step the half-angle sine and cosine come from their Taylor series
// (error < 1e-17), which keeps the hot loop free of trigonometric calls.
inline Quat advance_orientation(const Quat& q, const Vec3& w, double dt) {
  const Vec3 phi = dt * w;
  const double a2 = norm2(phi);
  Quat r;
  if (a2 < 1e-4) {
    const double c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0;
    const double s = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0;
    r = {c, phi.x * s, phi.y * s, phi.z * s};
  } else {
    r = quat_from_rotation_vector(phi);
  }
  // Renormalise with one Newton step on |q|^2 = 1 (q *= (3 - |q|^2)/2): exact to O(e^2) for |q|^2 = 1 + e, and
  // e stays at rounding level because it is corrected every step. No square root or division.
  const Quat p = r * q;
  const double k = 0.5 * (3.0 - (p.w * p.w + p.x * p.x + p.y * p.y + p.z * p.z));
  return {p.w * k, p.x * k, p.y * k, p.z * k};
}

inline double damp_component(double f, double v, double alpha) {
  return v > 0.0 ? f - alpha * std::abs(f) : (v < 0.0 ? f + alpha * std::abs(f) : f);
}

inline Vec3 local_damping(const Vec3& f, const Vec3& v, double alpha) {
  return {damp_component(f.x, v.x, alpha), damp_component(f.y, v.y, alpha), damp_component(f.z, v.z, alpha)};
}

// Type A rolling resistance (Ai et al. 2011, model A): constant torque magnitude mu_r F_n R* against the relative
// rolling velocity, limited so that it cannot reverse it within one step. Returns the torque on j (on i: opposite).
inline Vec3 type_a_rolling_torque(double mu_r, double normal_force, double r_eff, const Vec3& w_rel_roll,
                                  double inertia_eff, double dt) {
  const double w = norm(w_rel_roll);
  if (mu_r <= 0.0 || normal_force <= 0.0 || w < kRollingOmegaFloor) return {};
  const double magnitude = std::min(mu_r * normal_force * r_eff, inertia_eff * w / dt);
  return (-magnitude / w) * w_rel_roll;
}

// Rolling resistance of the overlapping pair i, j (normal i -> j, lever arms li, lj, normal force f_n), added to
// the torques on i and j: EDEM standard on each particle, or type A against the relative rolling velocity.
inline void add_rolling_torques(const Model& m, const State& s, int i, int j, const ContactCoefficients& cc,
                                const Vec3& nrm, double li, double lj, double r_eff, double normal_force, double dt,
                                Vec3& torque_i, Vec3& torque_j) {
  if (cc.rolling_model == RollingModel::kEdemStandard) {
    torque_i += edem_rolling_torque(cc.rolling_friction, normal_force, li, s.angular_velocity[i], m.inertia[i], 1.0 / dt);
    torque_j += edem_rolling_torque(cc.rolling_friction, normal_force, lj, s.angular_velocity[j], m.inertia[j], 1.0 / dt);
  } else {
    const Vec3 w_rel = s.angular_velocity[j] - s.angular_velocity[i];
    const Vec3 w_roll = w_rel - dot(w_rel, nrm) * nrm;
    const double i_eff = m.inertia[i] * m.inertia[j] / (m.inertia[i] + m.inertia[j]);
    const Vec3 t = type_a_rolling_torque(cc.rolling_friction, normal_force, r_eff, w_roll, i_eff, dt);
    torque_j += t;
    torque_i -= t;
  }
}

struct PairContact {
  Vec3 force;     // on j [N]
  Vec3 torque_i;  // [N m]
  Vec3 torque_j;  // [N m]
};

// Hertz–Mindlin contact of particles i and j (zero, and history reset, when they do not overlap), with rolling
// resistance. The contact point lies midway through the overlap. Shared by the bond loop (bonded pairs keep
// their contact in their bond slot for the whole run, broken or not) and the neighbour-pair loop.
inline PairContact touching_contact(const Model& m, const State& s, int i, int j, const Vec3& nrm, double dist,
                                    double r_eff, double m_eff, Vec3& hist, double dt);

inline PairContact particle_contact(const Model& m, const State& s, int i, int j, Vec3& hist, double dt) {
  const Vec3 d = s.position[j] - s.position[i];
  const double rsum = m.radius[i] + m.radius[j];
  const double d2 = norm2(d);
  if (d2 >= rsum * rsum) {
    if (!is_zero(hist)) hist = Vec3{};  // no store on the common path
    return {};
  }
  const double dist = std::sqrt(d2);
  return touching_contact(m, s, i, j, (1.0 / dist) * d, dist, m.radius[i] * m.radius[j] / rsum,
                          m.mass[i] * m.mass[j] / (m.mass[i] + m.mass[j]), hist, dt);
}

// The contact of an overlapping pair whose unit normal i -> j, centre distance, R* and m* are known.
inline PairContact touching_contact(const Model& m, const State& s, int i, int j, const Vec3& nrm, double dist,
                                    double r_eff, double m_eff, Vec3& hist, double dt) {
  PairContact out;
  const double rsum = m.radius[i] + m.radius[j];
  const double overlap = rsum - dist;
  const double li = m.radius[i] - 0.5 * overlap, lj = m.radius[j] - 0.5 * overlap;
  const ContactCoefficients& cc = m.coefficients(m.material[i], m.material[j]);
  const ContactGeometry g{nrm, overlap, r_eff, m_eff};
  const Vec3 v_rel = (s.velocity[j] + cross(s.angular_velocity[j], (-lj) * nrm)) -
                     (s.velocity[i] + cross(s.angular_velocity[i], li * nrm));
  const ContactForce cf = hertz_mindlin(cc, g, v_rel, hist, dt);
  const Vec3 lever = cross(nrm, cf.force);
  out.force = cf.force;
  out.torque_i = (-li) * lever;
  out.torque_j = (-lj) * lever;
  if (cc.rolling_friction > 0.0 && dt > 0.0)
    add_rolling_torques(m, s, i, j, cc, nrm, li, lj, r_eff, cf.normal_force, dt, out.torque_i, out.torque_j);
  return out;
}

// FNV-1a (64 bit) over the bytes of one value or of a vector's elements.
template <class T>
void hash_value(std::uint64_t& h, const T& v) {
  const auto* p = reinterpret_cast<const unsigned char*>(&v);
  for (std::size_t k = 0; k < sizeof(T); ++k) {
    h ^= p[k];
    h *= 1099511628211ull;
  }
}
template <class T>
void hash_bytes(std::uint64_t& h, const std::vector<T>& v) {
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  const std::size_t n = v.size() * sizeof(T);
  for (std::size_t k = 0; k < n; ++k) {
    h ^= p[k];
    h *= 1099511628211ull;
  }
}

}  // namespace

void SimulationSettings::validate() const {
  auto bad = [](const std::string& key, double v, const char* valid) {
    std::ostringstream os;
    os << "simulation." << key << " = " << v << " is invalid (valid: " << valid << ")";
    throw std::invalid_argument(os.str());
  };
  if (dt < 0.0 || !std::isfinite(dt)) bad("dt", dt, ">= 0 s (0 = automatic)");
  if (!(local_damping >= 0.0 && local_damping < 1.0)) bad("local_damping", local_damping, "0 <= alpha < 1");
  if (!(bond_damping_ratio >= 0.0) || !std::isfinite(bond_damping_ratio)) bad("bond_damping_ratio", bond_damping_ratio, ">= 0");
  if (skin < 0.0 || !std::isfinite(skin)) bad("skin", skin, ">= 0 m (0 = automatic)");
  if (!(time_step.rayleigh_fraction > 0.0 && time_step.rayleigh_fraction <= 1.0))
    bad("time_step.rayleigh_fraction", time_step.rayleigh_fraction, "0 < f <= 1");
  if (!(time_step.bond_fraction > 0.0 && time_step.bond_fraction <= 1.0))
    bad("time_step.bond_fraction", time_step.bond_fraction, "0 < f <= 1");
  if (!(time_step.hertz_steps_per_contact >= 5.0)) bad("time_step.hertz_steps_per_contact", time_step.hertz_steps_per_contact, ">= 5");
  if (time_step.max_relative_speed < 0.0) bad("time_step.max_relative_speed", time_step.max_relative_speed, ">= 0 m/s");
  health.validate();
}

State State::initial(const Model& model) {
  State s;
  const int n = model.n_particles();
  const int nb = model.n_bonds();
  s.position = model.initial_position;
  s.orientation.assign(n, Quat{});
  s.velocity.assign(n, Vec3{});
  s.angular_velocity.assign(n, Vec3{});
  s.force.assign(n, Vec3{});
  s.torque.assign(n, Vec3{});
  s.external_force.assign(n, Vec3{});
  s.fixed.assign(n, 0);
  s.bond_fn.assign(nb, 0.0);
  s.bond_ft.assign(nb, Vec3{});
  s.bond_mn.assign(nb, 0.0);
  s.bond_mt.assign(nb, Vec3{});
  s.bond_normal = model.bond_initial_normal;
  s.bond_broken.assign(nb, 0);
  s.bond_contact_history.assign(nb, Vec3{});
  return s;
}

int State::n_intact_bonds() const {
  int c = 0;
  for (auto b : bond_broken) c += b == 0;
  return c;
}

Simulation::Simulation(std::shared_ptr<const Model> model, SimulationSettings settings)
    : Simulation(model, settings, State::initial(*model)) {}

Simulation::Simulation(std::shared_ptr<const Model> model, SimulationSettings settings, State initial)
    : model_(std::move(model)), settings_(settings), state_(std::move(initial)) {
  settings_.validate();
  const Model& m = *model_;
  const std::size_t n = m.n_particles(), nb = m.n_bonds();
  const State& s = state_;
  auto check = [](const std::string& field, std::size_t size, std::size_t expected) {
    if (size == expected) return;
    std::ostringstream os;
    os << "state does not match the model: State::" << field << " has " << size << " entries, expected " << expected;
    throw std::invalid_argument(os.str());
  };
  check("position", s.position.size(), n);
  check("orientation", s.orientation.size(), n);
  check("velocity", s.velocity.size(), n);
  check("angular_velocity", s.angular_velocity.size(), n);
  check("external_force", s.external_force.size(), n);
  check("fixed", s.fixed.size(), n);
  check("force", s.force.size(), n);
  check("torque", s.torque.size(), n);
  check("bond_fn", s.bond_fn.size(), nb);
  check("bond_ft", s.bond_ft.size(), nb);
  check("bond_mn", s.bond_mn.size(), nb);
  check("bond_mt", s.bond_mt.size(), nb);
  check("bond_normal", s.bond_normal.size(), nb);
  check("bond_broken", s.bond_broken.size(), nb);
  check("bond_contact_history", s.bond_contact_history.size(), nb);
  check("pair_j", s.pair_j.size(), s.pair_i.size());
  check("pair_history", s.pair_history.size(), s.pair_i.size());
  for (std::size_t w = 0; w < s.wall_history.size(); ++w)
    check("wall_history[" + std::to_string(w) + "]", s.wall_history[w].size(), n);
  for (std::size_t k = 0; k < s.mesh_history.size(); ++k)
    check("mesh_history[" + std::to_string(k) + "]", s.mesh_history[k].size(), n * kMaxMeshContactsPerParticle);
  skin_ = base_skin_ = settings_.skin > 0.0 ? settings_.skin : 0.25 * m.min_radius();
  bond_force_.assign(nb, Vec3{});
  bond_torque_.assign(2 * static_cast<std::size_t>(nb), Vec3{});
  bond_mode_.assign(nb, 0);
  bond_point_.assign(nb, Vec3{});
  if (settings_.bond_damping_ratio > 0.0) {
    const double z2 = 2.0 * settings_.bond_damping_ratio;
    damp_.resize(nb);
    for (int b = 0; b < m.n_bonds(); ++b) {
      const int i = m.bond_i[b], j = m.bond_j[b];
      const double m_eff = m.mass[i] * m.mass[j] / (m.mass[i] + m.mass[j]);
      const double i_eff = m.inertia[i] * m.inertia[j] / (m.inertia[i] + m.inertia[j]);
      const BondConstants& c = m.bond_types[m.bond_type[b]];
      damp_[b] = {z2 * std::sqrt(m_eff * c.kn_area), z2 * std::sqrt(m_eff * c.kt_area),
                  z2 * std::sqrt(i_eff * c.kt_polar), z2 * std::sqrt(i_eff * c.kn_inertia)};
    }
  }
}

int Simulation::add_wall(const Wall& wall) {
  if (initialized_) throw std::logic_error("walls must be added before the first step");
  wall.validate(model_->n_materials());
  WallRuntime w;
  w.def = wall;
  // A State from a checkpoint carries the wall's history (sized at construction); a new wall starts with none.
  if (state_.wall_history.size() == walls_.size()) state_.wall_history.emplace_back(model_->n_particles(), Vec3{});
  walls_.push_back(std::move(w));
  return n_walls() - 1;
}

Vec3 Simulation::wall_torque(int w, const Vec3& about) const {
  const WallRuntime& wr = walls_[w];
  Vec3 t;
  for (std::size_t c = 0; c < wr.candidates.size(); ++c)
    t += cross(wr.contrib_point[c] - about, -wr.contrib[c]);
  return t;
}

void Simulation::initialize() {
  if (initialized_) return;
  if (state_.wall_history.size() != walls_.size() || state_.mesh_history.size() != meshes_.size()) {
    std::ostringstream os;
    os << "the state carries the contact histories of " << state_.wall_history.size() << " walls and "
       << state_.mesh_history.size() << " mesh bodies, but " << walls_.size() << " walls and " << meshes_.size()
       << " mesh bodies were added: restart a checkpoint with the walls and bodies of the run that wrote it";
    throw std::invalid_argument(os.str());
  }
  std::vector<Wall> defs;
  TimeStepPolicy policy = settings_.time_step;
  for (const auto& w : walls_) {
    defs.push_back(w.def);
    policy.max_relative_speed = std::max(policy.max_relative_speed, norm(w.def.velocity));
  }
  for (const auto& mr : meshes_) {  // the Hertz term needs only the material and the speed
    Wall as_wall;
    as_wall.material = mr.def.material;
    defs.push_back(as_wall);
    policy.max_relative_speed = std::max(policy.max_relative_speed, mr.def.max_speed);
  }
  dt_report_ = critical_time_step(*model_, defs, policy);
  if (settings_.dt > 0.0) {
    if (settings_.dt > dt_report_.limit) {
      std::ostringstream os;
      os << "time step " << settings_.dt << " s exceeds the stable limit " << dt_report_.limit << " s set by the "
         << dt_report_.limiting << " term (" << dt_report_.describe() << "); use dt <= " << dt_report_.limit
         << " s or 0 for automatic";
      throw std::invalid_argument(os.str());
    }
    dt_ = settings_.dt;
  } else {
    dt_ = dt_report_.limit;
  }
  domain_ = health_domain(state_, settings_.health);
  rebuild_lists();
  if (!state_.forces_evaluated) compute_forces(0.0);
  initialized_ = true;
}

bool Simulation::lists_stale() const {
  const int n = state_.n_particles();
  double max_d2 = 0.0;
  const Vec3* x = state_.position.data();
  const Vec3* x0 = position_at_build_.data();
#pragma omp parallel for schedule(static) reduction(max : max_d2) if (n >= kParallelMin)
  for (int i = 0; i < n; ++i) max_d2 = std::max(max_d2, norm2(x[i] - x0[i]));
  const double d = std::sqrt(max_d2);
  if (2.0 * d > skin_) return true;
  for (const auto& w : walls_)
    if (d + norm(w.displacement) > skin_) return true;
  for (const auto& mr : meshes_)
    if (d + mr.displacement > skin_) return true;
  return false;
}

// The Verlet skin follows the fastest particle: a list lasts until some particle has moved half the skin, so one
// loose fragment flying at a few m/s would force a rebuild every few steps with the base skin (a cut stalk's
// debris did: two thirds of the run in list builds). The skin grows to last about kListSteps steps at the current
// top speed, between the base skin and the smallest radius, and shrinks back when things calm down. Which pairs
// are listed never changes a force (every pair within its cut-off is listed; extra pairs add exact zeros and keep
// the touching pairs' order), so the results do not depend on the skin.
void Simulation::adapt_skin() {
  constexpr double kListSteps = 40.0;
  const int n = state_.n_particles();
  const Vec3* v = state_.velocity.data();
  double v2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : v2) if (n >= kParallelMin)
  for (int i = 0; i < n; ++i) v2 = std::max(v2, norm2(v[i]));
  const double wanted = 2.0 * std::sqrt(v2) * dt_ * kListSteps;
  skin_ = std::max(base_skin_, std::min(wanted, std::max(base_skin_, model_->min_radius())));
}

void Simulation::rebuild_lists() {
  const Model& m = *model_;
  const int n = m.n_particles();
  neighbors_.build(state_.position, m.radius, skin_, &m.bond_offsets, &m.bond_partners);
  // The springs move from the old list's pairs (the State's keys) to the new list's.
  carry_pair_history(state_.pair_i, state_.pair_j, state_.pair_history, neighbors_.pair_i, neighbors_.pair_j,
                     carried_history_);
  state_.pair_history.swap(carried_history_);
  state_.pair_i = neighbors_.pair_i;
  state_.pair_j = neighbors_.pair_j;
  const int np = neighbors_.n_pairs();
  pair_force_.assign(np, Vec3{});
  pair_torque_.assign(2 * static_cast<std::size_t>(np), Vec3{});
  position_at_build_ = state_.position;
  for (int k = 0; k < n_walls(); ++k) {
    WallRuntime& w = walls_[k];
    std::vector<Vec3>& history = state_.wall_history[k];
    w.candidates.clear();
    for (int i = 0; i < n; ++i) {
      if (wall_gap(w.def, state_.position[i], m.radius[i]) < skin_) w.candidates.push_back(i);
      else history[i] = Vec3{};
    }
    w.contrib.assign(w.candidates.size(), Vec3{});
    w.contrib_point.assign(w.candidates.size(), Vec3{});
    w.displacement = Vec3{};
  }
  for (int k = 0; k < n_mesh_bodies(); ++k) rebuild_mesh_lists(k);
  ++rebuilds_;
}

// The force evaluation at the new time, as named stages (cf. MuJoCo's mj_forward). Each stage's inputs => outputs:
//   bond_forces           positions, velocities, bond memory, bond contact springs
//                         => bond memory, bond contact springs, broken flags, bond slots, break log
//   pair_forces           positions, velocities, neighbour pairs, pair springs => pair springs, pair slots
//   gather_forces         bond and pair slots, external forces, gravity => force, torque (overwritten)
//   wall_and_mesh_forces  positions, velocities, wall poses, mesh motions, wall and mesh histories
//                         => wall and mesh histories, force and torque (added), reactions, work
//   coupling_forces       the State => force, torque (added)
//   damp_forces           force, torque, velocities => force, torque (local damping)
// The bond and pair stages write only their own slots and springs; the gather sums the slots per particle in a
// fixed order, so nothing depends on the thread count.
void Simulation::compute_forces(double dt) {
  bond_forces(dt);
  pair_forces(dt);
  gather_forces();
  wall_and_mesh_forces(dt);
  coupling_forces(dt);
  damp_forces();
  state_.forces_evaluated = true;
}

// Bond forces: positions, velocities, bond memory, bond contact springs => bond memory, bond contact springs,
// broken flags, bond slots (bond_force_, bond_torque_), break log. One slot per bond: the parallel bond (vector
// kernel for whole blocks, the scalar law for the rest) plus the pair's Hertz–Mindlin contact where the spheres
// overlap, broken or not.
void Simulation::bond_forces(double dt) {
  const Model& m = *model_;
  State& s = state_;
  const int nb = m.n_bonds();
  const bool feedback = settings_.bond_torque_feedback;
  const bool damped_bonds = !damp_.empty();
  const bool scattered = !m.bond_strength_factor.empty();
  Vec3* contact_history = s.bond_contact_history.data();
  int new_breaks = 0;
  int first_scalar = 0;  // bonds before it were done by the vector kernel
  if (simd::kHasVectorKernel && settings_.vector_kernels) {
    const simd::BondSlots slots{bond_force_.data(), bond_torque_.data(), contact_history,
                                bond_mode_.data(), bond_point_.data(), damped_bonds ? damp_.data() : nullptr};
    auto rolling = [&](int b, const Vec3& nrm, double li, double lj, double f_n, Vec3& torque_i, Vec3& torque_j) {
      const int i = m.bond_i[b], j = m.bond_j[b];
      add_rolling_torques(m, s, i, j, m.coefficients(m.material[i], m.material[j]), nrm, li, lj, m.bond_r_eff[b],
                          f_n, dt, torque_i, torque_j);
    };
    new_breaks += simd::bond_blocks(m, s, slots, dt, feedback, rolling);
    first_scalar = nb - nb % simd::kLanes;
  }
#pragma omp parallel for schedule(static) reduction(+ : new_breaks) if (nb - first_scalar >= kParallelMin)
  for (int b = first_scalar; b < nb; ++b) {
    const int i = m.bond_i[b], j = m.bond_j[b];
    const bool intact = s.bond_broken[b] == 0;
    const BondDamping damp = damped_bonds ? damp_[b] : BondDamping{};
    BondMemory mem{s.bond_fn[b], s.bond_ft[b], s.bond_mn[b], s.bond_mt[b], s.bond_normal[b]};
    const BondKinematics k{s.position[i], s.position[j], s.velocity[i], s.velocity[j],
                           s.angular_velocity[i], s.angular_velocity[j], m.radius[i], m.radius[j]};
    // With bond-strength scatter each bond has its own strengths (Model::bond_constants); else its type's.
    const BondEvaluation ev =
        scattered ? evaluate_bond(m.bond_constants(b), m.bond_rest_length[b], damp, mem, k, dt, feedback)
                  : evaluate_bond(m.bond_types[m.bond_type[b]], m.bond_rest_length[b], damp, mem, k, dt, feedback);
    const double keep = intact ? 1.0 : 0.0;
    if (intact) {
      s.bond_fn[b] = mem.fn;
      s.bond_ft[b] = mem.ft;
      s.bond_mn[b] = mem.mn;
      s.bond_mt[b] = mem.mt;
      s.bond_normal[b] = mem.normal;
    }
    // The pair's Hertz–Mindlin contact where the spheres overlap, bonded or not (geometry from the bond).
    PairContact pc;
    if (ev.distance < m.radius[i] + m.radius[j]) {
      pc = touching_contact(m, s, i, j, ev.normal, ev.distance, m.bond_r_eff[b], m.bond_m_eff[b],
                            contact_history[b], dt);
    } else {
      Vec3& h = contact_history[b];
      if (!is_zero(h)) h = Vec3{};  // no store on the common path
    }
    bond_force_[b] = keep * ev.force_on_j + pc.force;
    bond_torque_[2 * b] = keep * ev.torque_on_i + pc.torque_i;
    bond_torque_[2 * b + 1] = keep * ev.torque_on_j + pc.torque_j;
    if (intact && ev.broken) {
      s.bond_broken[b] = 1;
      bond_mode_[b] = 1;  // classified when logged
      bond_point_[b] = ev.contact_point;
      ++new_breaks;
    }
  }
  if (new_breaks > 0) log_breaks();
}

// Pair forces: positions, velocities, neighbour pairs, pair springs (State::pair_history, aligned with the list)
// => pair springs, pair slots (pair_force_, pair_torque_). Hertz–Mindlin of the unbonded neighbour pairs, one
// slot per pair; a pair apart has its spring reset.
void Simulation::pair_forces(double dt) {
  const Model& m = *model_;
  const State& s = state_;
  const int np = neighbors_.n_pairs();
  const int* pi_ = neighbors_.pair_i.data();
  const int* pj_ = neighbors_.pair_j.data();
  Vec3* hist = state_.pair_history.data();
#pragma omp parallel for schedule(static) if (np >= kParallelMin)
  for (int k = 0; k < np; ++k) {
    const PairContact c = particle_contact(m, s, pi_[k], pj_[k], hist[k], dt);
    pair_force_[k] = c.force;
    pair_torque_[2 * k] = c.torque_i;
    pair_torque_[2 * k + 1] = c.torque_j;
  }
}

// Gather: bond and pair slots, external forces, gravity => force, torque (overwritten). Per particle in CSR order
// (bonds first, then pairs, each in ascending slot), so the sums do not depend on the thread count.
void Simulation::gather_forces() {
  const Model& m = *model_;
  State& s = state_;
  const int n = m.n_particles();
  const int* b_off = m.bond_offsets.data();
  const int* b_inc = m.bond_incidence.data();
  const int* p_off = neighbors_.offsets.data();
  const int* p_inc = neighbors_.incidence.data();
  const Vec3 g = settings_.gravity;
  const double* mass_scale = m.mass_scale.data();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int i = 0; i < n; ++i) {
    Vec3 f = s.external_force[i] + (m.mass[i] / mass_scale[i]) * g;
    Vec3 t;
    // Incidence entries are slot * 2 + role (0: the particle is i, 1: it is j): the force enters with the sign
    // -1 / +1 and the torque slot is the entry itself. Branch-free.
    for (int q = b_off[i]; q < b_off[i + 1]; ++q) {
      const int e = b_inc[q];
      f += static_cast<double>(2 * (e & 1) - 1) * bond_force_[e >> 1];
      t += bond_torque_[e];
    }
    for (int q = p_off[i]; q < p_off[i + 1]; ++q) {
      const int e = p_inc[q];
      f += static_cast<double>(2 * (e & 1) - 1) * pair_force_[e >> 1];
      t += pair_torque_[e];
    }
    s.force[i] = f;
    s.torque[i] = t;
  }
}

// Walls and meshes: positions, velocities, wall poses and velocities, mesh motions, wall and mesh histories
// => wall and mesh histories, force and torque of their candidates (added), reactions, work. One wall or body
// after another; within one, each candidate particle once (no races).
void Simulation::wall_and_mesh_forces(double dt) {
  for (int w = 0; w < n_walls(); ++w) wall_forces(w, dt);
  for (int k = 0; k < n_mesh_bodies(); ++k) mesh_forces(k, dt);
}

// Wall w: Hertz–Mindlin with R, m -> infinity; the tangential spring of particle p is State::wall_history[w][p].
void Simulation::wall_forces(int w, double dt) {
  const Model& m = *model_;
  State& s = state_;
  WallRuntime& wr = walls_[w];
  const Wall& def = wr.def;
  Vec3* history = s.wall_history[w].data();
  const int nc = static_cast<int>(wr.candidates.size());
  const int* cand = wr.candidates.data();
#pragma omp parallel for schedule(static) if (nc >= kParallelMin)
  for (int c = 0; c < nc; ++c) {
    const int p = cand[c];
    const WallContactGeometry wg = wall_contact(def, s.position[p], m.radius[p]);
    if (wg.overlap <= 0.0) {
      history[p] = Vec3{};
      wr.contrib[c] = Vec3{};
      continue;
    }
    const ContactCoefficients& cc = m.coefficients(m.material[p], def.material);
    const double lp = m.radius[p] - 0.5 * wg.overlap;
    const ContactGeometry geo{wg.normal, wg.overlap, m.radius[p], m.mass[p]};
    const Vec3 v_rel = (s.velocity[p] + cross(s.angular_velocity[p], (-lp) * wg.normal)) - def.velocity;
    const ContactForce cf = hertz_mindlin(cc, geo, v_rel, history[p], dt);
    Vec3 t = (-lp) * cross(wg.normal, cf.force);
    if (cc.rolling_friction > 0.0 && dt > 0.0)
      t += edem_rolling_torque(cc.rolling_friction, cf.normal_force, lp, s.angular_velocity[p], m.inertia[p], 1.0 / dt);
    s.force[p] += cf.force;
    s.torque[p] += t;
    wr.contrib[c] = cf.force;
    wr.contrib_point[c] = s.position[p] - lp * wg.normal;
  }
  Vec3 on_particles;
  for (int c = 0; c < nc; ++c) on_particles += wr.contrib[c];
  wr.reaction = -on_particles;
  wr.work += dot(on_particles, def.velocity) * dt;
}

// Couplings: the State => force, torque (added), in the order the couplings were added, from one thread.
void Simulation::coupling_forces(double dt) {
  for (auto& c : couplings_) c->apply(*model_, state_, dt);
}

// Damping: force, torque, velocities => force, torque. Local non-viscous damping (Cundall 1987), when on. Not on
// fixed particles: their motion is prescribed, and their force is the reaction a grip or support reads (a damped
// force of a moving grip read (1 + alpha) times its reaction, lab/tensile_test.h).
void Simulation::damp_forces() {
  if (settings_.local_damping <= 0.0) return;
  State& s = state_;
  const int n = s.n_particles();
  const double a = settings_.local_damping;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int i = 0; i < n; ++i) {
    if (s.fixed[i]) continue;
    s.force[i] = local_damping(s.force[i], s.velocity[i], a);
    s.torque[i] = local_damping(s.torque[i], s.angular_velocity[i], a);
  }
}

void Simulation::log_breaks() {
  const Model& m = *model_;
  State& s = state_;
  for (int b = 0; b < m.n_bonds(); ++b) {
    if (bond_mode_[b] == 0) continue;
    const BondStress st = bond_stress(m.bond_constants(b), {s.bond_fn[b], s.bond_ft[b], s.bond_mn[b], s.bond_mt[b], s.bond_normal[b]});
    BreakEvent e;
    e.time = s.time;
    e.bond = b;
    e.i = m.bond_i[b];
    e.j = m.bond_j[b];
    e.position = bond_point_[b];
    // A bond that broke with its stresses inside the criterion was lost to separation (BondParams).
    e.mode = !st.failed && m.bond_constants(b).separation_scale > 0.0 ? BreakMode::kSeparation : st.mode;
    e.sigma = st.sigma;
    e.tau = st.tau;
    breaks_.push_back(e);
    bond_mode_[b] = 0;
  }
}

void Simulation::add_coupling(std::shared_ptr<ParticleCoupling> coupling) {
  if (!coupling) throw std::invalid_argument("Simulation::add_coupling: null coupling");
  couplings_.push_back(std::move(coupling));
}

void Simulation::step() {
  if (!initialized_) initialize();
  const Model& m = *model_;
  State& s = state_;
  const int n = m.n_particles();
  const double dt = dt_, h = 0.5 * dt_;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int i = 0; i < n; ++i) {
    if (!s.fixed[i]) {
      s.velocity[i] += (h * m.inv_mass[i]) * s.force[i];
      s.angular_velocity[i] += (h * m.inv_inertia[i]) * s.torque[i];
    }
    s.position[i] += dt * s.velocity[i];
    s.orientation[i] = advance_orientation(s.orientation[i], s.angular_velocity[i], dt);
  }
  for (auto& w : walls_) {
    w.def.point += dt * w.def.velocity;
    w.displacement += dt * w.def.velocity;
  }
  s.time += dt;
  advance_meshes(dt);
  ++s.step;
  if (lists_stale()) {
    adapt_skin();
    rebuild_lists();
  }
  compute_forces(dt);
  // Second half kick, with the health check fused in (dem/health.h): one OR over the particles, exact for any
  // thread count; only a run that trips it pays for the scan that names the particle.
  const bool check = settings_.health.enabled;
  const double speed_per_radius = settings_.health.max_step_fraction / dt;
  int unhealthy = 0;
#pragma omp parallel for schedule(static) reduction(| : unhealthy) if (n >= kParallelMin)
  for (int i = 0; i < n; ++i) {
    if (!s.fixed[i]) {
      s.velocity[i] += (h * m.inv_mass[i]) * s.force[i];
      s.angular_velocity[i] += (h * m.inv_inertia[i]) * s.torque[i];
    }
    if (check) unhealthy |= particle_unhealthy(s, i, speed_per_radius * m.radius[i], domain_) ? 1 : 0;
  }
  if (unhealthy) {
    const std::optional<HealthProblem> p = find_health_problem(m, s, dt, domain_, settings_.health);
    if (p) throw InstabilityError(*p);
  }
}

void Simulation::run(std::int64_t steps) {
  for (std::int64_t k = 0; k < steps; ++k) step();
}

double Simulation::kinetic_energy() const {
  const Model& m = *model_;
  const State& s = state_;
  double k = 0.0;
  for (int i = 0; i < m.n_particles(); ++i)
    k += 0.5 * (m.mass[i] * norm2(s.velocity[i]) + m.inertia[i] * norm2(s.angular_velocity[i]));
  return k;
}

Energies Simulation::energies() const {
  const Model& m = *model_;
  const State& s = state_;
  Energies e;
  e.kinetic = kinetic_energy();
  for (int b = 0; b < m.n_bonds(); ++b) {
    if (s.bond_broken[b]) continue;
    const BondConstants& c = m.bond_constants(b);
    e.bond += bond_energy(c, {s.bond_fn[b], s.bond_ft[b], s.bond_mn[b], s.bond_mt[b], s.bond_normal[b]},
                          settings_.bond_torque_feedback);
  }
  auto hertz_energy = [&](int i, int j) {
    const double overlap = m.radius[i] + m.radius[j] - norm(s.position[j] - s.position[i]);
    if (overlap <= 0.0) return 0.0;
    const double r_eff = m.radius[i] * m.radius[j] / (m.radius[i] + m.radius[j]);
    return (8.0 / 15.0) * m.coefficients(m.material[i], m.material[j]).e_star * std::sqrt(r_eff) * std::pow(overlap, 2.5);
  };
  for (int k = 0; k < neighbors_.n_pairs(); ++k) e.contact += hertz_energy(neighbors_.pair_i[k], neighbors_.pair_j[k]);
  for (int b = 0; b < m.n_bonds(); ++b) e.contact += hertz_energy(m.bond_i[b], m.bond_j[b]);
  for (const auto& w : walls_) e.wall_work += w.work;
  for (const auto& mr : meshes_) e.wall_work += mr.work;
  return e;
}

double Simulation::engine_bytes() const {
  auto b = [](const auto& v) { return static_cast<double>(v.capacity() * sizeof(v[0])); };
  const State& s = state_;
  double t = b(bond_force_) + b(bond_torque_) + b(bond_mode_) + b(bond_point_) + b(pair_force_) + b(pair_torque_) +
             b(carried_history_) + b(position_at_build_) + b(damp_);
  t += b(s.bond_contact_history) + b(s.pair_i) + b(s.pair_j) + b(s.pair_history);
  for (const auto& h : s.wall_history) t += b(h);
  for (const auto& h : s.mesh_history) t += b(h);
  t += b(neighbors_.pair_i) + b(neighbors_.pair_j) + b(neighbors_.offsets) + b(neighbors_.incidence);
  for (const auto& w : walls_) t += b(w.candidates) + b(w.contrib) + b(w.contrib_point);
  for (const auto& mr : meshes_)
    t += b(mr.candidates) + b(mr.tri_offsets) + b(mr.tri_list) + b(mr.contrib) + b(mr.contrib_point) +
         b(mr.contrib_tri);
  return t;
}

std::uint64_t Simulation::state_hash() const {
  std::uint64_t h = 1469598103934665603ull;
  const State& s = state_;
  hash_value(h, s.time);
  hash_value(h, s.step);
  hash_bytes(h, s.position);
  hash_bytes(h, s.orientation);
  hash_bytes(h, s.velocity);
  hash_bytes(h, s.angular_velocity);
  hash_bytes(h, s.external_force);
  hash_bytes(h, s.fixed);
  hash_bytes(h, s.bond_fn);
  hash_bytes(h, s.bond_ft);
  hash_bytes(h, s.bond_mn);
  hash_bytes(h, s.bond_mt);
  hash_bytes(h, s.bond_normal);
  hash_bytes(h, s.bond_broken);
  hash_bytes(h, s.bond_contact_history);
  // Pair springs by key, the touching pairs only: the list's other pairs depend on the skin and the rebuilds.
  for (std::size_t k = 0; k < s.pair_history.size(); ++k) {
    if (is_zero(s.pair_history[k])) continue;
    hash_value(h, s.pair_i[k]);
    hash_value(h, s.pair_j[k]);
    hash_value(h, s.pair_history[k]);
  }
  for (const auto& w : s.wall_history) hash_bytes(h, w);
  for (const auto& mh : s.mesh_history) hash_bytes(h, mh);
  hash_bytes(h, s.force);
  hash_bytes(h, s.torque);
  return h;
}

}  // namespace stalklab::dem
