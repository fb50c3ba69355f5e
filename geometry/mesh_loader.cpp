// The only file that includes assimp.
#include "geometry/mesh_loader.h"

#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <locale>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

namespace stalklab::geometry {
namespace {

// PreTransformVertices: without it node transforms are lost. JoinIdenticalVertices only on request (header).
constexpr unsigned kImportFlags = aiProcess_Triangulate | aiProcess_PreTransformVertices;

struct AxisPick {
  int file_axis;  // 0, 1, 2
  double sign;    // +1 or -1
};

AxisPick pick(Axis a) {
  switch (a) {
    case Axis::kPosX: return {0, 1.0};
    case Axis::kNegX: return {0, -1.0};
    case Axis::kPosY: return {1, 1.0};
    case Axis::kNegY: return {1, -1.0};
    case Axis::kPosZ: return {2, 1.0};
    case Axis::kNegZ: return {2, -1.0};
  }
  return {0, 1.0};
}

// Rows: StalkLab axis i = sign * file axis. Throws MeshError if a file axis is used twice.
Eigen::Matrix3d remap_matrix(const AxisRemap& remap, const std::string& path) {
  const std::array<AxisPick, 3> picks{pick(remap.x), pick(remap.y), pick(remap.z)};
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  std::array<int, 3> used{0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    m(i, picks[i].file_axis) = picks[i].sign;
    ++used[picks[i].file_axis];
  }
  if (used != std::array<int, 3>{1, 1, 1}) {
    throw MeshError("mesh '" + path +
                    "': axis remap uses a file axis twice; valid remaps name each of the file's x, y and z once "
                    "(with any sign), e.g. kYUpToZUp = {+x, -z, +y}");
  }
  return m;
}

void write_le_u32(std::ostream& out, std::uint32_t v) {
  const unsigned char b[4] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8),
                              static_cast<unsigned char>(v >> 16), static_cast<unsigned char>(v >> 24)};
  out.write(reinterpret_cast<const char*>(b), 4);
}

void write_le_f32(std::ostream& out, double value) {
  const auto f = static_cast<float>(value);
  std::uint32_t bits = 0;
  static_assert(sizeof(float) == 4);
  std::memcpy(&bits, &f, 4);
  write_le_u32(out, bits);
}

std::ofstream open_for_writing(const std::filesystem::path& path, std::ios::openmode mode) {
  std::ofstream out(path, mode | std::ios::trunc);
  if (!out) {
    throw MeshError("mesh file '" + path.string() +
                    "' cannot be opened for writing; the folder must exist and be writable");
  }
  return out;
}

void finish_writing(std::ofstream& out, const std::filesystem::path& path) {
  out.flush();
  if (!out) throw MeshError("mesh file '" + path.string() + "': write failed (disk full or file not writable?)");
}

}  // namespace

namespace {

void check_options(const LoadOptions& options, const std::string& name) {
  if (!(options.unit_scale > 0.0) || !std::isfinite(options.unit_scale)) {
    std::ostringstream s;
    s << "mesh '" << name << "': unit_scale = " << options.unit_scale
      << "; valid is a finite number > 0 in metres per file unit (1 for metres, 1e-3 for millimetres)";
    throw MeshError(s.str());
  }
}

// One PLY element of a header: its name, count and properties (a list property has a count type and an item type).
struct PlyProperty {
  std::string name;
  bool list = false;
  bool integer = false;        // the (item) type is an integer type
  bool count_integer = true;   // a list's count type is an integer type (always, for a valid header)
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

bool ply_integer_type(const std::string& t) {
  for (const char* i : {"char", "uchar", "short", "ushort", "int", "uint", "int8", "uint8", "int16", "uint16", "int32",
                        "uint32"})
    if (t == i) return true;
  return false;
}
bool ply_type(const std::string& t) {
  return ply_integer_type(t) || t == "float" || t == "double" || t == "float32" || t == "float64";
}

// The body of an ASCII PLY file against its header: one entry per line, each with its properties' values (a list:
// its count, then that many items), numbers only, integers where the type is one, a face's vertex indices at least
// three and within the vertex count, nothing after the last entry. assimp 5.2's PLY reader builds faces with fewer
// than three indices from a body that does not match its header, and its triangulation then aborts the process on
// an assertion (tests/fuzz/open/mesh_ply). `pos`: the first byte after 'end_header'.
void check_ply_ascii_body(std::string_view bytes, std::size_t pos, int line_no, const std::vector<PlyElement>& elements,
                          const std::string& name) {
  long long vertices = 0;
  for (const PlyElement& e : elements)
    if (e.name == "vertex") vertices = e.count;
  const auto fail = [&name](int line, const std::string& what) {
    throw MeshError("mesh file '" + name + "': PLY line " + std::to_string(line) + ": " + what +
                    "; an ASCII PLY body holds one line per element entry, with the values its header declares");
  };
  // The next line; false at the end of the file (blank lines there are allowed, not between entries: assimp reads a
  // blank line as an entry of no values and aborts as above).
  auto next_line = [&](std::string_view& line) {
    const int first = line_no + 1;
    while (pos < bytes.size()) {
      std::size_t eol = bytes.find('\n', pos);
      if (eol == std::string_view::npos) eol = bytes.size();
      line = bytes.substr(pos, eol - pos);
      pos = eol + 1;
      ++line_no;
      if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
      if (line_no != first) fail(first, "a blank line between entries");
      return true;
    }
    return false;
  };
  for (const PlyElement& e : elements) {
    for (long long entry = 0; entry < e.count; ++entry) {
      std::string_view line;
      if (!next_line(line))
        fail(line_no, "the file ends at " + e.name + " " + std::to_string(entry) + " of the " + std::to_string(e.count) +
                          " its header declares");
      std::istringstream words{std::string(line)};
      words.imbue(std::locale::classic());
      const std::string where = e.name + " " + std::to_string(entry);
      auto number = [&](bool integer, const std::string& what) {
        std::string w;
        if (!(words >> w)) fail(line_no, where + " ends before its " + what);
        char* end = nullptr;
        const double v = std::strtod(w.c_str(), &end);
        if (end == w.c_str() || *end != '\0' || !std::isfinite(v)) fail(line_no, where + ": '" + w + "' is not a number");
        if (integer && v != std::floor(v)) fail(line_no, where + ": its " + what + " '" + w + "' is not an integer");
        return v;
      };
      for (const PlyProperty& p : e.properties) {
        if (!p.list) {
          number(p.integer, "'" + p.name + "'");
          continue;
        }
        const double n = number(true, "'" + p.name + "' count");
        const bool face = e.name == "face" && (p.name == "vertex_indices" || p.name == "vertex_index");
        if (n < 0 || n > 1e6) fail(line_no, where + ": a list of " + std::to_string(static_cast<long long>(n)) + " items");
        if (face && n < 3) fail(line_no, where + " lists " + std::to_string(static_cast<long long>(n)) +
                                             " vertex indices; a face needs at least 3");
        for (long long k = 0; k < static_cast<long long>(n); ++k) {
          const double index = number(p.integer || face, "'" + p.name + "' item " + std::to_string(k));
          if (face && (index < 0 || index >= static_cast<double>(vertices)))
            fail(line_no, where + ": vertex index " + std::to_string(static_cast<long long>(index)) +
                              " is outside the " + std::to_string(vertices) + " vertices");
        }
      }
      std::string extra;
      if (words >> extra) fail(line_no, where + ": '" + extra + "' after the values its header declares");
    }
  }
  std::string_view line;
  if (next_line(line)) fail(line_no, "a line after the last entry the header declares");
}

// assimp 5.2's PLY reader never returns on a header without 'end_header' (an unknown keyword, a truncated header)
// and allocates whatever an element line declares: the header is checked here first, and an ASCII body against it
// (check_ply_ascii_body). `bytes`: the whole file.
void check_ply_header(std::string_view bytes, const std::string& name) {
  const auto fail = [&name](int line, const std::string& what) {
    throw MeshError("mesh file '" + name + "': PLY header line " + std::to_string(line) + ": " + what +
                    "; a PLY header is 'ply', 'format ascii|binary_little_endian|binary_big_endian 1.0', then "
                    "element, property, comment or obj_info lines, and ends with 'end_header'");
  };
  std::size_t pos = 0;
  int line_no = 0;
  bool ascii = false;
  std::vector<PlyElement> elements;
  while (true) {
    if (pos >= bytes.size()) fail(line_no, "the file ends before 'end_header'");
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) eol = bytes.size();
    std::string_view line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::istringstream words{std::string(line)};
    std::string keyword;
    words >> keyword;
    if (line_no == 1) {
      if (keyword != "ply") fail(1, "expected 'ply'");
      continue;
    }
    if (keyword == "end_header") {
      if (ascii) check_ply_ascii_body(bytes, pos, line_no, elements, name);
      return;
    }
    if (keyword == "format") {
      std::string f;
      words >> f;
      ascii = f == "ascii";
    } else if (keyword == "element") {
      std::string element;
      long long count = -1;
      words >> element >> count;
      if (element.empty() || count < 0) fail(line_no, "expected 'element NAME COUNT'");
      // Every element takes at least one byte after the header, in any format.
      if (static_cast<unsigned long long>(count) > bytes.size())
        fail(line_no, "element '" + element + "' declares " + std::to_string(count) + " entries but the file has " +
                          std::to_string(bytes.size()) + " bytes");
      elements.push_back({element, count, {}});
    } else if (keyword == "property") {
      if (elements.empty()) fail(line_no, "a property before any element");
      std::string type;
      words >> type;
      PlyProperty p;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> p.name;
        if (!ply_integer_type(count_type) || !ply_type(item_type) || p.name.empty())
          fail(line_no, "expected 'property list COUNT_TYPE ITEM_TYPE NAME' with an integer count type");
        p.list = true;
        p.integer = ply_integer_type(item_type);
      } else {
        words >> p.name;
        if (!ply_type(type) || p.name.empty())
          fail(line_no, "expected 'property TYPE NAME' with TYPE one of char, uchar, short, ushort, int, uint, float, "
                        "double (or int8 ... float64)");
        p.integer = ply_integer_type(type);
      }
      elements.back().properties.push_back(p);
    } else if (keyword != "comment" && keyword != "obj_info") {
      fail(line_no, "'" + keyword + "' is not a header keyword (valid: format, element, property, comment, "
                    "obj_info, end_header)");
    }
  }
}

bool is_ply(std::string_view format_or_extension) {
  std::string f(format_or_extension);
  if (!f.empty() && f.front() == '.') f.erase(0, 1);
  for (char& c : f) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return f == "ply";
}

// The scene assimp read (or nullptr) -> the mesh in StalkLab axes and metres, welded and validated.
LoadedMesh scene_to_mesh(const Assimp::Importer& importer, const aiScene* scene, const std::string& name,
                         const LoadOptions& options, const Eigen::Matrix3d& remap) {
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    const char* why = importer.GetErrorString();
    throw MeshError("mesh file '" + name + "' could not be read as a mesh (assimp: " +
                    std::string(why && *why ? why : "scene incomplete or without a root node") +
                    "); valid inputs are STL (ascii or binary), OBJ, PLY or glTF 2.0 holding triangles");
  }

  std::vector<Eigen::Vector3d> vertices;
  std::vector<Triangle> triangles;
  int skipped = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const int base = static_cast<int>(vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      const Eigen::Vector3d file_point(static_cast<double>(p.x), static_cast<double>(p.y),
                                       static_cast<double>(p.z));
      vertices.push_back(options.unit_scale * (remap * file_point));
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) {
        ++skipped;  // points and lines survive aiProcess_Triangulate
        continue;
      }
      triangles.push_back({base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                           base + static_cast<int>(face.mIndices[2])});
    }
  }
  if (remap.determinant() < 0.0) {
    for (Triangle& t : triangles) std::swap(t[1], t[2]);
  }

  LoadedMesh loaded{TriangleMesh(std::move(vertices), std::move(triangles), name), {}};
  const int welded = loaded.mesh.weld_identical_vertices();
  loaded.report = loaded.mesh.validate(options.validate);
  loaded.report.n_welded_vertices = welded;
  loaded.report.n_skipped_faces = skipped;
  if (skipped > 0) {
    loaded.report.warnings.push_back("mesh '" + name + "': skipped " + std::to_string(skipped) +
                                     " point or line primitives (only triangles are used)");
  }
  return loaded;
}

}  // namespace

LoadedMesh load_mesh(const std::filesystem::path& path, const LoadOptions& options) {
  const std::string name = path.string();
  check_options(options, name);
  const Eigen::Matrix3d remap = remap_matrix(options.axes, name);

  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) {
    std::error_code cwd_ec;
    const auto cwd = std::filesystem::current_path(cwd_ec);
    throw MeshError("mesh file '" + name + "' not found (working directory '" + cwd.string() +
                    "'); give the path of an existing STL, OBJ, PLY or glTF file");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw MeshError("mesh file '" + name + "' is not a regular file; give the path of an STL, OBJ, PLY or glTF file");
  }
  if (!std::ifstream(path, std::ios::binary)) {
    throw MeshError("mesh file '" + name + "' exists but cannot be read (permissions?)");
  }

  if (is_ply(path.extension().string())) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    check_ply_header(bytes.str(), name);
  }

  Assimp::Importer importer;
  const unsigned flags = kImportFlags | (options.assimp_join_vertices ? aiProcess_JoinIdenticalVertices : 0u);
  const aiScene* scene = importer.ReadFile(name, flags);
  return scene_to_mesh(importer, scene, name, options, remap);
}

LoadedMesh load_mesh_from_memory(std::string_view bytes, const std::string& format, const std::string& source_name,
                                 const LoadOptions& options) {
  check_options(options, source_name);
  const Eigen::Matrix3d remap = remap_matrix(options.axes, source_name);
  if (bytes.empty()) {
    throw MeshError("mesh file '" + source_name + "' is empty; valid inputs are STL (ascii or binary), OBJ, PLY or "
                    "glTF 2.0 holding triangles");
  }
  if (is_ply(format)) check_ply_header(bytes, source_name);
  Assimp::Importer importer;
  const unsigned flags = kImportFlags | (options.assimp_join_vertices ? aiProcess_JoinIdenticalVertices : 0u);
  const aiScene* scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(), flags, format.c_str());
  return scene_to_mesh(importer, scene, source_name, options, remap);
}

void write_stl_binary(const TriangleMesh& mesh, const std::filesystem::path& path) {
  std::ofstream out = open_for_writing(path, std::ios::binary);
  // The header must not start with "solid", or readers take the file for ASCII STL.
  std::array<char, 80> header{};
  constexpr char kHeader[] = "StalkLab binary STL, metres";
  std::memcpy(header.data(), kHeader, sizeof(kHeader) - 1);
  out.write(header.data(), header.size());
  write_le_u32(out, static_cast<std::uint32_t>(mesh.num_triangles()));
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3d& n = mesh.normals()[t];
    for (int k = 0; k < 3; ++k) write_le_f32(out, n[k]);
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d& v = mesh.vertex(t, c);
      for (int k = 0; k < 3; ++k) write_le_f32(out, v[k]);
    }
    const char attribute[2] = {0, 0};
    out.write(attribute, 2);
  }
  finish_writing(out, path);
}

void write_stl_ascii(const TriangleMesh& mesh, const std::filesystem::path& path, const std::string& solid_name) {
  std::ofstream out = open_for_writing(path, std::ios::out);
  out.imbue(std::locale::classic());
  out.precision(17);
  out << "solid " << solid_name << "\n";
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3d& n = mesh.normals()[t];
    out << "  facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n    outer loop\n";
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d& v = mesh.vertex(t, c);
      out << "      vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
    }
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid " << solid_name << "\n";
  finish_writing(out, path);
}

}  // namespace stalklab::geometry
