// A rigid tool: a triangle mesh, a contact material, a prescribed motion and the frames that place them.
//
// Frames (named as in geometry/rigid_transform.h):
//   mesh frame  the coordinates of the mesh file or generator;
//   tool frame  the tool's own frame, the one the kinematics moves; `tool_from_mesh` places the mesh in it
//               (e.g. a scissor blade's tool origin at its pivot, the mesh offset from it);
//   world       `kinematics.at(t).world_from_tool`; at t = 0 the kinematics' start pose.
// The engine sees world_from_mesh = world_from_tool * tool_from_mesh (make_motion_fn in kinematics.h).
//
// Tools are described in TOML (load_tool_toml; the schema is in tool_toml.h, examples in examples/tools/).
// Every user-facing problem is a ToolError whose message starts with "FILE:key.path: " and says what would be
// valid; an unknown key is an error, with the valid keys listed.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "dem/material.h"
#include "dem/mesh_body.h"
#include "effectors/kinematics.h"
#include "effectors/rig_meshes.h"
#include "geometry/blade_generators.h"
#include "geometry/mesh_generators.h"
#include "geometry/mesh_loader.h"
#include "geometry/triangle_bvh.h"
#include "geometry/triangle_mesh.h"

namespace stalklab::effectors {

// A bad tool description or a tool that cannot be built; the message names the file and key.
class ToolError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// ---- contact material ----

struct ToolMaterial {
  dem::Material material;  // name, density [kg/m^3], Young's modulus [Pa], Poisson ratio [-]
  // The tool–stalk interaction (restitution, friction, rolling friction) when the tool file gives it or the
  // preset has it from the paper; otherwise the scenario sets it.
  std::optional<dem::InteractionProperties> stalk_contact;
};

// Presets: "steel" (paper: E 2.06e11 Pa, nu 0.30, 7850 kg/m^3; stalk–steel e 0.365, mu_s 0.268, mu_r 0.08),
// "aluminium", "rubber" (gripper pads), "pla" (printed fingers). Only steel's values come from the paper; the
// others are typical handbook values and carry no stalk contact. Throws ToolError listing the presets.
ToolMaterial tool_material_preset(const std::string& name);
std::vector<std::string> tool_material_preset_names();

// ---- mesh source ----

struct MeshFile {
  std::filesystem::path path;  // resolved (TOML-relative paths are made relative to the TOML file's folder)
  geometry::LoadOptions load;  // unit_scale [m per file unit] and axis remap
};

// An axis-aligned box between two corners [m].
struct BoxParams {
  Eigen::Vector3d min_corner = Eigen::Vector3d(-5e-3, -5e-3, 0.0);  // [m] (3)
  Eigen::Vector3d max_corner = Eigen::Vector3d(5e-3, 5e-3, 10e-3);  // [m] (3) > min_corner on every axis
};

// One blade of a bypass scissor pair (geometry::make_scissor_blade), open, in the pair's frame (pivot at
// geometry::scissor_pivot).
struct ScissorBladeParams : geometry::ScissorParams {
  geometry::ScissorSide side = geometry::ScissorSide::kLower;  // TOML `which = "lower" | "upper"` (required there)
};

// A mesh made by a generator of geometry/mesh_generators.h, geometry/blade_generators.h or
// effectors/rig_meshes.h, from its parameters.
using MeshGenerator = std::variant<geometry::ShearBladeParams, geometry::BendingIndenterParams,
                                   geometry::BendingSupportsParams, geometry::SupportPlateParams,
                                   SlottedSupportParams, geometry::CylinderParams, BoxParams,
                                   geometry::BladeProfileParams, geometry::InclinedBladeParams,
                                   geometry::VNotchBladeParams, geometry::SerratedBladeParams, ScissorBladeParams,
                                   geometry::AnvilParams>;

// The TOML name of a generator: "shear_blade", "bending_indenter", "bending_supports", "support_plate",
// "slotted_support", "cylinder", "box", "straight_blade", "inclined_blade", "vnotch_blade", "serrated_blade",
// "scissor_blade", "anvil".
std::string mesh_generator_name(const MeshGenerator& generator);
// Runs the generator. Throws geometry::MeshError naming the generator and parameter.
geometry::TriangleMesh generate_mesh(const MeshGenerator& generator);

using MeshSource = std::variant<MeshFile, MeshGenerator>;

// ---- the description ----

struct ToolSpec {
  std::string name = "tool";
  std::string source;  // where the description came from (TOML file), for messages; empty when made in code
  MeshSource mesh = MeshGenerator{geometry::ShearBladeParams{}};
  ToolMaterial material = tool_material_preset("steel");
  geometry::RigidTransform tool_from_mesh;  // places the mesh in the tool frame
  Kinematics kinematics;                    // motion of the tool frame, with world_from_tool at t = 0
  // [m] (3) tool frame: the point the tool's torque is reported about (a scissor's pivot, a finger's hinge).
  Eigen::Vector3d reference_point = Eigen::Vector3d::Zero();
};

// Reads a tool TOML file. Relative mesh paths resolve against the file's folder. Throws ToolError
// "FILE:key.path: ..." for syntax errors (with line and column), unknown keys (listing the valid ones), wrong
// types, out-of-range values (with the valid range) and a missing mesh file (naming the TOML file and the path).
ToolSpec load_tool_toml(const std::filesystem::path& path);
// The same from TOML text; `source_name` names it in messages, `base_dir` resolves relative mesh paths.
ToolSpec parse_tool_toml(std::string_view toml_text, const std::string& source_name,
                         const std::filesystem::path& base_dir);

// ---- the built tool ----

struct Tool {
  ToolSpec spec;
  std::shared_ptr<const geometry::TriangleMesh> mesh;  // mesh frame [m], validated
  std::shared_ptr<const geometry::TriangleBvh> bvh;    // over `mesh`
  geometry::MeshReport report;  // validation counts and warnings (open edges, winding), for the caller to print
  double reach = 0.0;           // [m] largest distance of a mesh vertex from the tool-frame origin
};

// Loads or generates the mesh, validates it (degenerate triangles dropped; open or inconsistent meshes are
// warnings in `report`) and builds its BVH. Throws ToolError naming spec.source and the mesh.
Tool build_tool(const ToolSpec& spec);

// The engine's mesh body: the tool's BVH, contact material index, motion (empty for a fixed tool) and
// max_speed = max_point_speed(kinematics, reach, t_end) [m/s].
dem::MeshBody to_mesh_body(const Tool& tool, dem::MaterialIndex material, double t_end = kInfinity);

// The torque reference point in world coordinates at time t [m].
Eigen::Vector3d reference_point_world(const Tool& tool, double t);

}  // namespace stalklab::effectors
