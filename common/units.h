// Units at StalkLab's boundaries. The engine works in SI (m, kg, s, N, Pa, rad); files, command lines and reports
// speak the units a user reads off a drawing (mm, degrees, mm/s). A value is converted once, where it enters or
// leaves, through these names: no other spelling of pi, of pi/180 or of the millimetre appears in the code.
//
// radians(d) is d * pi / 180 and degrees(r) is r * 180 / pi, the order of operations every stored default and
// summary was computed with; a constant multiplied by kDegree (d * (pi / 180)) can differ from radians(d) in the
// last bit, so each site keeps the form its results were computed with (tool files and command-line angle
// overrides multiply by kDegree).
#pragma once

#include <numbers>

namespace stalklab::units {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDegree = kPi / 180.0;   // [rad] one degree
inline constexpr double kMm = 1e-3;              // [m] one millimetre (also [m/s] per mm/s)
inline constexpr double kPerMm = 1e3;            // [1/m] millimetres per metre
inline constexpr double kDegreesPerRadian = 180.0 / kPi;

constexpr double radians(double degrees_value) { return degrees_value * kPi / 180.0; }
constexpr double degrees(double radians_value) { return radians_value * 180.0 / kPi; }
constexpr double mm(double millimetres) { return millimetres * kMm; }     // [m]
constexpr double to_mm(double metres) { return metres * kPerMm; }         // [mm]

}  // namespace stalklab::units
