// A run that goes wrong says so. The integrator checks every particle once per step, fused into its last loop
// (Simulation::step): a non-finite position, velocity or force, a particle that moved more than a fraction of its
// radius in one step, or one outside the run's domain stops the run at once with an InstabilityError naming the
// step, the time, the particle and the likely cause. None of these happens in a stable run: the time step is
// chosen so that no particle moves more than a small part of its radius per step (the contact detection, the
// neighbour list's skin and the explicit integration of the stiffest spring all assume it), and the tools move at
// well under a metre per second.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "dem/model.h"
#include "dem/state.h"
#include "dem/vec3.h"

namespace stalklab::dem {

struct HealthSettings {
  bool enabled = true;
  // Largest move of a particle in one step, as a fraction of its radius (|v| dt <= f r).
  double max_step_fraction = 0.5;
  // The domain: the initial particles' bounding box grown on every side by this many times its largest side,
  // and by at least kMinDomainMargin. A fragment cut free may fly off at a few m/s (or fall with the fruit), but
  // in a run of tenths of a second it stays well inside a metre; a particle beyond has been flung out.
  double domain_factor = 10.0;
  void validate() const;
};
inline constexpr double kMinDomainMargin = 1.0;  // [m]

struct HealthDomain {
  Vec3 lo, hi;                          // [m]
  bool contains(const Vec3& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
};
HealthDomain health_domain(const State& initial, const HealthSettings& settings);

// True when particle i breaks one of the checks; max_speed = max_step_fraction r_i / dt [m/s]. Cheap: the
// integrator calls it for every particle every step.
inline bool particle_unhealthy(const State& s, int i, double max_speed, const HealthDomain& domain) {
  const Vec3& x = s.position[i];
  const Vec3& v = s.velocity[i];
  const Vec3& f = s.force[i];
  const double sum = x.x + x.y + x.z + v.x + v.y + v.z + f.x + f.y + f.z;  // NaN or inf if any is
  return !std::isfinite(sum) || !domain.contains(x) || dot(v, v) > max_speed * max_speed;
}

struct HealthProblem {
  std::int64_t step = 0;
  double time = 0.0;                    // [s]
  ParticleIndex particle = kNone;
  std::string what;                     // what was found, with the numbers
  std::string cause;                    // the likely cause and what to try
};

// The first particle (lowest index) that breaks a check, described; none when all pass.
std::optional<HealthProblem> find_health_problem(const Model& model, const State& s, double dt,
                                                 const HealthDomain& domain, const HealthSettings& settings);

class InstabilityError : public std::runtime_error {
 public:
  explicit InstabilityError(HealthProblem problem);
  const HealthProblem& problem() const { return problem_; }

 private:
  HealthProblem problem_;
};

}  // namespace stalklab::dem
