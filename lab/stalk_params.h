// The stalk parameter file: which stalk "the default stalk" is.
//
// `stalklab calibrate` writes it (calibration/stalk.toml in the source tree, committed); every protocol and
// scenario starts from it unless given another file (--stalk FILE) or explicit options. Without a file the
// built-in values of dem::StalkSpec are used: the source paper's EDEM-calibrated bond set, which is not
// calibrated for StalkLab's packing (docs/validation/edem_crosscheck.md), and every run says so.
//
// Format (TOML; units are in the key names; every key optional, absent keys keep the built-in value):
//
//   [stalk]
//   diameter_mm = 3.68
//   length_mm = 43.84
//   particle_radius_mm = 0.2
//   packing = "random"              # fcc | random
//   seed = 1                        # random packing
//   radius_spread = 0.1             # random packing: radii uniform in r (1 +- spread)
//   solid_fraction = 0.58           # random packing target
//   taper = 0.0                     # optional: D(x) = D (1 + t (x/L - 1/2)), -1 < t < 1 (0: a cylinder)
//   ovality = 0.0                   # optional: elliptical section, 0 <= e < 0.5 (0: round): semi-axes
//                                   #   D/2 sqrt((1+e)/(1-e)) along y, D/2 sqrt((1-e)/(1+e)) along z (the area kept)
//   weibull_modulus = 0             # optional: bond-strength scatter, each bond's sigma_max and tau_max times a
//                                   #   mean-1 Weibull factor of this modulus: 0 (none) or 0.5 to 1000
//   weibull_seed = 1                # its seed (independent of the packing's)
//
//   [bond]                          # bonds of runs with bond torque feedback on (the default)
//   normal_stiffness_N_per_m3 = 7.201e11
//   shear_stiffness_N_per_m3 = 2.379e11
//   tensile_strength_Pa = 5.937e8
//   shear_strength_Pa = 2.354e9
//   radius_mm = 0.164
//
//   [rind]                          # optional: the rind's own bond population (both factors 1: homogeneous)
//   thickness_mm = 0.3              # particles reaching this close to the surface are rind
//   stiffness_factor = 1.0          # bonds between two rind particles: k_n, k_t times this
//   strength_factor = 1.0           # ... and sigma_max, tau_max times this (of whichever bond set the run uses)
//
//   [axial]                         # optional: fibre bonds along the stalk axis (angle 0: none, isotropic)
//   angle_deg = 30                  # bonds within this angle of the axis are axial
//   normal_stiffness_factor = 1.0   # axial bonds: k_n times this
//   tensile_strength_factor = 1.0   # axial bonds: sigma_max times this (k_t, tau_max unchanged)
//
//   [bond_feedback_off]             # optional: the bond set calibrated with torque feedback off
//   ...same keys as [bond]; absent keys take [bond]'s values
//
//   [calibration]                   # provenance (free-form keys, shown in run summaries), not read back
//
// Errors name FILE:table.key (and the line) and what would be valid.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "dem/stalk_builder.h"

namespace stalklab::config {
class Reader;
}

namespace stalklab::lab {

class StalkParamsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct StalkParameters {
  dem::StalkSpec spec;                         // bonds for torque feedback on
  std::optional<dem::BondParams> bond_feedback_off;
  std::map<std::string, std::string> provenance;  // [calibration] keys, as text
  std::string source = "built-in";             // the file read, or "built-in"
  // The stalk for a run with bond torque feedback on or off.
  dem::StalkSpec for_feedback(bool torque_feedback) const;
};

// Parses a stalk parameter file over `base` (the values of absent keys). `source_name` labels messages.
StalkParameters parse_stalk_toml(std::string_view text, const std::string& source_name,
                                 const StalkParameters& base = {});
StalkParameters load_stalk_toml(const std::filesystem::path& path, const StalkParameters& base = {});
// Reads the keys of a [stalk] table (geometry, packing and the model extensions above) over `spec`, for the parameter file and for a
// design file's [stalk] table; the caller finishes the reader. Returns whether any of the keys was given. Throws
// config::ConfigError.
bool read_stalk_table(const config::Reader& r, dem::StalkSpec& spec);
// The file text for a parameter set (full precision; [calibration] from `provenance`).
std::string to_stalk_toml(const StalkParameters& params, const std::string& header_comment);

// Where the default stalk comes from: $STALKLAB_STALK when set, else calibration/stalk.toml of the source tree.
std::filesystem::path default_stalk_file();
// The default stalk parameters, read once per process (throws StalkParamsError for a bad file; a missing
// default file gives the built-in set, a missing $STALKLAB_STALK file is an error).
const StalkParameters& default_stalk_parameters();
dem::StalkSpec default_stalk(bool torque_feedback = true);

}  // namespace stalklab::lab
