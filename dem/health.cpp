#include "dem/health.h"

#include <algorithm>
#include <sstream>

namespace stalklab::dem {

void HealthSettings::validate() const {
  if (!(max_step_fraction > 0.0 && max_step_fraction <= 10.0))
    throw std::invalid_argument("simulation.health.max_step_fraction = " + std::to_string(max_step_fraction) +
                                " is invalid (valid: 0 < f <= 10)");
  if (!(domain_factor >= 1.0 && std::isfinite(domain_factor)))
    throw std::invalid_argument("simulation.health.domain_factor = " + std::to_string(domain_factor) +
                                " is invalid (valid: >= 1, finite)");
}

HealthDomain health_domain(const State& initial, const HealthSettings& settings) {
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  if (!initial.position.empty()) lo = hi = initial.position[0];
  for (const Vec3& p : initial.position) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  const double side = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  const double margin = std::max(kMinDomainMargin, settings.domain_factor * side);
  return {{lo.x - margin, lo.y - margin, lo.z - margin}, {hi.x + margin, hi.y + margin, hi.z + margin}};
}

namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::string text(const Vec3& v) {
  std::ostringstream o;
  o << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return o.str();
}

}  // namespace

std::optional<HealthProblem> find_health_problem(const Model& model, const State& s, double dt,
                                                 const HealthDomain& domain, const HealthSettings& settings) {
  const int n = s.n_particles();
  const double speed_per_radius = settings.max_step_fraction / dt;
  for (int i = 0; i < n; ++i) {
    const double max_speed = speed_per_radius * model.radius[i];
    if (!particle_unhealthy(s, i, max_speed, domain)) continue;
    HealthProblem p;
    p.step = s.step;
    p.time = s.time;
    p.particle = i;
    std::ostringstream what, cause;
    const Vec3 &x = s.position[i], &v = s.velocity[i], &fo = s.force[i];
    const bool overflow = !std::isfinite(x.x + x.y + x.z + v.x + v.y + v.z + fo.x + fo.y + fo.z);
    if (!finite(fo) || !finite(x) || !finite(v)) {
      what << "particle " << i << " has a non-finite " << (!finite(s.force[i]) ? "force " + text(s.force[i])
                                                          : !finite(s.position[i]) ? "position " + text(s.position[i])
                                                                                   : "velocity " + text(s.velocity[i]));
      cause << "a force law met a degenerate configuration (two particles at one point, a zero-length bond) or the "
               "run had already diverged; check the inputs and the time step";
    } else if (overflow) {
      what << "particle " << i << " has a position, velocity or force near the largest double: position "
           << text(x) << " m, velocity " << text(v) << " m/s, force " << text(fo) << " N";
      cause << "the run diverged; check the time step and the stiffnesses";
    } else if (!domain.contains(s.position[i])) {
      what << "particle " << i << " left the domain: at " << text(s.position[i]) << " m, outside "
           << text(domain.lo) << " to " << text(domain.hi) << " m";
      cause << "it was flung out of the run: an overlap resolved too violently (a tool or particle placed inside "
               "the stalk) or a diverging run";
    } else {
      what << "particle " << i << " moves at " << norm(s.velocity[i]) << " m/s, more than "
           << settings.max_step_fraction << " of its radius (" << model.radius[i] << " m) per step of " << dt
           << " s (" << max_speed << " m/s)";
      cause << "the integration diverged: the time step is too large for the forces (a stiffness, a mass scaling "
               "or a tool speed beyond what the step was chosen for), or two bodies overlap deeply";
    }
    p.what = what.str();
    p.cause = cause.str();
    return p;
  }
  return std::nullopt;
}

namespace {

std::string describe(const HealthProblem& p) {
  std::ostringstream o;
  o << "the run went unstable at step " << p.step << " (t = " << p.time << " s): " << p.what << "; likely cause: "
    << p.cause;
  return o.str();
}

}  // namespace

InstabilityError::InstabilityError(HealthProblem problem)
    : std::runtime_error(describe(problem)), problem_(std::move(problem)) {}

}  // namespace stalklab::dem
