#include "lab/design_file.h"

#include <algorithm>
#include <cmath>
#include <variant>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include <toml++/toml.h>

#include "config/reader.h"
#include "effectors/tool_toml.h"
#include "lab/stalk_params.h"

namespace stalklab::lab {
namespace fs = std::filesystem;

namespace {

using config::Reader;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A number in [lo, hi] (inclusive) when the key is given; scale converts the file's unit to SI.
void bounded(const Reader& r, const char* key, double scale, double lo, double hi, const char* valid, double& out) {
  if (const auto q = r.number(key, scale, valid)) out = r.within(*q, lo, hi, valid);
}

void read_stalk(const std::optional<Reader>& t, const std::string& source, const fs::path& base_dir, Design& d) {
  StalkParameters params;
  bool feedback = true;
  if (t) {
    const Reader& r = *t;
    const std::string file = r.string("file").value_or("");
    feedback = r.boolean("torque_feedback").value_or(feedback);
    if (file.empty()) {
      params = default_stalk_parameters();
    } else {
      fs::path p(file);
      if (p.is_relative()) p = base_dir / p;
      if (!fs::exists(p)) r.fail("file", "no such file '" + p.string() + "'");
      try {
        params = load_stalk_toml(p);
      } catch (const StalkParamsError& e) {  // the stalk file's own error, under the design's key
        r.fail("file", e.what());
      }
    }
    // The geometry keys are those of the parameter file's [stalk] table, read by the same code over the file's
    // values.
    bool overrides = read_stalk_table(r, params.spec);
    // The cutting zone's centre, given: the zone stays there instead of following the tools' paths
    // (lab/cutting_zone.h).
    double centre = -1.0;
    bounded(r, "fine_zone_centre_mm", 1e-3, 0.0, params.spec.length, "0 to the stalk's length [mm]", centre);
    if (centre >= 0.0) {
      if (!params.spec.has_fine_zone())
        r.fail("fine_zone_centre_mm", "the stalk has no fine zone to place (its parameter file has no [fine_zone])");
      params.spec.fine_centre = centre;
      overrides = true;
    }
    r.finish();
    if (overrides) {
      try {
        params.spec.validate();
        if (params.bond_feedback_off) params.bond_feedback_off->validate();
      } catch (const std::invalid_argument& e) {
        throw DesignError(source + ": " + e.what());
      }
      params.source += " (" + source + " [stalk] overrides)";
    }
  } else {
    params = default_stalk_parameters();
  }
  d.spec.stalk = params.for_feedback(feedback);
  d.spec.bond_torque_feedback = feedback;
  d.stalk_source = params.source;
  const auto v = params.provenance.find("verified");
  d.stalk_verified = v == params.provenance.end() || v->second == "yes";
  if (!d.stalk_verified) {
    const auto what = params.provenance.find("verification");
    d.stalk_source += " [calibration NOT verified: " +
                      (what == params.provenance.end() ? std::string("?") : what->second) + "]";
  }
}

void read_scenario(const Reader& r, PickingSpec& s) {
  bounded(r, "gravity", 1.0, 0.0, 1000.0, "0 to 1000 m/s^2", s.gravity);
  bounded(r, "vine_hold_mm", 1e-3, 1e-6, 0.5 * s.stalk.length, "> 0 mm, below half the stalk length", s.vine_hold_length);
  bounded(r, "max_time_ms", 1e-3, 1e-6, 10.0, "> 0 ms, at most 10 s", s.max_time);
  bounded(r, "settle_ms", 1e-3, 0.0, 10.0, "0 ms to 10 s (below max_time_ms)", s.settle_time);
  bounded(r, "observe_after_severance_ms", 1e-3, 0.0, 10.0, "0 ms to 10 s", s.observe_after_severance);
  bounded(r, "local_damping", 1.0, 0.0, 0.99, "0 to 0.99", s.local_damping);
  bounded(r, "dt_s", 1.0, 0.0, 1e-3, "0 (automatic) to 1e-3 s", s.dt);
  double points = s.curve_points;
  bounded(r, "curve_points", 1.0, 10.0, 1e6, "10 to 1e6", points);
  s.curve_points = static_cast<int>(points);
  r.finish();
}

void read_fruit(const Reader& r, PickingSpec& s) {
  if (const auto enabled = r.boolean("enabled")) s.with_fruit = *enabled;
  bounded(r, "mass_g", 1e-3, 1e-6, 10.0, "> 0 g, at most 10 kg", s.fruit.mass);
  if (const auto v = r.vector3("semi_axes_mm", 1e-3)) s.fruit.semi_axes = v->si;
  bounded(r, "attach_mm", 1e-3, 1e-6, 0.5 * s.stalk.length, "> 0 mm, below half the stalk length", s.fruit_attach_length);
  bounded(r, "attach_stiffness_N_per_m", 1.0, 0.0, 1e12, "0 (from the bond) to 1e12 N/m", s.fruit.attach_stiffness);
  bounded(r, "substep_us", 1e-6, 1e-9, 1e-3, "> 0 us, at most 1000 us", s.fruit.substep);
  bounded(r, "friction", 1.0, 0.0, 10.0, "0 to 10", s.fruit.friction);
  bounded(r, "contact_stiffness_N_per_m", 1.0, 0.0, 1e9, "0 (rigid) to 1e9 N/m", s.fruit.contact_stiffness);
  r.finish();
  if (s.fruit.semi_axes.minCoeff() <= 0.0) r.fail("semi_axes_mm", "every semi-axis must be > 0");
}

void read_gripper(const Reader& r, const std::string& source, PickingSpec& s) {
  effectors::GripperSpec g;
  g.name = "gripper";
  if (const auto v = r.vector3("centre_mm", 1e-3)) g.centre = v->si;
  if (const auto v = r.vector3("closing_axis")) {
    if (v->si.norm() == 0.0) r.fail("closing_axis", "expected a non-zero vector (it is normalised)");
    g.closing_axis = v->si;
  }
  g.closing_axis.normalize();
  if (const auto v = r.vector3("pad_mm", 1e-3)) g.pad_size = v->si;
  bounded(r, "opening_mm", 1e-3, 1e-6, 1.0, "> 0 mm", g.opening);
  bounded(r, "close_speed_mm_per_s", 1e-3, 1e-6, 100.0, "> 0 mm/s, at most 100 m/s", g.close_speed);
  bounded(r, "force_N", 1.0, 1e-6, 1e4, "> 0 N", g.force_limit);
  bounded(r, "delay_ms", 1e-3, 0.0, 10.0, "0 ms to 10 s", g.delay);
  bounded(r, "release_ms", 1e-3, 0.0, kInf, ">= 0 ms (inf: never)", g.release_time);
  if (const auto grips = r.boolean("grips_fruit")) s.gripper_grips_fruit = *grips;
  const std::string drive = r.string("drive", {"independent", "mirrored"}).value_or("independent");
  g.drive = drive == "mirrored" ? effectors::FingerDrive::kMirrored : effectors::FingerDrive::kIndependent;
  const std::string preset = r.string("material").value_or("rubber");
  const std::optional<Reader> rc = r.table("stalk_contact");
  r.finish();
  if (g.pad_size.minCoeff() <= 0.0) r.fail("pad_mm", "every pad dimension must be > 0");
  try {
    g.material = effectors::tool_material_preset(preset);
  } catch (const std::exception& e) {
    r.fail("material", e.what());
  }
  dem::InteractionProperties contact{0.3, 0.8, 0.05, dem::RollingModel::kEdemStandard};
  if (g.material.stalk_contact) contact = *g.material.stalk_contact;
  if (rc) {
    bounded(*rc, "restitution", 1.0, 0.0, 1.0, "0 to 1", contact.restitution);
    bounded(*rc, "static_friction", 1.0, 0.0, 10.0, "0 to 10", contact.static_friction);
    bounded(*rc, "rolling_friction", 1.0, 0.0, 10.0, "0 to 10", contact.rolling_friction);
    rc->finish();
  }
  g.material.stalk_contact = contact;
  try {
    g.validate();
  } catch (const std::exception& e) {
    throw DesignError(source + ":gripper: " + e.what());
  }
  s.gripper = g;
}

Design read_design(const Reader& top, const fs::path& base_dir) {
  const std::string& source_name = top.source();
  const std::optional<Reader> design = top.table("design");
  const std::optional<Reader> stalk = top.table("stalk");
  const std::optional<Reader> scenario = top.table("scenario");
  const std::optional<Reader> fruit = top.table("fruit");
  const std::optional<Reader> gripper = top.table("gripper");
  const toml::node* tools = top.node("tools");  // tool tables: effectors::parse_tool_table reads them
  top.finish();
  Design d;
  d.spec.source = source_name;
  d.spec.name = fs::path(source_name).stem().string();
  if (design) {
    d.spec.name = design->string("name").value_or(d.spec.name);
    d.spec.description = design->string("description").value_or(d.spec.description);
    design->finish();
    if (d.spec.name.empty()) design->fail("name", "must not be empty");
  }
  read_stalk(stalk, source_name, base_dir, d);
  if (scenario) read_scenario(*scenario, d.spec);
  if (fruit) read_fruit(*fruit, d.spec);
  if (gripper) read_gripper(*gripper, source_name, d.spec);
  if (!tools || !tools->is_array_of_tables() || tools->as_array()->empty())
    throw DesignError(source_name + ":tools: expected one or more [[tools]] tables (a design needs a cutter)");
  const toml::array& arr = *tools->as_array();
  for (std::size_t i = 0; i < arr.size(); ++i) {
    try {
      d.spec.tools.push_back(effectors::parse_tool_table(*arr.get(i)->as_table(), source_name, base_dir,
                                                         "tools[" + std::to_string(i) + "]"));
    } catch (const effectors::ToolError& e) {
      throw DesignError(e.what());
    }
  }
  try {
    d.spec.validate();
  } catch (const DesignError&) {
    throw;
  } catch (const std::exception& e) {
    throw DesignError(source_name + ": " + e.what());
  }
  return d;
}

}  // namespace

Design parse_design_toml(std::string_view text, const std::string& source_name, const fs::path& base_dir) {
  try {
    const toml::table root = config::parse_toml(text, source_name);
    return read_design(Reader(root, source_name), base_dir);
  } catch (const config::ConfigError& e) {
    throw DesignError(e.what());
  }
}

void apply_overrides(Design& d, const DesignOverrides& o) {
  PickingSpec& s = d.spec;
  auto none = [&](const char* option, const char* what) {
    throw DesignError(s.source + ": " + option + ": design '" + s.name + "' has no " + what);
  };
  auto each_blade = [&](auto&& fn) {
    int n = 0;
    for (auto& t : s.tools) {
      auto* gen = std::get_if<effectors::MeshGenerator>(&t.mesh);
      if (!gen) continue;
      std::visit([&](auto& p) { n += fn(p); }, *gen);
    }
    return n;
  };
  if (o.wedge_angle) {
    const int n = each_blade([&](auto& p) {
      if constexpr (requires { p.wedge_angle; }) {
        p.wedge_angle = *o.wedge_angle;
        return 1;
      }
      return 0;
    });
    if (n == 0) none("--wedge-deg", "generated blade (straight, inclined, V-notch, serrated, scissor or shear blade)");
  }
  if (o.edge_radius) {
    const int n = each_blade([&](auto& p) {
      if constexpr (requires { p.edge_radius; }) {
        p.edge_radius = *o.edge_radius;
        return 1;
      }
      return 0;
    });
    if (n == 0) none("--edge-radius-mm", "generated blade");
  }
  if (o.sliding_angle) {
    const int n = each_blade([&](auto& p) {
      if constexpr (requires { p.sliding_angle; }) {
        p.sliding_angle = *o.sliding_angle;
        return 1;
      }
      return 0;
    });
    if (n == 0) none("--sliding-angle-deg", "inclined_blade tool");
  }
  if (o.blade_speed) {
    if (!(*o.blade_speed > 0.0)) throw DesignError(s.source + ": --blade-speed-mm-per-s must be > 0");
    // The lead cutter's speed where it meets the stalk: its travel rate, sampled over its motion.
    const effectors::Kinematics& k = s.tools[lead_tool(s)].kinematics;
    const double end = std::isfinite(k.end_time()) ? k.end_time() : s.max_time;
    double vmax = 0.0;
    const int n = 2000;
    for (int q = 0; q < n; ++q) {
      const double t0 = end * q / n, t1 = end * (q + 1) / n;
      vmax = std::max(vmax, std::abs(lead_travel(s, t1) - lead_travel(s, t0)) / (t1 - t0));
    }
    if (!(vmax > 0.0)) none("--blade-speed-mm-per-s", "lead cutter that moves towards the stalk");
    const double scale = *o.blade_speed / vmax;
    for (auto& t : s.tools)
      if (t.kinematics.motion().kind() != effectors::Motion::Kind::kFixed)
        t.kinematics.set_time_scale(t.kinematics.time_scale() * scale);
    // The scenario's clock follows the cutters.
    s.max_time /= scale;
  }
  if (o.grip_force) {
    if (!s.gripper) none("--grip-force-n", "gripper");
    s.gripper->force_limit = *o.grip_force;
  }
  if (o.particle_radius) s.stalk = coarsened_stalk(s.stalk, *o.particle_radius);
  if (o.seed) s.stalk.seed = *o.seed;
  if (o.taper) s.stalk.taper = *o.taper;
  if (o.ovality) s.stalk.ovality = *o.ovality;
  if (o.weibull_modulus) s.stalk.strength_weibull_modulus = *o.weibull_modulus;
  if (o.weibull_seed) s.stalk.strength_weibull_seed = *o.weibull_seed;
  try {
    s.validate();
  } catch (const std::exception& e) {
    throw DesignError(s.source + " (with the command line's changes): " + e.what());
  }
}

Design load_design_toml(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DesignError(path.string() + ": cannot open the design file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_design_toml(text.str(), path.string(), path.parent_path());
}

fs::path bundled_designs_dir() {
  if (const char* env = std::getenv("STALKLAB_DESIGNS"); env && *env) return fs::path(env);
  return fs::path(STALKLAB_SOURCE_DIR) / "examples" / "designs";
}

std::vector<fs::path> bundled_designs() {
  const fs::path dir = bundled_designs_dir();
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".toml") out.push_back(e.path());
  if (ec) throw DesignError(dir.string() + ": cannot list the bundled designs (" + ec.message() + ")");
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace stalklab::lab
