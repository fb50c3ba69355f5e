// `stalklab mesh`: writes the test-rig meshes and the bundled cutter blades (effectors/rig_meshes.h) with given
// parameters, and `stalklab tool check`: loads tool TOML files and prints what they build. main.cpp parses argv
// into these structs (CLI11 lives there only; option names carry their unit: --blade-width-mm, --wedge-angle-deg).
#pragma once

#include <string>
#include <vector>

#include "effectors/rig_meshes.h"

namespace stalklab::app {

struct MeshOptions {
  effectors::RigMeshParams params;  // SI; the CLI converts from mm and degrees once
  std::string out = "meshes";       // output folder (created if missing)
  std::vector<std::string> only;    // rig mesh names to write (effectors::rig_mesh_names()); empty = all
  bool ascii = false;               // ASCII STL (17 significant digits) instead of binary (float32)
};
// Writes OUT/NAME.stl for each rig mesh (the cutter blades in OUT/blades/) and prints one line per file
// (triangles, closed, bounding box in mm) and the options that reproduce them. Returns 0; throws on invalid
// parameters or unwritable files.
int run_mesh_command(const MeshOptions& opt);

struct ToolCheckOptions {
  std::vector<std::string> files;  // tool TOML files
};
// Loads and builds each tool; prints its mesh report, material, kinematics kind, end time, reach and speed
// bound. Returns 0 when all load, 1 otherwise (each failure's message names the file and key).
int run_tool_check_command(const ToolCheckOptions& opt);

}  // namespace stalklab::app
