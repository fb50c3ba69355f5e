#include "lab/design_file.h"

#include <algorithm>
#include <cmath>
#include <variant>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include <toml++/toml.h>

#include "effectors/tool_toml.h"
#include "lab/stalk_params.h"
#include "lab/toml_reader.h"

namespace stalklab::lab {
namespace fs = std::filesystem;

namespace {

using Reader = toml_reader::TableReader<DesignError>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The sub-table `key` of `root` (nullptr when absent); anything else under that key is an error.
const toml::table* sub_table(const toml::table& root, const char* key, const std::string& source) {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) {
    std::string text = source + ":" + key + ": expected a table ([" + key + "])";
    if (n->source().begin.line > 0) text += " (line " + std::to_string(n->source().begin.line) + ")";
    throw DesignError(text);
  }
  return n->as_table();
}

void read_stalk(const toml::table* t, const std::string& source, const fs::path& base_dir, Design& d) {
  StalkParameters params;
  bool feedback = true;
  if (t) {
    const Reader r(*t, source, "stalk");
    r.only({"file", "torque_feedback", "diameter_mm", "length_mm", "particle_radius_mm", "packing", "seed",
            "radius_spread", "solid_fraction"});
    std::string file;
    r.text("file", file);
    r.boolean("torque_feedback", feedback);
    if (file.empty()) {
      params = default_stalk_parameters();
    } else {
      fs::path p(file);
      if (p.is_relative()) p = base_dir / p;
      if (!fs::exists(p)) r.fail("file", "no such file '" + p.string() + "'");
      params = load_stalk_toml(p);
    }
    // The geometry keys are those of the parameter file's [stalk] table: its reader checks them.
    toml::table overrides;
    for (auto&& [k, v] : *t)
      if (k.str() != "file" && k.str() != "torque_feedback") overrides.insert(k, v);
    if (!overrides.empty()) {
      toml::table wrap;
      wrap.insert("stalk", overrides);
      std::ostringstream text;
      text << wrap;
      try {
        const std::string src = params.source;
        const auto prov = params.provenance;
        params = parse_stalk_toml(text.str(), source, params);
        params.source = src + " (" + source + " [stalk] overrides)";
        params.provenance = prov;
      } catch (const StalkParamsError& e) {
        std::string msg = e.what();
        // parse_stalk_toml's line numbers are those of the re-serialised table, not of the design file.
        if (const auto at = msg.rfind(" (line "); at != std::string::npos) msg.erase(at);
        throw DesignError(msg);
      }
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

void read_scenario(const toml::table* t, const std::string& source, PickingSpec& s) {
  if (!t) return;
  const Reader r(*t, source, "scenario");
  r.only({"gravity", "vine_hold_mm", "max_time_ms", "settle_ms", "observe_after_severance_ms", "local_damping",
          "dt_s", "curve_points"});
  r.bounded("gravity", 1.0, 0.0, 1000.0, "0 to 1000 m/s^2", s.gravity);
  r.bounded("vine_hold_mm", 1e-3, 1e-6, 0.5 * s.stalk.length, "> 0 mm, below half the stalk length", s.vine_hold_length);
  r.bounded("max_time_ms", 1e-3, 1e-6, 10.0, "> 0 ms, at most 10 s", s.max_time);
  r.bounded("settle_ms", 1e-3, 0.0, 10.0, "0 ms to 10 s (below max_time_ms)", s.settle_time);
  r.bounded("observe_after_severance_ms", 1e-3, 0.0, 10.0, "0 ms to 10 s", s.observe_after_severance);
  r.bounded("local_damping", 1.0, 0.0, 0.99, "0 to 0.99", s.local_damping);
  r.bounded("dt_s", 1.0, 0.0, 1e-3, "0 (automatic) to 1e-3 s", s.dt);
  double points = s.curve_points;
  r.bounded("curve_points", 1.0, 10.0, 1e6, "10 to 1e6", points);
  s.curve_points = static_cast<int>(points);
}

void read_fruit(const toml::table* t, const std::string& source, PickingSpec& s) {
  if (!t) return;
  const Reader r(*t, source, "fruit");
  r.only({"enabled", "mass_g", "semi_axes_mm", "attach_mm", "attach_stiffness_N_per_m", "substep_us", "friction",
          "contact_stiffness_N_per_m"});
  r.boolean("enabled", s.with_fruit);
  r.bounded("mass_g", 1e-3, 1e-6, 10.0, "> 0 g, at most 10 kg", s.fruit.mass);
  r.vector3("semi_axes_mm", 1e-3, true, s.fruit.semi_axes);
  if (s.fruit.semi_axes.minCoeff() <= 0.0) r.fail("semi_axes_mm", "every semi-axis must be > 0");
  r.bounded("attach_mm", 1e-3, 1e-6, 0.5 * s.stalk.length, "> 0 mm, below half the stalk length", s.fruit_attach_length);
  r.bounded("attach_stiffness_N_per_m", 1.0, 0.0, 1e12, "0 (from the bond) to 1e12 N/m", s.fruit.attach_stiffness);
  r.bounded("substep_us", 1e-6, 1e-9, 1e-3, "> 0 us, at most 1000 us", s.fruit.substep);
  r.bounded("friction", 1.0, 0.0, 10.0, "0 to 10", s.fruit.friction);
  r.bounded("contact_stiffness_N_per_m", 1.0, 0.0, 1e9, "0 (rigid) to 1e9 N/m", s.fruit.contact_stiffness);
}

void read_gripper(const toml::table* t, const std::string& source, PickingSpec& s) {
  if (!t) return;
  const Reader r(*t, source, "gripper");
  r.only({"centre_mm", "closing_axis", "pad_mm", "opening_mm", "close_speed_mm_per_s", "force_N", "delay_ms",
          "release_ms", "grips_fruit", "drive", "material", "stalk_contact"});
  effectors::GripperSpec g;
  g.name = "gripper";
  r.vector3("centre_mm", 1e-3, false, g.centre);
  r.vector3("closing_axis", 1.0, true, g.closing_axis);
  g.closing_axis.normalize();
  r.vector3("pad_mm", 1e-3, true, g.pad_size);
  if (g.pad_size.minCoeff() <= 0.0) r.fail("pad_mm", "every pad dimension must be > 0");
  r.bounded("opening_mm", 1e-3, 1e-6, 1.0, "> 0 mm", g.opening);
  r.bounded("close_speed_mm_per_s", 1e-3, 1e-6, 100.0, "> 0 mm/s, at most 100 m/s", g.close_speed);
  r.bounded("force_N", 1.0, 1e-6, 1e4, "> 0 N", g.force_limit);
  r.bounded("delay_ms", 1e-3, 0.0, 10.0, "0 ms to 10 s", g.delay);
  r.bounded("release_ms", 1e-3, 0.0, kInf, ">= 0 ms (inf: never)", g.release_time);
  r.boolean("grips_fruit", s.gripper_grips_fruit);
  std::string drive = "independent";
  r.string("drive", {"independent", "mirrored"}, drive);
  g.drive = drive == "mirrored" ? effectors::FingerDrive::kMirrored : effectors::FingerDrive::kIndependent;
  std::string preset = "rubber";
  r.text("material", preset);
  try {
    g.material = effectors::tool_material_preset(preset);
  } catch (const std::exception& e) {
    r.fail("material", e.what());
  }
  dem::InteractionProperties contact{0.3, 0.8, 0.05, dem::RollingModel::kEdemStandard};
  if (g.material.stalk_contact) contact = *g.material.stalk_contact;
  if (const toml::table* c = sub_table(*t, "stalk_contact", source + ":gripper")) {
    const Reader rc(*c, source, "gripper.stalk_contact");
    rc.only({"restitution", "static_friction", "rolling_friction"});
    rc.bounded("restitution", 1.0, 0.0, 1.0, "0 to 1", contact.restitution);
    rc.bounded("static_friction", 1.0, 0.0, 10.0, "0 to 10", contact.static_friction);
    rc.bounded("rolling_friction", 1.0, 0.0, 10.0, "0 to 10", contact.rolling_friction);
  }
  g.material.stalk_contact = contact;
  try {
    g.validate();
  } catch (const std::exception& e) {
    throw DesignError(source + ":gripper: " + e.what());
  }
  s.gripper = g;
}

}  // namespace

Design parse_design_toml(std::string_view text, const std::string& source_name, const fs::path& base_dir) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw DesignError(source_name + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  for (auto&& [k, n] : root) {
    const std::string key(k.str());
    static const std::vector<std::string> valid = {"design", "stalk", "scenario", "fruit", "gripper", "tools"};
    if (std::find(valid.begin(), valid.end(), key) == valid.end()) {
      std::string msg = source_name + ":" + key + ": unknown key '" + key + "' (valid: " + toml_reader::join_keys(valid) + ")";
      if (n.source().begin.line > 0) msg += " (line " + std::to_string(n.source().begin.line) + ")";
      throw DesignError(msg);
    }
  }
  Design d;
  d.spec.source = source_name;
  d.spec.name = fs::path(source_name).stem().string();
  if (const toml::table* t = sub_table(root, "design", source_name)) {
    const Reader r(*t, source_name, "design");
    r.only({"name", "description"});
    r.text("name", d.spec.name);
    r.text("description", d.spec.description);
    if (d.spec.name.empty()) r.fail("name", "must not be empty");
  }
  read_stalk(sub_table(root, "stalk", source_name), source_name, base_dir, d);
  read_scenario(sub_table(root, "scenario", source_name), source_name, d.spec);
  read_fruit(sub_table(root, "fruit", source_name), source_name, d.spec);
  read_gripper(sub_table(root, "gripper", source_name), source_name, d.spec);
  const toml::node* tools = root.get("tools");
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
