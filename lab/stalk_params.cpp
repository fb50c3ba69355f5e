#include "lab/stalk_params.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <vector>

#include <toml++/toml.h>

#include "config/reader.h"
#include "dem/constants.h"
#include "common/units.h"

namespace stalklab::lab {
namespace fs = std::filesystem;

namespace {

using config::Reader;

// A plain number key of the parameter file: its unit is in its name.
struct NumberKey {
  const char* key;
  double scale;       // file value * scale = SI
  const char* valid;  // for messages
  double min_value;   // exclusive lower bound (SI)
};

// Sets `out` [SI] when the key is given; refuses a value at or below the key's bound.
void read_number(const Reader& r, const NumberKey& k, double& out) {
  if (const auto q = r.number(k.key, k.scale, k.valid)) out = r.above(*q, k.min_value, k.valid);
}

const NumberKey kBondKeys[] = {
    {"normal_stiffness_N_per_m3", 1.0, "> 0 N/m^3", 0.0},
    {"shear_stiffness_N_per_m3", 1.0, ">= 0 N/m^3", -1e-300},
    {"tensile_strength_Pa", 1.0, "> 0 Pa", 0.0},
    {"shear_strength_Pa", 1.0, "> 0 Pa", 0.0},
    {"radius_mm", 1e-3, "> 0 mm", 0.0},
};

void read_bond(const Reader& r, dem::BondParams& b) {
  double* fields[] = {&b.normal_stiffness, &b.shear_stiffness, &b.tensile_strength, &b.shear_strength, &b.radius};
  for (int i = 0; i < 5; ++i) read_number(r, kBondKeys[i], *fields[i]);
  // EDEM-compatibility options (dem/bond_law.h), absent from files that do not use them.
  if (const auto c = r.string("normal_criterion", {"signed", "axial_magnitude"}))
    b.normal_criterion = *c == "axial_magnitude" ? dem::NormalCriterion::kAxialMagnitude : dem::NormalCriterion::kSigned;
  if (const auto q = r.number("separation_loss_scale", 1.0, "0 (off) or 1 <= scale < 2")) {
    b.separation_loss_scale = r.finite(*q);
    if (!(b.separation_loss_scale == 0.0 || (b.separation_loss_scale >= 1.0 && b.separation_loss_scale < 2.0)))
      r.out_of_range(*q, "0 (off) or 1 <= scale < 2");
  }
  r.finish();
  if (b.shear_stiffness < 0.0) b.shear_stiffness = 0.0;
  b.radius_scale = 0.0;  // the file gives R_B in absolute terms
}

std::string full(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  std::string s = buf;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a TOML float, not an integer
  return s;
}

void write_bond(std::ostringstream& os, const dem::BondParams& b) {
  os << "normal_stiffness_N_per_m3 = " << full(b.normal_stiffness) << "\n"
     << "shear_stiffness_N_per_m3 = " << full(b.shear_stiffness) << "\n"
     << "tensile_strength_Pa = " << full(b.tensile_strength) << "\n"
     << "shear_strength_Pa = " << full(b.shear_strength) << "\n"
     << "radius_mm = " << full(b.radius * 1e3) << "\n";
  if (b.normal_criterion == dem::NormalCriterion::kAxialMagnitude) os << "normal_criterion = \"axial_magnitude\"\n";
  if (b.separation_loss_scale != 0.0) os << "separation_loss_scale = " << full(b.separation_loss_scale) << "\n";
}

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

}  // namespace

dem::StalkSpec StalkParameters::for_feedback(bool torque_feedback) const {
  dem::StalkSpec s = spec;
  if (!torque_feedback && bond_feedback_off) s.bond = *bond_feedback_off;
  return s;
}

bool read_stalk_table(const config::Reader& r, dem::StalkSpec& spec) {
  const std::size_t first = r.looked_up().size();
  read_number(r, {"diameter_mm", 1e-3, "> 0 mm", 0.0}, spec.diameter);
  read_number(r, {"length_mm", 1e-3, "> 0 mm", 0.0}, spec.length);
  read_number(r, {"particle_radius_mm", 1e-3, "> 0 mm", 0.0}, spec.particle_radius);
  if (const auto packing = r.string("packing", {"fcc", "random"}))
    spec.packing = *packing == "fcc" ? dem::Packing::kFcc : dem::Packing::kRandomDense;
  if (const auto seed = r.integer("seed", 0)) spec.seed = static_cast<std::uint64_t>(*seed);
  read_number(r, {"radius_spread", 1.0, "0 <= spread < 0.5", -1e-300}, spec.radius_spread);
  read_number(r, {"solid_fraction", 1.0, "0.2 < phi <= 0.64", 0.2}, spec.solid_fraction);
  if (spec.radius_spread < 0.0) spec.radius_spread = 0.0;
  // The model extensions (dem::StalkSpec: taper, ovality, bond-strength scatter), each off at 0.
  if (const auto q = r.number("taper", 1.0, "-1 < t < 1 (0: none)"))
    spec.taper = r.within(*q, std::nextafter(-1.0, 0.0), std::nextafter(1.0, 0.0), "-1 < t < 1 (0: none)");
  if (const auto q = r.number("ovality", 1.0, "0 <= e < 0.5 (0: round)"))
    spec.ovality = r.within(*q, 0.0, std::nextafter(0.5, 0.0), "0 <= e < 0.5 (0: round)");
  if (const auto q = r.number("weibull_modulus", 1.0, "0 (no scatter) or 0.5 <= m <= 1000")) {
    spec.strength_weibull_modulus = r.within(*q, 0.0, 1e3, "0 (no scatter) or 0.5 <= m <= 1000");
    if (spec.strength_weibull_modulus > 0.0 && spec.strength_weibull_modulus < 0.5)
      r.fail("weibull_modulus", "out of range (valid: 0 (no scatter) or 0.5 <= m <= 1000)");
  }
  if (const auto seed = r.integer("weibull_seed", 0)) spec.strength_weibull_seed = static_cast<std::uint64_t>(*seed);
  const std::vector<std::string>& keys = r.looked_up();
  return std::any_of(keys.begin() + static_cast<std::ptrdiff_t>(first), keys.end(),
                     [&](const std::string& k) { return r.has(k); });
}

namespace {

StalkParameters read_stalk_file(const Reader& top, const StalkParameters& base) {
  StalkParameters p = base;
  p.source = top.source();
  p.provenance.clear();
  const std::optional<Reader> stalk = top.table("stalk");
  const std::optional<Reader> fine_zone = top.table("fine_zone");
  const std::optional<Reader> bond = top.table("bond");
  const std::optional<Reader> rind = top.table("rind");
  const std::optional<Reader> axial = top.table("axial");
  const std::optional<Reader> bond_feedback_off = top.table("bond_feedback_off");
  const std::optional<Reader> calibration = top.table("calibration");
  top.finish();
  if (stalk) {
    (void)read_stalk_table(*stalk, p.spec);
    stalk->finish();
  }
  if (const std::optional<Reader>& r = fine_zone) {
    read_number(*r, {"particle_radius_mm", 1e-3, "> 0 mm, below [stalk] particle_radius_mm", 0.0}, p.spec.fine_radius);
    read_number(*r, {"width_mm", 1e-3, "> 0 mm", 0.0}, p.spec.fine_width);
    read_number(*r, {"transition_mm", 1e-3, ">= 0 mm (0: a sharp change)", -1e-300}, p.spec.fine_transition);
    read_number(*r, {"centre_mm", 1e-3, ">= 0 mm (default: mid-length)", -1e-300}, p.spec.fine_centre);
    read_number(*r, {"mass_scaling", 1.0, "0 (none) to 1 (the zone's time step equals the coarse body's)", -1e-300},
                p.spec.fine_mass_scaling);
    if (const auto w = r->string("protocols", {"all", "cutting"})) p.spec.fine_zone_cutting_only = *w == "cutting";
    r->finish();
    if (p.spec.fine_mass_scaling > 1.0)
      r->fail("mass_scaling", "must lie in [0, 1] (1: the zone's time step equals the coarse body's)");
    if (!(p.spec.fine_radius < p.spec.particle_radius))
      r->fail("particle_radius_mm", "must be below [stalk] particle_radius_mm = " + full(p.spec.particle_radius * 1e3));
    if (p.spec.packing != dem::Packing::kRandomDense)
      r->fail("particle_radius_mm", "a fine zone needs [stalk] packing = \"random\"");
    if (!(p.spec.fine_width + 2.0 * p.spec.fine_transition <= p.spec.length))
      r->fail("width_mm", "width_mm + 2 transition_mm must not exceed [stalk] length_mm = " + full(p.spec.length * 1e3));
    if (p.spec.fine_centre > p.spec.length)
      r->fail("centre_mm", "must lie within the stalk, 0 to [stalk] length_mm = " + full(p.spec.length * 1e3));
  }
  if (bond) read_bond(*bond, p.spec.bond);
  if (const std::optional<Reader>& r = rind) {
    read_number(*r, {"thickness_mm", 1e-3, ">= 0 mm", -1e-300}, p.spec.rind_thickness);
    read_number(*r, {"stiffness_factor", 1.0, "0 < factor < 1000", 0.0}, p.spec.rind_stiffness_factor);
    read_number(*r, {"strength_factor", 1.0, "0 < factor < 1000", 0.0}, p.spec.rind_strength_factor);
    r->finish();
    if (p.spec.rind_thickness < 0.0) p.spec.rind_thickness = 0.0;
  }
  if (const std::optional<Reader>& r = axial) {
    double deg = units::degrees(p.spec.axial_bond_angle);
    read_number(*r, {"angle_deg", 1.0, "0 (none) or 0 < angle < 90 deg", -1e-300}, deg);
    read_number(*r, {"normal_stiffness_factor", 1.0, "0 < factor < 1000", 0.0}, p.spec.axial_normal_stiffness_factor);
    read_number(*r, {"tensile_strength_factor", 1.0, "0 < factor < 1000", 0.0}, p.spec.axial_tensile_strength_factor);
    r->finish();
    if (!(deg < 90.0)) r->fail("angle_deg", "out of range (valid: 0 (none) or 0 < angle < 90 deg)");
    p.spec.axial_bond_angle = units::radians(std::max(0.0, deg));
  }
  if (bond_feedback_off) {
    dem::BondParams off = p.spec.bond;
    read_bond(*bond_feedback_off, off);
    p.bond_feedback_off = off;
  }
  if (calibration) {
    // Free-form provenance: every key is taken as text.
    for (const auto& [key, n] : calibration->entries()) {
      std::ostringstream os;
      if (n->is_string()) os << *n->value<std::string>();
      else if (n->is_number()) os << *n->value<double>();
      else if (n->is_boolean()) os << (*n->value<bool>() ? "true" : "false");
      else continue;
      p.provenance[key] = os.str();
    }
  }
  return p;
}

}  // namespace

StalkParameters parse_stalk_toml(std::string_view text, const std::string& source_name, const StalkParameters& base) {
  StalkParameters p;
  try {
    const toml::table root = config::parse_toml(text, source_name);
    p = read_stalk_file(Reader(root, source_name), base);
  } catch (const config::ConfigError& e) {
    throw StalkParamsError(e.what());
  }
  try {
    p.spec.validate();
    if (p.bond_feedback_off) p.bond_feedback_off->validate();
  } catch (const std::invalid_argument& e) {
    throw StalkParamsError(source_name + ": " + e.what());
  }
  return p;
}

StalkParameters load_stalk_toml(const fs::path& path, const StalkParameters& base) {
  // A folder or a device (a design's `file = "."`, "/dev/zero") opens as a stream too: it read as an empty file
  // (the built-in stalk, silently) or never ended.
  std::error_code ec;
  if (fs::exists(path, ec) && !fs::is_regular_file(path, ec))
    throw StalkParamsError(path.string() + ": not a regular file; give a stalk parameter file (TOML, like "
                           "calibration/stalk.toml)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StalkParamsError(path.string() + ": cannot read the stalk parameter file");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_stalk_toml(os.str(), path.string(), base);
}

std::string to_stalk_toml(const StalkParameters& p, const std::string& header_comment) {
  std::ostringstream os;
  std::istringstream lines(header_comment);
  for (std::string line; std::getline(lines, line);) os << "# " << line << "\n";
  const dem::StalkSpec& s = p.spec;
  os << "\n[stalk]\n"
     << "diameter_mm = " << full(s.diameter * 1e3) << "\n"
     << "length_mm = " << full(s.length * 1e3) << "\n"
     << "particle_radius_mm = " << full(s.particle_radius * 1e3) << "\n"
     << "packing = \"" << (s.packing == dem::Packing::kFcc ? "fcc" : "random") << "\"\n"
     << "seed = " << s.seed << "\n"
     << "radius_spread = " << full(s.radius_spread) << "\n"
     << "solid_fraction = " << full(s.solid_fraction) << "\n";
  if (s.taper != 0.0) os << "taper = " << full(s.taper) << "  # D(x) = D (1 + t (x/L - 1/2))\n";
  if (s.ovality != 0.0) os << "ovality = " << full(s.ovality) << "  # elliptical section, area kept\n";
  if (s.has_strength_scatter())
    os << "weibull_modulus = " << full(s.strength_weibull_modulus) << "  # bond-strength scatter\n"
       << "weibull_seed = " << s.strength_weibull_seed << "\n";
  if (s.has_fine_zone()) {
    os << "\n[fine_zone]  # a slab packed finer; its bonds keep the modulus (R_B x lambda, k_n, k_t / lambda)\n"
       << "particle_radius_mm = " << full(s.fine_radius * 1e3) << "\n"
       << "width_mm = " << full(s.fine_width * 1e3) << "\n"
       << "transition_mm = " << full(s.fine_transition * 1e3) << "\n";
    if (s.fine_centre >= 0.0) os << "centre_mm = " << full(s.fine_centre * 1e3) << "\n";
    if (s.fine_mass_scaling > 0.0) os << "mass_scaling = " << full(s.fine_mass_scaling) << "\n";
    if (s.fine_zone_cutting_only)
      os << "protocols = \"cutting\"  # built where a blade cuts (shear, pick, compare); bend and tensile: coarse\n";
  }
  os << "\n[bond]  # bond torque feedback on\n";
  write_bond(os, s.bond);
  if (s.has_rind_bonds()) {
    os << "\n[rind]  # bonds between two rind particles: factors on the run's bond set\n"
       << "thickness_mm = " << full(s.rind_thickness * 1e3) << "\n"
       << "stiffness_factor = " << full(s.rind_stiffness_factor) << "\n"
       << "strength_factor = " << full(s.rind_strength_factor) << "\n";
  }
  if (s.has_axial_bonds()) {
    os << "\n[axial]  # fibre bonds within angle_deg of the stalk axis: factors on k_n and sigma_max\n"
       << "angle_deg = " << full(units::degrees(s.axial_bond_angle)) << "\n"
       << "normal_stiffness_factor = " << full(s.axial_normal_stiffness_factor) << "\n"
       << "tensile_strength_factor = " << full(s.axial_tensile_strength_factor) << "\n";
  }
  if (p.bond_feedback_off) {
    os << "\n[bond_feedback_off]\n";
    write_bond(os, *p.bond_feedback_off);
  }
  if (!p.provenance.empty()) {
    os << "\n[calibration]\n";
    for (const auto& [k, v] : p.provenance) os << k << " = " << toml_string(v) << "\n";
  }
  return os.str();
}

fs::path default_stalk_file() {
  if (const char* env = std::getenv("STALKLAB_STALK"); env && *env) return fs::path(env);
  return fs::path(STALKLAB_SOURCE_DIR) / "calibration" / "stalk.toml";
}

const StalkParameters& default_stalk_parameters() {
  static std::once_flag once;
  static StalkParameters params;
  std::call_once(once, [] {
    const fs::path file = default_stalk_file();
    const bool from_env = std::getenv("STALKLAB_STALK") && *std::getenv("STALKLAB_STALK");
    std::error_code ec;
    if (fs::exists(file, ec) || from_env) {
      params = load_stalk_toml(file);
    } else {
      params = StalkParameters{};
      params.source = "built-in (paper's EDEM bond set; " + file.string() + " not found)";
    }
  });
  return params;
}

dem::StalkSpec default_stalk(bool torque_feedback) { return default_stalk_parameters().for_feedback(torque_feedback); }

}  // namespace stalklab::lab
