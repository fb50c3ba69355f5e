// Fuzz target: the mesh loader (geometry/mesh_loader.h) on the bytes of one file, through assimp's reader for
// STALKLAB_FUZZ_MESH_FORMAT ("stl", "obj", "ply", "gltf"; a glTF input starting with the binary magic "glTF" goes
// to the .glb reader). A MeshError naming the file is the clear-error path.
#include <string>

#include "geometry/mesh_loader.h"
#include "geometry/triangle_mesh.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stalklab;
  const std::string_view bytes = fuzz::as_text(data, size);
  std::string format = STALKLAB_FUZZ_MESH_FORMAT;
  if (format == "gltf" && bytes.substr(0, 4) == "glTF") format = "glb";
  const std::string source = "fuzz_input." + format;
  try {
    const geometry::LoadedMesh loaded = geometry::load_mesh_from_memory(bytes, format, source);
    if (loaded.mesh.num_triangles() <= 0) fuzz::finding("a mesh without triangles was accepted");
  } catch (const geometry::MeshError& e) {
    fuzz::expect_named(e, source);
  }
  return 0;
}
