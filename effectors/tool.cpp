#include "effectors/tool.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace stalklab::effectors {
namespace {

struct Preset {
  const char* name;
  double density;         // [kg/m^3]
  double youngs_modulus;  // [Pa]
  double poisson_ratio;   // [-]
  bool paper_contact;     // stalk contact from the paper (steel only)
};

// Steel: the paper's Table 2 and abstract (reference/data/material_parameters.csv). The others: typical
// handbook values for tool design studies, not from the paper.
constexpr Preset kPresets[] = {
    {"steel", 7850.0, 2.06e11, 0.30, true},
    {"aluminium", 2700.0, 6.9e10, 0.33, false},
    {"rubber", 1100.0, 5e6, 0.45, false},
    {"pla", 1240.0, 3.5e9, 0.36, false},
};

// Stalk–steel contact from the paper: restitution 0.365 (free fall), static friction 0.268 (abstract; Table 2
// swaps the labels), rolling friction 0.08.
constexpr dem::InteractionProperties kStalkSteelContact{0.365, 0.268, 0.08, dem::RollingModel::kEdemStandard};

std::string where(const ToolSpec& spec) {
  const std::string name = "tool '" + spec.name + "'";
  return spec.source.empty() ? name : spec.source + ": " + name;
}

}  // namespace

std::vector<std::string> tool_material_preset_names() {
  std::vector<std::string> names;
  for (const Preset& p : kPresets) names.emplace_back(p.name);
  return names;
}

ToolMaterial tool_material_preset(const std::string& name) {
  for (const Preset& p : kPresets) {
    if (name == p.name) {
      ToolMaterial m;
      m.material = dem::Material{p.name, p.density, p.youngs_modulus, p.poisson_ratio};
      if (p.paper_contact) m.stalk_contact = kStalkSteelContact;
      return m;
    }
  }
  std::string valid;
  for (const Preset& p : kPresets) valid += (valid.empty() ? "" : ", ") + std::string(p.name);
  throw ToolError("material preset '" + name + "' is unknown (valid: " + valid + ")");
}

std::string mesh_generator_name(const MeshGenerator& generator) {
  static const char* const kNames[] = {"shear_blade",     "bending_indenter", "bending_supports", "support_plate",
                                       "slotted_support", "cylinder",         "box",              "straight_blade",
                                       "inclined_blade",  "vnotch_blade",     "serrated_blade",   "scissor_blade",
                                       "anvil"};
  static_assert(std::size(kNames) == std::variant_size_v<MeshGenerator>);
  return kNames[generator.index()];
}

geometry::TriangleMesh generate_mesh(const MeshGenerator& generator) {
  return std::visit(
      [](const auto& p) -> geometry::TriangleMesh {
        using T = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<T, geometry::ShearBladeParams>) {
          return geometry::make_shear_blade(p);
        } else if constexpr (std::is_same_v<T, geometry::BendingIndenterParams>) {
          return geometry::make_bending_indenter(p);
        } else if constexpr (std::is_same_v<T, geometry::BendingSupportsParams>) {
          return geometry::make_bending_supports(p);
        } else if constexpr (std::is_same_v<T, geometry::SupportPlateParams>) {
          return geometry::make_support_plate(p);
        } else if constexpr (std::is_same_v<T, SlottedSupportParams>) {
          return make_slotted_support(p);
        } else if constexpr (std::is_same_v<T, geometry::CylinderParams>) {
          return geometry::make_cylinder(p);
        } else if constexpr (std::is_same_v<T, BoxParams>) {
          return geometry::make_box(p.min_corner, p.max_corner);
        } else if constexpr (std::is_same_v<T, geometry::BladeProfileParams>) {
          return geometry::make_straight_blade(p);
        } else if constexpr (std::is_same_v<T, geometry::InclinedBladeParams>) {
          return geometry::make_inclined_blade(p);
        } else if constexpr (std::is_same_v<T, geometry::VNotchBladeParams>) {
          return geometry::make_vnotch_blade(p);
        } else if constexpr (std::is_same_v<T, geometry::SerratedBladeParams>) {
          return geometry::make_serrated_blade(p);
        } else if constexpr (std::is_same_v<T, ScissorBladeParams>) {
          return geometry::make_scissor_blade(p, p.side);
        } else {
          static_assert(std::is_same_v<T, geometry::AnvilParams>);
          return geometry::make_anvil(p);
        }
      },
      generator);
}

Tool build_tool(const ToolSpec& spec) {
  Tool tool;
  tool.spec = spec;
  geometry::TriangleMesh mesh;
  try {
    if (const auto* file = std::get_if<MeshFile>(&spec.mesh)) {
      geometry::LoadedMesh loaded = geometry::load_mesh(file->path, file->load);
      mesh = std::move(loaded.mesh);
      tool.report = std::move(loaded.report);
    } else {
      mesh = generate_mesh(std::get<MeshGenerator>(spec.mesh));
      tool.report = mesh.validate();
    }
    spec.material.material.validate();
    if (spec.material.stalk_contact) spec.material.stalk_contact->validate();
  } catch (const std::exception& e) {
    throw ToolError(where(spec) + ": " + e.what());
  }
  if (!spec.tool_from_mesh.is_rigid(1e-9)) {
    throw ToolError(where(spec) + ": tool_from_mesh is not a rigid transform (rotation not orthonormal)");
  }
  for (const Eigen::Vector3d& v : mesh.vertices()) {
    tool.reach = std::max(tool.reach, spec.tool_from_mesh.apply_point(v).norm());
  }
  auto shared = std::make_shared<const geometry::TriangleMesh>(std::move(mesh));
  tool.mesh = shared;
  tool.bvh = std::make_shared<const geometry::TriangleBvh>(shared);
  return tool;
}

dem::MeshBody to_mesh_body(const Tool& tool, dem::MaterialIndex material, double t_end) {
  dem::MeshBody body;
  body.name = tool.spec.name;
  body.bvh = tool.bvh;
  body.material = material;
  const Kinematics& kin = tool.spec.kinematics;
  body.world_from_mesh = mesh_motion_at(kin, tool.spec.tool_from_mesh, 0.0).world_from_mesh;
  if (kin.motion().kind() != Motion::Kind::kFixed) body.motion = make_motion_fn(kin, tool.spec.tool_from_mesh);
  body.max_speed = max_point_speed(kin, tool.reach, t_end);
  return body;
}

Eigen::Vector3d reference_point_world(const Tool& tool, double t) {
  return tool.spec.kinematics.at(t).world_from_tool.apply_point(tool.spec.reference_point);
}

}  // namespace stalklab::effectors
