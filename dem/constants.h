// Named physical and numerical constants of the engine. No literal of this kind appears inside a force law.
#pragma once

#include "common/units.h"

namespace stalklab::dem {

inline constexpr double kPi = units::kPi;

// EDEM Hertz–Mindlin damping prefactor 2*sqrt(5/6) (EDEM Theory Reference Guide; Tsuji et al. 1992).
inline constexpr double kHertzDampingFactor = 1.8257418583505538;  // 2 * sqrt(5/6)

// Rayleigh time step: T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766)  (EDEM; Li et al. 2005).
inline constexpr double kRayleighNuSlope = 0.1631;
inline constexpr double kRayleighOffset = 0.8766;

// Hertz contact duration of an elastic impact: t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5)  (Johnson 1985, §11.4).
inline constexpr double kHertzDurationFactor = 2.868265699194853;

// A sphere's moment of inertia is kSphereInertiaFactor * m r^2.
inline constexpr double kSphereInertiaFactor = 0.4;

// Below this angular speed [rad/s] the EDEM rolling torque (which needs the direction of omega) is not applied.
inline constexpr double kRollingOmegaFloor = 1e-9;

// Loops shorter than this run on one thread: below it the fork/join costs more than the work. Results do not
// depend on it (every loop is deterministic for any thread count).
inline constexpr int kParallelMin = 1024;

}  // namespace stalklab::dem
