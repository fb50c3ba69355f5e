// Mesh files in and out. Loading goes through assimp (STL ascii/binary, OBJ, PLY, glTF 2.0, and whatever else
// assimp reads); writing STL is our own code, for generated meshes. assimp stays inside mesh_loader.cpp.
//
// Loading pipeline: assimp ReadFile(Triangulate | PreTransformVertices [| JoinIdenticalVertices]) -> every mesh
// of the scene concatenated in the file's frame -> axis remap -> unit_scale -> weld bit-identical positions
// (STL is a triangle soup; OBJ and assimp split vertices per normal) -> validate().
// assimp stores coordinates as 32-bit floats: a loaded mesh is only as precise as float.
//
// Why JoinIdenticalVertices is off by default: assimp's step is not exact. Its vertex comparison uses a fixed
// epsilon of 1e-5 *file units* on positions (and on normals), so in a file written in metres features of a
// few micrometres can collapse: with assimp 5.2.5, a binary STL of a blade with a 10 um edge radius in 8
// facets came back with two corners of a facet merged, two degenerate triangles and four open edges. The exact
// weld after loading does the job the step was there for.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "geometry/triangle_mesh.h"

namespace stalklab::geometry {

// A signed axis of the file's frame.
enum class Axis : std::uint8_t { kPosX, kNegX, kPosY, kNegY, kPosZ, kNegZ };

// Which file axis becomes StalkLab's +x, +y and +z. Must use each file axis once. A remap with determinant -1
// (a mirror) also reverses the triangles' winding so that normals keep pointing the way the file meant.
struct AxisRemap {
  Axis x = Axis::kPosX;
  Axis y = Axis::kPosY;
  Axis z = Axis::kPosZ;
};

// For files whose up axis is +y (glTF by specification, many OBJ exporters): file y -> z, file z -> -y.
constexpr AxisRemap kYUpToZUp{Axis::kPosX, Axis::kNegZ, Axis::kPosY};

struct LoadOptions {
  double unit_scale = 1.0;  // [m per file unit] e.g. 1e-3 for a file in millimetres; finite, > 0
  AxisRemap axes;           // file axes -> StalkLab axes, applied before unit_scale
  ValidateOptions validate;  // degenerate policy and tolerance
  // Also run assimp's aiProcess_JoinIdenticalVertices (fuzzy, see above). Off by default.
  bool assimp_join_vertices = false;
};

struct LoadedMesh {
  TriangleMesh mesh;  // [m], StalkLab axes; mesh.source() is the path
  MeshReport report;  // validation counts and warnings (loader counts included)
};

// Throws MeshError naming `path` when the file is missing, unreadable, not a mesh assimp can read, incomplete,
// holds no triangles, has non-finite coordinates, or fails validation; or when options are invalid.
LoadedMesh load_mesh(const std::filesystem::path& path, const LoadOptions& options = {});
// The same from a file's bytes in memory (the fuzz targets, tests/fuzz): `format` is the extension assimp picks
// its reader by ("stl", "obj", "ply", "gltf", "glb"); `source_name` names the mesh in messages and is its source().
// Files the bytes refer to (an OBJ's mtllib, a glTF's buffer uri) are looked up in the working directory.
LoadedMesh load_mesh_from_memory(std::string_view bytes, const std::string& format, const std::string& source_name,
                                 const LoadOptions& options = {});

// Binary STL (80-byte header that does not start with "solid", little-endian float32). Coordinates are written
// as float: ~7 significant digits. Throws MeshError naming `path` when it cannot be written.
void write_stl_binary(const TriangleMesh& mesh, const std::filesystem::path& path);
// ASCII STL with round-trip (17 significant digit) coordinates; `solid_name` is the solid's name.
void write_stl_ascii(const TriangleMesh& mesh, const std::filesystem::path& path,
                     const std::string& solid_name = "stalklab");

}  // namespace stalklab::geometry
