#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "geometry/mesh_generators.h"
#include "geometry/mesh_loader.h"
#include "tests/geometry/geometry_test_util.h"

namespace stalklab::geometry {
namespace {

using test::signed_volume;
using test::TempDir;
using test::write_text;

// A closed box off the origin with unequal sides, so that any axis mix-up shows in the bounding box.
LoadOptions with_scale(double unit_scale) {
  LoadOptions o;
  o.unit_scale = unit_scale;
  return o;
}
LoadOptions with_axes(AxisRemap axes) {
  LoadOptions o;
  o.axes = axes;
  return o;
}
LoadOptions refusing_degenerate() {
  LoadOptions o;
  o.validate.degenerate = DegeneratePolicy::kRefuse;
  return o;
}

TriangleMesh reference_box() { return make_box({-1e-3, -2e-3, 0.5e-3}, {3e-3, 2.5e-3, 5e-3}); }

std::string obj_text(const TriangleMesh& m, double scale = 1.0) {
  std::ostringstream s;
  s.precision(17);
  s << "# written by test_mesh_loader\no box\n";
  for (const Eigen::Vector3d& v : m.vertices()) {
    s << "v " << scale * v.x() << " " << scale * v.y() << " " << scale * v.z() << "\n";
  }
  for (const Triangle& t : m.triangles()) s << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  return s.str();
}

std::string ply_text(const TriangleMesh& m) {
  std::ostringstream s;
  s.precision(17);
  s << "ply\nformat ascii 1.0\ncomment written by test_mesh_loader\n"
    << "element vertex " << m.num_vertices() << "\nproperty float x\nproperty float y\nproperty float z\n"
    << "element face " << m.num_triangles() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Eigen::Vector3d& v : m.vertices()) s << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const Triangle& t : m.triangles()) s << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return s.str();
}

// glTF 2.0: JSON + external little-endian .bin (float32 positions, uint32 indices).
void write_gltf(const TriangleMesh& m, const std::filesystem::path& gltf_path) {
  const std::filesystem::path bin_path = gltf_path.parent_path() / (gltf_path.stem().string() + ".bin");
  std::string bin;
  const auto put = [&bin](const void* p, std::size_t n) { bin.append(static_cast<const char*>(p), n); };
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (const Eigen::Vector3d& v : m.vertices()) {
    const Eigen::Vector3f f = v.cast<float>();
    lo = lo.cwiseMin(f);
    hi = hi.cwiseMax(f);
    put(f.data(), 12);
  }
  const std::size_t positions_bytes = bin.size();
  for (const Triangle& t : m.triangles()) {
    for (int i : t) {
      const auto u = static_cast<std::uint32_t>(i);
      put(&u, 4);
    }
  }
  const std::size_t index_bytes = bin.size() - positions_bytes;
  write_text(bin_path, bin);
  std::ostringstream j;
  j.precision(9);
  j << "{\n \"asset\": {\"version\": \"2.0\", \"generator\": \"test_mesh_loader\"},\n"
    << " \"scene\": 0, \"scenes\": [{\"nodes\": [0]}], \"nodes\": [{\"mesh\": 0}],\n"
    << " \"meshes\": [{\"primitives\": [{\"attributes\": {\"POSITION\": 0}, \"indices\": 1, \"mode\": 4}]}],\n"
    << " \"buffers\": [{\"uri\": \"" << bin_path.filename().string() << "\", \"byteLength\": " << bin.size()
    << "}],\n"
    << " \"bufferViews\": [{\"buffer\": 0, \"byteOffset\": 0, \"byteLength\": " << positions_bytes
    << ", \"target\": 34962},\n"
    << "                  {\"buffer\": 0, \"byteOffset\": " << positions_bytes << ", \"byteLength\": " << index_bytes
    << ", \"target\": 34963}],\n"
    << " \"accessors\": [{\"bufferView\": 0, \"componentType\": 5126, \"count\": " << m.num_vertices()
    << ", \"type\": \"VEC3\", \"min\": [" << lo.x() << ", " << lo.y() << ", " << lo.z() << "], \"max\": ["
    << hi.x() << ", " << hi.y() << ", " << hi.z() << "]},\n"
    << "               {\"bufferView\": 1, \"componentType\": 5125, \"count\": " << 3 * m.num_triangles()
    << ", \"type\": \"SCALAR\"}]\n}\n";
  write_text(gltf_path, j.str());
}

void expect_box_like(const LoadedMesh& loaded, const TriangleMesh& reference, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(loaded.mesh.num_triangles(), reference.num_triangles());
  EXPECT_EQ(loaded.mesh.num_vertices(), reference.num_vertices());  // welded back to 8 corners
  // assimp stores float: compare to float precision.
  constexpr double kTol = 1e-9;  // [m]
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(loaded.mesh.bounding_box().min[k], reference.bounding_box().min[k], kTol) << "axis " << k;
    EXPECT_NEAR(loaded.mesh.bounding_box().max[k], reference.bounding_box().max[k], kTol) << "axis " << k;
  }
  EXPECT_TRUE(loaded.report.closed()) << loaded.report.summary();
  EXPECT_TRUE(loaded.report.consistently_wound()) << loaded.report.summary();
  EXPECT_NEAR(signed_volume(loaded.mesh), signed_volume(reference), 1e-6 * signed_volume(reference));
  EXPECT_EQ(loaded.mesh.source(), loaded.report.source);
}

TEST(MeshLoader, AllFormatsGiveTheSameMesh) {
  const TempDir dir("formats");
  const TriangleMesh box = reference_box();
  write_stl_ascii(box, dir / "box_ascii.stl");
  write_stl_binary(box, dir / "box_binary.stl");
  write_text(dir / "box.obj", obj_text(box));
  write_text(dir / "box.ply", ply_text(box));
  write_gltf(box, dir / "box.gltf");
  for (const char* name : {"box_ascii.stl", "box_binary.stl", "box.obj", "box.ply", "box.gltf"}) {
    const LoadedMesh loaded = load_mesh(dir / name);
    expect_box_like(loaded, box, name);
    EXPECT_NE(loaded.mesh.source().find(name), std::string::npos);
  }
}

TEST(MeshLoader, BinaryStlHeaderDoesNotLookLikeAscii) {
  const TempDir dir("header");
  write_stl_binary(reference_box(), dir / "b.stl");
  std::ifstream in(dir / "b.stl", std::ios::binary);
  char head[5];
  in.read(head, 5);
  EXPECT_NE(std::string(head, 5), "solid");
  EXPECT_EQ(std::filesystem::file_size(dir / "b.stl"), 84u + 50u * 12u);
}

TEST(MeshLoader, UnitScaleConvertsMillimetres) {
  const TempDir dir("units");
  const TriangleMesh box = reference_box();
  write_text(dir / "box_mm.obj", obj_text(box, 1e3));  // the same box written in millimetres
  const LoadedMesh loaded = load_mesh(dir / "box_mm.obj", with_scale(1e-3));
  expect_box_like(loaded, box, "box_mm.obj");
  EXPECT_THROW(load_mesh(dir / "box_mm.obj", with_scale(0.0)), MeshError);
}

TEST(MeshLoader, AxisRemapRotatesAndKeepsOutwardNormals) {
  const TempDir dir("axes");
  const TriangleMesh box = reference_box();
  write_text(dir / "box.obj", obj_text(box));
  // Y-up file: our z is the file's y, our y is minus the file's z.
  const LoadedMesh y_up = load_mesh(dir / "box.obj", with_axes(kYUpToZUp));
  const Aabb& b = box.bounding_box();
  EXPECT_NEAR(y_up.mesh.bounding_box().min.z(), b.min.y(), 1e-9);
  EXPECT_NEAR(y_up.mesh.bounding_box().max.z(), b.max.y(), 1e-9);
  EXPECT_NEAR(y_up.mesh.bounding_box().min.y(), -b.max.z(), 1e-9);
  EXPECT_NEAR(y_up.mesh.bounding_box().max.y(), -b.min.z(), 1e-9);
  EXPECT_GT(signed_volume(y_up.mesh), 0.0);
  // A mirror (x -> -x) must also keep the normals outward: the loader reverses the winding.
  const LoadedMesh mirrored = load_mesh(dir / "box.obj", with_axes({Axis::kNegX, Axis::kPosY, Axis::kPosZ}));
  EXPECT_NEAR(mirrored.mesh.bounding_box().min.x(), -b.max.x(), 1e-9);
  EXPECT_NEAR(signed_volume(mirrored.mesh), signed_volume(box), 1e-6 * signed_volume(box));
  // Using a file axis twice is refused.
  EXPECT_THROW(load_mesh(dir / "box.obj", with_axes({Axis::kPosX, Axis::kPosX, Axis::kPosZ})), MeshError);
}

void expect_error_naming(const std::filesystem::path& path, const std::string& also, const LoadOptions& options = {}) {
  try {
    load_mesh(path, options);
    FAIL() << "expected MeshError for " << path;
  } catch (const MeshError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(also), std::string::npos) << msg;
  }
}

TEST(MeshLoader, MissingFileIsAnErrorNamingThePath) {
  const TempDir dir("missing");
  expect_error_naming(dir / "no_such_blade.stl", "not found");
}

TEST(MeshLoader, FolderIsAnErrorNamingThePath) {
  const TempDir dir("folder");
  std::filesystem::create_directories(dir / "looks_like.stl");
  expect_error_naming(dir / "looks_like.stl", "not a regular file");
}

TEST(MeshLoader, GarbageFileIsAnErrorNamingThePath) {
  const TempDir dir("garbage");
  write_text(dir / "garbage.stl", "this is not a mesh\n\x01\x02\x03");
  expect_error_naming(dir / "garbage.stl", "could not be read as a mesh");
  write_text(dir / "garbage.gltf", "{ \"not\": \"gltf\" ");
  expect_error_naming(dir / "garbage.gltf", "could not be read as a mesh");
}

// assimp 5.2's PLY reader never returned on these headers (found by tests/fuzz's mesh_ply target); the loader checks
// the header first. Also through load_mesh_from_memory, which the fuzz target uses.
TEST(MeshLoader, BrokenPlyHeaderIsAnErrorNamingThePathAndLine) {
  const TempDir dir("ply_header");
  const TriangleMesh box = reference_box();
  const std::string good = ply_text(box);
  const auto with = [&good](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  write_text(dir / "no_end_header.ply", with("end_header", "end"));
  expect_error_naming(dir / "no_end_header.ply", "'end' is not a header keyword");
  write_text(dir / "huge_count.ply",
             with("element vertex " + std::to_string(box.num_vertices()), "element vertex 4000000000"));
  expect_error_naming(dir / "huge_count.ply", "declares 4000000000 entries");
  write_text(dir / "good.ply", good);
  EXPECT_EQ(load_mesh(dir / "good.ply").mesh.num_triangles(), box.num_triangles());
  try {
    load_mesh_from_memory(with("end_header", "end"), "ply", "in_memory.ply");
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("in_memory.ply': PLY header line"), std::string::npos) << e.what();
  }
}

// An ASCII PLY body that does not match its header (found by the mesh_ply fuzz target: assimp 5.2 built faces of
// fewer than three indices from such bodies and its triangulation aborted the process) is refused naming the line
// and what it holds; a body that matches, with blank lines and CRLF endings, loads.
TEST(MeshLoader, AsciiPlyBodyThatDoesNotMatchItsHeaderIsAnErrorNamingTheLine) {
  const TempDir dir("ply_body");
  const TriangleMesh box = reference_box();
  const std::string good = ply_text(box);
  const std::size_t body = good.find("end_header\n") + 11;
  const int nv = box.num_vertices(), nt = box.num_triangles();
  const int first_face_line = 10 + nv + 1;  // the header is 10 lines
  // the good body with line `k` (1-based, counted over the whole file) replaced by `text`
  const auto line_replaced = [&good](int k, const std::string& text) {
    std::size_t at = 0;
    for (int i = 1; i < k; ++i) at = good.find('\n', at) + 1;
    return std::string(good).replace(at, good.find('\n', at) - at, text);
  };
  const auto expect_refused = [&](const std::string& file, const std::string& text, const std::string& what) {
    write_text(dir / file, text);
    expect_error_naming(dir / file, what);
  };
  expect_refused("word.ply", line_replaced(12, "1 0 on"), "PLY line 12: vertex 1: 'on' is not a number");
  expect_refused("short_vertex.ply", line_replaced(11, "0 0"), "PLY line 11: vertex 0 ends before its 'z'");
  expect_refused("extra_value.ply", line_replaced(11, "0 0 0 7"), "PLY line 11: vertex 0: '7' after the values");
  expect_refused("two_index_face.ply", line_replaced(first_face_line, "2 0 1"),
                 "PLY line " + std::to_string(first_face_line) + ": face 0 lists 2 vertex indices");
  expect_refused("index_out.ply", line_replaced(first_face_line, "3 0 1 " + std::to_string(nv)),
                 "vertex index " + std::to_string(nv) + " is outside the " + std::to_string(nv) + " vertices");
  expect_refused("float_index.ply", line_replaced(first_face_line, "3 0 1.5 2"), "is not an integer");
  expect_refused("truncated.ply", good.substr(0, good.rfind('\n', good.size() - 2) + 1),
                 "the file ends at face " + std::to_string(nt - 1));
  expect_refused("trailing.ply", good + "3 0 1 2\n", "a line after the last entry");
  // one vertex line too many: the last vertex line is read as the first face
  expect_refused("vertex_too_many.ply", std::string(good).insert(body, "0 0 1\n"),
                 "PLY line " + std::to_string(first_face_line) + ": face 0: its 'vertex_indices' count");
  expect_refused("property_first.ply", std::string(good).insert(good.find("element vertex"), "property float w\n"),
                 "a property before any element");
  // a blank line between entries (assimp reads it as an entry of no values) is refused; CRLF line ends and blank
  // lines after the last entry load
  std::string blank = good;
  blank.insert(good.find('\n', body) + 1, "\n");
  expect_refused("blank.ply", blank, "PLY line 12: a blank line between entries");
  std::string crlf;
  for (char c : good + "\n\n") crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  write_text(dir / "crlf.ply", crlf);
  EXPECT_EQ(load_mesh(dir / "crlf.ply").mesh.num_triangles(), nt);
}

TEST(MeshLoader, ZeroTrianglesIsAnErrorNamingThePath) {
  const TempDir dir("empty");
  // Vertices but no faces (assimp refuses it), and a binary STL that declares zero triangles.
  write_text(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expect_error_naming(dir / "points.obj", "");
  write_stl_binary(TriangleMesh(), dir / "empty.stl");
  expect_error_naming(dir / "empty.stl", "");
  // Only a line primitive: assimp reads it, the loader skips it and finds no triangles.
  write_text(dir / "line.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n");
  try {
    load_mesh(dir / "line.obj");
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find((dir / "line.obj").string()), std::string::npos) << msg;
    EXPECT_TRUE(msg.find("no triangles") != std::string::npos || msg.find("could not be read") != std::string::npos)
        << msg;
  }
}

TEST(MeshLoader, NanVertexIsAnErrorNamingThePath) {
  const TempDir dir("nan");
  TriangleMesh box = reference_box();
  std::vector<Eigen::Vector3d> v = box.vertices();
  v[3].y() = std::numeric_limits<double>::quiet_NaN();
  write_stl_binary(TriangleMesh(v, box.triangles(), "nan"), dir / "nan.stl");
  expect_error_naming(dir / "nan.stl", "non-finite");
}

TEST(MeshLoader, DegenerateTrianglesInAFileAreDroppedOrRefused) {
  const TempDir dir("degenerate");
  // A closed box plus one zero-area triangle along an edge.
  std::string text = obj_text(reference_box());
  text += "f 1 1 2\n";
  write_text(dir / "degenerate.obj", text);
  const LoadedMesh loaded = load_mesh(dir / "degenerate.obj");
  EXPECT_EQ(loaded.report.n_degenerate, 1);
  EXPECT_EQ(loaded.report.n_degenerate_dropped, 1);
  EXPECT_EQ(loaded.mesh.num_triangles(), 12);
  EXPECT_TRUE(loaded.report.closed());
  expect_error_naming(dir / "degenerate.obj", "degenerate", refusing_degenerate());
}

TEST(MeshLoader, OpenSheetLoadsWithWarnings) {
  const TempDir dir("sheet");
  write_stl_ascii(make_flat_grid(4e-3, 4e-3, 4, 4), dir / "sheet.stl");
  const LoadedMesh loaded = load_mesh(dir / "sheet.stl");
  EXPECT_EQ(loaded.mesh.num_triangles(), 32);
  EXPECT_EQ(loaded.mesh.num_vertices(), 25);
  EXPECT_EQ(loaded.report.n_open_edges, 16);
  EXPECT_FALSE(loaded.report.warnings.empty());
}

TEST(MeshLoader, WritingIntoAMissingFolderIsAnErrorNamingThePath) {
  const TempDir dir("nowrite");
  const auto path = dir / "no_such_folder" / "out.stl";
  try {
    write_stl_binary(reference_box(), path);
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(write_stl_ascii(reference_box(), path), MeshError);
}

}  // namespace
}  // namespace stalklab::geometry
