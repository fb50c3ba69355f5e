// Tool TOML reader: the only file that reads toml++ tables in effectors/ (through config::Reader). Schema:
// tool_toml.h.
#include "effectors/tool_toml.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <utility>

#include "config/reader.h"

namespace stalklab::effectors {
namespace {

namespace fs = std::filesystem;
using config::Quantity;
using config::Reader;
using config::UnitFamily;
using config::Vector3;
using config::format_number;
using config::join;
using config::kAcceleration;
using config::kAngle;
using config::kAngularAcceleration;
using config::kAngularSpeed;
using config::kDensity;
using config::kDimensionless;
using config::kLength;
using config::kModulus;
using config::kSpeed;
using config::kTime;

// ---- frames ----

geometry::RigidTransform parse_frame(const Reader& t) {
  const std::optional<Vector3> translation = t.vector_quantity("translation", kLength);
  const std::optional<Vector3> axis = t.vector_quantity("axis", kDimensionless);
  const std::optional<Quantity> angle = t.quantity("angle", kAngle);
  t.finish();
  geometry::RigidTransform x;
  if (translation) x.translation = translation->si;
  if (angle && !axis) t.fail("", "'" + angle->key + "' needs 'axis' (the rotation axis, a non-zero 3-vector)");
  if (axis && !angle) t.fail("axis", "needs 'angle' or 'angle_deg' (the rotation about it)");
  if (angle) x = geometry::RigidTransform::from_axis_angle(t.unit_vector(*axis), t.finite(*angle), x.translation);
  return x;
}

// ---- mesh ----

constexpr int kMaxCount = 1'000'000;  // the most segments a generator parameter may ask for

template <class P>
struct ParamSpec {
  enum Kind { kPositiveLength, kNonNegativeLength, kLength, kPositiveAngle, kNonNegativeAngle, kCount, kPoint,
              kDirection };
  const char* name;
  Kind kind;
  double P::*number = nullptr;
  int P::*count = nullptr;
  Eigen::Vector3d P::*vector = nullptr;
  int min_count = 1;
};

// Reads a generator's parameters over its defaults (the caller reads 'generator' and any key of its own).
template <class P>
P read_params(const Reader& r, const std::vector<ParamSpec<P>>& specs) {
  P p;  // the generator's defaults
  for (const ParamSpec<P>& s : specs) {
    switch (s.kind) {
      case ParamSpec<P>::kPositiveLength:
        if (auto q = r.quantity(s.name, kLength)) p.*s.number = r.positive(*q);
        break;
      case ParamSpec<P>::kNonNegativeLength:
        if (auto q = r.quantity(s.name, kLength)) p.*s.number = r.non_negative(*q);
        break;
      case ParamSpec<P>::kLength:
        if (auto q = r.quantity(s.name, kLength)) p.*s.number = r.finite(*q);
        break;
      case ParamSpec<P>::kPositiveAngle:
        if (auto q = r.quantity(s.name, kAngle)) p.*s.number = r.positive(*q);
        break;
      case ParamSpec<P>::kNonNegativeAngle:
        if (auto q = r.quantity(s.name, kAngle)) p.*s.number = r.non_negative(*q);
        break;
      case ParamSpec<P>::kCount:
        if (auto n = r.integer(s.name, s.min_count, kMaxCount)) p.*s.count = static_cast<int>(*n);
        break;
      case ParamSpec<P>::kPoint:
        if (auto v = r.vector_quantity(s.name, kLength)) p.*s.vector = v->si;
        break;
      case ParamSpec<P>::kDirection:
        if (auto v = r.vector_quantity(s.name, kDimensionless)) p.*s.vector = r.unit_vector(*v);
        break;
    }
  }
  return p;
}

template <class P>
MeshGenerator read_generator(const Reader& r, const std::vector<ParamSpec<P>>& specs) {
  return MeshGenerator{read_params(r, specs)};
}

// The keys every cutter blade shares (geometry::BladeProfileParams), for a parameter struct derived from it.
template <class P>
std::vector<ParamSpec<P>> blade_profile_specs() {
  using S = ParamSpec<P>;
  return {{"width", S::kPositiveLength, &P::width},
          {"height", S::kPositiveLength, &P::height},
          {"thickness", S::kPositiveLength, &P::thickness},
          {"wedge_angle", S::kPositiveAngle, &P::wedge_angle},
          {"edge_radius", S::kNonNegativeLength, &P::edge_radius},
          {"edge_segments", S::kCount, nullptr, &P::edge_segments},
          {"width_segments", S::kCount, nullptr, &P::width_segments}};
}

// blade_profile_specs plus `more`.
template <class P>
std::vector<ParamSpec<P>> blade_specs(std::initializer_list<ParamSpec<P>> more) {
  std::vector<ParamSpec<P>> specs = blade_profile_specs<P>();
  specs.insert(specs.end(), more.begin(), more.end());
  return specs;
}

MeshGenerator parse_generator(const Reader& r, const std::string& name) {
  using namespace geometry;
  using Blade = ParamSpec<ShearBladeParams>;
  using Indenter = ParamSpec<BendingIndenterParams>;
  using Supports = ParamSpec<BendingSupportsParams>;
  using Plate = ParamSpec<SupportPlateParams>;
  using Slotted = ParamSpec<SlottedSupportParams>;
  using Cyl = ParamSpec<CylinderParams>;
  using Box = ParamSpec<BoxParams>;
  if (name == "shear_blade") {
    return read_generator<ShearBladeParams>(
        r, {{"width", Blade::kPositiveLength, &ShearBladeParams::width},
            {"height", Blade::kPositiveLength, &ShearBladeParams::height},
            {"thickness", Blade::kPositiveLength, &ShearBladeParams::thickness},
            {"wedge_angle", Blade::kPositiveAngle, &ShearBladeParams::wedge_angle},
            {"edge_radius", Blade::kNonNegativeLength, &ShearBladeParams::edge_radius},
            {"edge_segments", Blade::kCount, nullptr, &ShearBladeParams::edge_segments},
            {"width_segments", Blade::kCount, nullptr, &ShearBladeParams::width_segments}});
  }
  if (name == "bending_indenter") {
    return read_generator<BendingIndenterParams>(
        r, {{"nose_radius", Indenter::kPositiveLength, &BendingIndenterParams::nose_radius},
            {"thickness", Indenter::kPositiveLength, &BendingIndenterParams::thickness},
            {"width", Indenter::kPositiveLength, &BendingIndenterParams::width},
            {"height", Indenter::kPositiveLength, &BendingIndenterParams::height},
            {"nose_segments", Indenter::kCount, nullptr, &BendingIndenterParams::nose_segments, nullptr, 2},
            {"width_segments", Indenter::kCount, nullptr, &BendingIndenterParams::width_segments}});
  }
  if (name == "bending_supports") {
    return read_generator<BendingSupportsParams>(
        r, {{"span", Supports::kPositiveLength, &BendingSupportsParams::span},
            {"radius", Supports::kPositiveLength, &BendingSupportsParams::radius},
            {"length", Supports::kPositiveLength, &BendingSupportsParams::length},
            {"segments", Supports::kCount, nullptr, &BendingSupportsParams::segments, nullptr, 3},
            {"length_segments", Supports::kCount, nullptr, &BendingSupportsParams::length_segments}});
  }
  if (name == "support_plate") {
    return read_generator<SupportPlateParams>(
        r, {{"length", Plate::kPositiveLength, &SupportPlateParams::length},
            {"width", Plate::kPositiveLength, &SupportPlateParams::width},
            {"thickness", Plate::kPositiveLength, &SupportPlateParams::thickness}});
  }
  if (name == "slotted_support") {
    return read_generator<SlottedSupportParams>(
        r, {{"length", Slotted::kPositiveLength, &SlottedSupportParams::length},
            {"width", Slotted::kPositiveLength, &SlottedSupportParams::width},
            {"thickness", Slotted::kPositiveLength, &SlottedSupportParams::thickness},
            {"slot_width", Slotted::kPositiveLength, &SlottedSupportParams::slot_width}});
  }
  if (name == "cylinder") {
    return read_generator<CylinderParams>(
        r, {{"radius", Cyl::kPositiveLength, &CylinderParams::radius},
            {"length", Cyl::kPositiveLength, &CylinderParams::length},
            {"center", Cyl::kPoint, nullptr, nullptr, &CylinderParams::center},
            {"axis", Cyl::kDirection, nullptr, nullptr, &CylinderParams::axis},
            {"segments", Cyl::kCount, nullptr, &CylinderParams::segments, nullptr, 3},
            {"length_segments", Cyl::kCount, nullptr, &CylinderParams::length_segments}});
  }
  if (name == "box") {
    return read_generator<BoxParams>(r, {{"min", Box::kPoint, nullptr, nullptr, &BoxParams::min_corner},
                                         {"max", Box::kPoint, nullptr, nullptr, &BoxParams::max_corner}});
  }
  if (name == "straight_blade") return read_generator(r, blade_profile_specs<BladeProfileParams>());
  if (name == "inclined_blade") {
    using S = ParamSpec<InclinedBladeParams>;
    return read_generator(r, blade_specs<InclinedBladeParams>(
                                 {{"sliding_angle", S::kNonNegativeAngle, &InclinedBladeParams::sliding_angle}}));
  }
  if (name == "vnotch_blade") {
    using S = ParamSpec<VNotchBladeParams>;
    return read_generator(
        r, blade_specs<VNotchBladeParams>({{"notch_angle", S::kPositiveAngle, &VNotchBladeParams::notch_angle}}));
  }
  if (name == "serrated_blade") {
    using S = ParamSpec<SerratedBladeParams>;
    return read_generator(
        r, blade_specs<SerratedBladeParams>(
               {{"serration_pitch", S::kPositiveLength, &SerratedBladeParams::serration_pitch},
                {"serration_depth", S::kPositiveLength, &SerratedBladeParams::serration_depth}}));
  }
  if (name == "scissor_blade") {
    using S = ParamSpec<ScissorBladeParams>;
    ScissorBladeParams p = read_params(
        r,
        blade_specs<ScissorBladeParams>({{"gap", S::kNonNegativeLength, &ScissorBladeParams::gap},
                                         {"opening_angle", S::kNonNegativeAngle, &ScissorBladeParams::opening_angle},
                                         {"pivot_offset", S::kNonNegativeLength, &ScissorBladeParams::pivot_offset}}));
    const std::optional<std::string> which = r.string("which", {"lower", "upper"});
    r.finish();  // a misspelt 'which' is an unknown key, not a missing one
    if (!which) {
      r.fail("which", "missing required key (valid: lower, upper: the blade at x < 0 with its edge up, or at x > 0 "
                      "with its edge down)");
    }
    p.side = *which == "upper" ? ScissorSide::kUpper : ScissorSide::kLower;
    return MeshGenerator{p};
  }
  using Anvil = ParamSpec<AnvilParams>;
  return read_generator<AnvilParams>(r, {{"length", Anvil::kPositiveLength, &AnvilParams::length},
                                         {"width", Anvil::kPositiveLength, &AnvilParams::width},
                                         {"thickness", Anvil::kPositiveLength, &AnvilParams::thickness},
                                         {"top_z", Anvil::kLength, &AnvilParams::top_z}});
}

const std::vector<std::string>& generator_names() {
  static const std::vector<std::string> kNames{"shear_blade",    "bending_indenter", "bending_supports",
                                               "support_plate",  "slotted_support",  "cylinder",
                                               "box",            "straight_blade",   "inclined_blade",
                                               "vnotch_blade",   "serrated_blade",   "scissor_blade",
                                               "anvil"};
  return kNames;
}

geometry::Axis parse_axis(const Reader& r, const std::string& text, const std::string& key) {
  static const std::vector<std::pair<std::string, geometry::Axis>> kAxes{
      {"+x", geometry::Axis::kPosX}, {"x", geometry::Axis::kPosX}, {"-x", geometry::Axis::kNegX},
      {"+y", geometry::Axis::kPosY}, {"y", geometry::Axis::kPosY}, {"-y", geometry::Axis::kNegY},
      {"+z", geometry::Axis::kPosZ}, {"z", geometry::Axis::kPosZ}, {"-z", geometry::Axis::kNegZ}};
  for (const auto& [name, axis] : kAxes) {
    if (name == text) return axis;
  }
  r.fail(key, "'" + text + "' is not an axis (valid: +x, -x, +y, -y, +z, -z)");
}

// Relative mesh paths resolve against `base_dir`.
MeshSource parse_mesh(const Reader& r, const fs::path& base_dir) {
  if (r.has("generator")) {
    const std::string name = *r.string("generator", generator_names());
    MeshGenerator g = parse_generator(r, name);
    r.finish();
    try {
      (void)generate_mesh(g);  // the generator's own range checks (e.g. edge radius against thickness)
    } catch (const geometry::MeshError& e) {
      r.fail("", e.what());
    }
    return g;
  }
  if (!r.has("file")) {
    r.fail("", "needs 'file' (a mesh file: STL, OBJ, PLY, glTF) or 'generator' (one of " +
                   join(generator_names()) + ")");
  }
  MeshFile f;
  const std::string file = *r.string("file");
  static const std::vector<std::pair<std::string, double>> kUnits{
      {"m", 1.0}, {"cm", 1e-2}, {"mm", 1e-3}, {"um", 1e-6}, {"in", 0.0254}};
  double unit = 1.0;
  if (auto u = r.string("units", {"m", "cm", "mm", "um", "in"})) {
    for (const auto& [name, factor] : kUnits) {
      if (name == *u) unit = factor;
    }
  }
  double scale = 1.0;
  if (auto s = r.quantity("scale", kDimensionless)) scale = r.positive(*s);
  f.load.unit_scale = unit * scale;
  if (const toml::node* n = r.node("axes")) {
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) r.fail("axes", "expected an array of 3 axis names such as [\"+x\", \"-z\", \"+y\"]");
    geometry::Axis axes[3];
    int used[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i) {
      const toml::node* e = a->get(static_cast<std::size_t>(i));
      if (!e->is_string()) r.fail("axes", "element " + std::to_string(i) + " must be a string such as \"+x\"");
      axes[i] = parse_axis(r, *e->value<std::string>(), "axes");
      ++used[static_cast<int>(axes[i]) / 2];
    }
    if (used[0] != 1 || used[1] != 1 || used[2] != 1) {
      r.fail("axes", "must name each file axis (x, y, z) once, e.g. [\"+x\", \"-z\", \"+y\"] for a y-up file");
    }
    f.load.axes = geometry::AxisRemap{axes[0], axes[1], axes[2]};
  }
  r.finish();
  fs::path path(file);
  if (path.is_relative()) path = base_dir / path;
  path = path.lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    r.fail("file", "mesh file '" + file + "' not found (looked for '" + path.string() +
                       "'; relative paths are taken from the TOML file's folder)");
  }
  f.path = path;
  return f;
}

// ---- material ----

// `n`: the parent's 'material' value (a preset name or a table), nullptr when absent.
ToolMaterial parse_material(const Reader& parent, const toml::node* n) {
  if (!n) return tool_material_preset("steel");
  if (n->is_string()) {
    const std::string name = *parent.string("material", tool_material_preset_names());
    return tool_material_preset(name);
  }
  if (!n->is_table()) {
    parent.fail("material", "expected a preset name (one of " + join(tool_material_preset_names()) +
                                ") or a [material] table, got " + config::type_name(*n));
  }
  const Reader r = *parent.table("material");
  const std::optional<std::string> preset = r.string("preset", tool_material_preset_names());
  const std::optional<std::string> name = r.string("name");
  const std::optional<Quantity> density = r.quantity("density", kDensity);
  const std::optional<Quantity> modulus = r.quantity("youngs_modulus", kModulus);
  const std::optional<Quantity> poisson = r.quantity("poisson_ratio", kDimensionless);
  const std::optional<Reader> c = r.table("stalk_contact");
  r.finish();
  if (!preset && !(density && modulus && poisson)) {
    r.fail("", "without 'preset' (one of " + join(tool_material_preset_names()) +
                   ") give all of density, youngs_modulus and poisson_ratio");
  }
  ToolMaterial m;
  if (preset) m = tool_material_preset(*preset);
  if (name) {
    m.material.name = *name;
  } else if (!preset) {
    m.material.name = "custom";
  }
  if (density) m.material.density = r.positive(*density);
  if (modulus) m.material.youngs_modulus = r.positive(*modulus);
  if (poisson) {
    if (!(poisson->si > -1.0 && poisson->si < 0.5)) r.out_of_range(*poisson, "-1 < nu < 0.5");
    m.material.poisson_ratio = poisson->si;
  }
  if (c) {
    dem::InteractionProperties p = m.stalk_contact.value_or(dem::InteractionProperties{});
    if (auto e = c->quantity("restitution", kDimensionless)) {
      if (!(e->si > 0.0 && e->si <= 1.0)) c->out_of_range(*e, "0 < e <= 1");
      p.restitution = e->si;
    }
    if (auto f = c->quantity("static_friction", kDimensionless)) {
      if (!(f->si >= 0.0) || std::isinf(f->si)) c->out_of_range(*f, ">= 0");
      p.static_friction = f->si;
    }
    if (auto f = c->quantity("rolling_friction", kDimensionless)) {
      if (!(f->si >= 0.0) || std::isinf(f->si)) c->out_of_range(*f, ">= 0");
      p.rolling_friction = f->si;
    }
    if (auto model = c->string("rolling_model", {"edem_standard", "type_a"})) {
      p.rolling_model = *model == "type_a" ? dem::RollingModel::kTypeA : dem::RollingModel::kEdemStandard;
    }
    c->finish();
    m.stalk_contact = p;
  }
  return m;
}

// ---- motion ----

struct ParsedMotion {
  Motion motion;
  double duration = kInfinity;  // [s] explicit segment duration, infinity when not given
  std::optional<Eigen::Vector3d> travel_direction;
};

MotionFrame parse_motion_frame(const Reader& r) {
  const std::optional<std::string> f = r.string("frame", {"world", "tool"});
  return f && *f == "tool" ? MotionFrame::kTool : MotionFrame::kWorld;
}

// A speed profile as read: the profile without its speed, and the speed key (required; checked after finish()).
struct ProfileKeys {
  SpeedProfile profile;
  std::optional<Quantity> speed;
};

// Speed profile keys with the given base names (speed/acceleration/... or angular_...), limit key `limit`.
ProfileKeys parse_profile(const Reader& r, const std::string& prefix, const UnitFamily& speed,
                          const UnitFamily& accel, const std::string& limit, const UnitFamily& limit_family) {
  ProfileKeys out;
  SpeedProfile& p = out.profile;
  out.speed = r.quantity(prefix + "speed", speed);
  if (auto a = r.quantity(prefix + "acceleration", accel)) p.acceleration = r.positive(*a, true);
  p.deceleration = p.acceleration;
  if (auto b = r.quantity(prefix + "deceleration", accel)) p.deceleration = r.positive(*b, true);
  if (auto d = r.quantity(limit, limit_family)) p.distance = r.positive(*d, true);
  if (auto t = r.quantity("delay", kTime)) p.delay = r.non_negative(*t);
  return out;
}

// The profile with its required speed (call after the table's finish()).
SpeedProfile finish_profile(const Reader& r, const ProfileKeys& keys, const std::string& base,
                            const UnitFamily& speed) {
  SpeedProfile p = keys.profile;
  p.speed = r.positive(r.require(keys.speed, base, speed));
  return p;
}

Keyframe parse_keyframe(const Reader& k, const std::vector<Reader>& key_tables, std::size_t j,
                        const std::vector<Keyframe>& earlier) {
  const std::optional<Quantity> time = k.quantity("time", kTime);
  const std::optional<Vector3> offset = k.vector_quantity("offset", kLength);
  const std::optional<Quantity> angle = k.quantity("angle", kAngle);
  k.finish();
  Keyframe key;
  const Quantity t = k.require(time, "time", kTime);
  key.time = k.non_negative(t);
  if (offset) key.offset = offset->si;
  if (angle) key.angle = k.finite(*angle);
  if (j > 0 && !(key.time > earlier.back().time)) {
    k.fail(t.key, format_number(t.raw) + " is not after " + key_tables[j - 1].key_path(t.key) + " = " +
                      format_number(earlier.back().time / t.factor) + " (valid: strictly increasing times)");
  }
  if (key.time == 0.0 && !(key.offset.isZero(0.0) && key.angle == 0.0)) {
    k.fail("", "a key at time 0 is the start pose: its offset must be [0, 0, 0] and its angle 0 (the "
               "motion starts where the tool is; move the tool with [world_from_tool] instead)");
  }
  return key;
}

ParsedMotion parse_motion(const Reader& r, bool top_level) {
  static const std::vector<std::string> kTypes{"fixed", "linear", "rotation", "keyframes", "sequence"};
  if (!r.has("type")) r.fail("type", "missing required key 'type' (valid: " + join(kTypes) + ")");
  const std::string type = *r.string("type", kTypes);
  // The keys read depend on the type: an unknown key's message lists those of this type only.
  ParsedMotion out;
  if (auto d = r.quantity("duration", kTime)) out.duration = r.positive(*d);
  if (top_level) {
    if (auto v = r.vector_quantity("travel_direction", kDimensionless)) out.travel_direction = r.unit_vector(*v);
  }
  const std::string where = r.where();
  if (type == "linear") {
    LinearMotion m;
    if (auto v = r.vector_quantity("direction", kDimensionless)) m.direction = r.unit_vector(*v);
    m.frame = parse_motion_frame(r);
    const ProfileKeys profile = parse_profile(r, "", kSpeed, kAcceleration, "distance", kLength);
    r.finish();
    m.profile = finish_profile(r, profile, "speed", kSpeed);
    out.motion = Motion::linear(m, where);
  } else if (type == "rotation") {
    RotationMotion m;
    const std::optional<Vector3> pivot = r.vector_quantity("pivot", kLength);
    const std::optional<Vector3> axis = r.vector_quantity("axis", kDimensionless);
    m.frame = parse_motion_frame(r);
    const ProfileKeys profile = parse_profile(r, "angular_", kAngularSpeed, kAngularAcceleration, "angle", kAngle);
    r.finish();
    if (!pivot) r.fail("pivot", "missing required key (give 'pivot' [m] or 'pivot_mm' [mm], a point on the axis)");
    m.pivot = pivot->si;
    if (!axis) r.fail("axis", "missing required key (the rotation axis, a non-zero 3-vector, right-handed)");
    m.axis = r.unit_vector(*axis);
    m.profile = finish_profile(r, profile, "angular_speed", kAngularSpeed);
    out.motion = Motion::rotation(m, where);
  } else if (type == "keyframes") {
    KeyframeMotion m;
    if (auto v = r.vector_quantity("axis", kDimensionless)) m.axis = r.unit_vector(*v);
    m.frame = parse_motion_frame(r);
    const std::vector<Reader> key_tables = r.tables("keys");
    r.finish();
    if (key_tables.empty()) {
      r.fail("keys", "missing or empty (valid: one [[" + r.key_path("keys") + "]] table or more)");
    }
    for (std::size_t j = 0; j < key_tables.size(); ++j) {
      m.keys.push_back(parse_keyframe(key_tables[j], key_tables, j, m.keys));
    }
    out.motion = Motion::keyframes(m, where);
  } else if (type == "sequence") {
    const std::vector<Reader> segments = r.tables("segments");
    r.finish();
    if (segments.empty()) {
      r.fail("segments", "missing or empty (valid: one [[" + r.key_path("segments") + "]] table or more)");
    }
    std::vector<SequenceSegment> parts;
    for (std::size_t k = 0; k < segments.size(); ++k) {
      ParsedMotion p = parse_motion(segments[k], false);
      SequenceSegment s{p.motion, p.duration};
      const double d = std::isinf(s.duration) ? s.motion.natural_duration() : s.duration;
      if (k + 1 < segments.size() && !std::isfinite(d)) {
        segments[k].fail("", "this " + s.motion.kind_name() +
                                 " segment never ends, so the next one would never start (valid: give it a "
                                 "'duration', or a 'distance' / 'angle' limit)");
      }
      parts.push_back(s);
    }
    out.motion = Motion::sequence(std::move(parts), where);
  } else {
    r.finish();  // fixed
  }
  return out;
}

ToolSpec read_tool(const Reader& top, const std::string& source_name, const fs::path& base_dir) {
  // Every top-level key is looked up before the tables are read, so that a top-level key written after a
  // [header] (and so inside that table) is reported as such.
  const std::optional<std::string> name = top.string("name");
  const std::optional<Vector3> reference_point = top.vector_quantity("reference_point", kLength);
  const std::optional<Reader> mesh = top.table("mesh");
  const toml::node* material = top.node("material");
  const std::optional<Reader> tool_from_mesh = top.table("tool_from_mesh");
  const std::optional<Reader> world_from_tool_table = top.table("world_from_tool");
  const std::optional<Reader> motion_table = top.table("motion");
  top.finish();
  ToolSpec spec;
  spec.source = source_name;
  if (name) {
    spec.name = *name;
  } else {
    const std::string stem = fs::path(source_name).stem().string();
    spec.name = stem.empty() ? "tool" : stem;
  }
  if (reference_point) spec.reference_point = reference_point->si;
  if (!mesh) top.fail("mesh", "missing required table [mesh] (a 'file' or a 'generator')");
  spec.mesh = parse_mesh(*mesh, base_dir);
  spec.material = parse_material(top, material);
  if (tool_from_mesh) spec.tool_from_mesh = parse_frame(*tool_from_mesh);
  geometry::RigidTransform world_from_tool;
  if (world_from_tool_table) world_from_tool = parse_frame(*world_from_tool_table);
  Motion motion;
  std::optional<Eigen::Vector3d> travel_direction;
  if (motion_table) {
    ParsedMotion p = parse_motion(*motion_table, true);
    motion = std::isinf(p.duration) ? p.motion : Motion::sequence({{p.motion, p.duration}}, motion_table->where());
    travel_direction = p.travel_direction;
  }
  spec.kinematics = Kinematics(motion, world_from_tool);
  if (travel_direction) spec.kinematics.set_travel_direction(*travel_direction);
  return spec;
}

}  // namespace

ToolSpec parse_tool_table(const toml::table& table, const std::string& source_name, const fs::path& base_dir,
                          const std::string& key_prefix) {
  try {
    return read_tool(Reader(table, source_name, key_prefix), source_name, base_dir);
  } catch (const config::ConfigError& e) {
    throw ToolError(e.what());
  }
}

ToolSpec parse_tool_toml(std::string_view toml_text, const std::string& source_name, const fs::path& base_dir) {
  toml::table table;
  try {
    table = config::parse_toml(toml_text, source_name);
  } catch (const config::ConfigError& e) {
    throw ToolError(e.what());
  }
  return parse_tool_table(table, source_name, base_dir);
}

ToolSpec load_tool_toml(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ToolError(path.string() + ": tool file not found or not readable");
  std::ostringstream text;
  text << in.rdbuf();
  fs::path base = path.parent_path();
  if (base.empty()) base = ".";
  return parse_tool_toml(text.str(), path.string(), base);
}

}  // namespace stalklab::effectors
