#include "effectors/rig_meshes.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <locale>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "geometry/mesh_loader.h"
#include "common/units.h"

namespace stalklab::effectors {
namespace {

void require(bool ok, const char* parameter, double value, const char* valid) {
  if (ok) return;
  std::ostringstream s;
  s << "make_slotted_support: " << parameter << " = " << value << "; valid is " << valid;
  throw geometry::MeshError(s.str());
}

// Subdivisions along y so that no facet is longer than kRigFacetLength.
int segments_along(double length) {
  if (!(length > 0.0) || !std::isfinite(length)) return 1;  // the generator refuses the length itself
  return std::max(1, static_cast<int>(std::ceil(length / kRigFacetLength - 1e-9)));
}

std::string mm(double metres) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << std::setprecision(12) << metres * 1e3;
  return s.str();
}

}  // namespace

geometry::TriangleMesh make_slotted_support(const SlottedSupportParams& p) {
  require(p.width > 0.0 && std::isfinite(p.width), "width", p.width, "finite, > 0 [m]");
  require(p.thickness > 0.0 && std::isfinite(p.thickness), "thickness", p.thickness, "finite, > 0 [m]");
  require(p.slot_width > 0.0 && std::isfinite(p.slot_width), "slot_width", p.slot_width, "finite, > 0 [m]");
  require(p.length > p.slot_width && std::isfinite(p.length), "length", p.length,
          "finite, > slot_width [m] (the two blocks need a length)");
  const double half_l = 0.5 * p.length, half_s = 0.5 * p.slot_width, half_w = 0.5 * p.width;
  geometry::TriangleMesh mesh = geometry::make_box({-half_l, -half_w, -p.thickness}, {-half_s, half_w, 0.0});
  mesh.append(geometry::make_box({half_s, -half_w, -p.thickness}, {half_l, half_w, 0.0}));
  mesh.set_source("generated:slotted_support");
  return mesh;
}

geometry::BendingIndenterParams indenter_params(const RigMeshParams& p) {
  geometry::BendingIndenterParams g;
  g.nose_radius = p.indenter_radius;
  g.thickness = p.indenter_thickness;
  g.width = p.indenter_width;
  g.height = p.indenter_height;
  g.nose_segments = p.indenter_segments;
  g.width_segments = segments_along(p.indenter_width);
  return g;
}

geometry::BendingSupportsParams bending_supports_params(const RigMeshParams& p) {
  geometry::BendingSupportsParams g;
  g.span = p.span;
  g.radius = p.support_radius;
  g.length = p.support_length;
  g.segments = p.support_segments;
  g.length_segments = segments_along(p.support_length);
  return g;
}

geometry::ShearBladeParams shear_blade_params(const RigMeshParams& p) {
  geometry::ShearBladeParams g;
  g.width = p.blade_width;
  g.height = p.blade_height;
  g.thickness = p.blade_thickness;
  g.wedge_angle = p.wedge_angle;
  g.edge_radius = p.edge_radius;
  g.edge_segments = p.edge_segments;
  g.width_segments = segments_along(p.blade_width);
  return g;
}

std::vector<std::string> rig_mesh_names() {
  return {"bend_indenter",        "bend_supports",      "shear_blade_pmors",
          "shear_support",        "blades/straight_30deg", "blades/straight_blunt_r0.1mm",
          "blades/inclined_30deg", "blades/vnotch_60deg",  "blades/serrated_1mm",
          "blades/scissor_lower", "blades/scissor_upper", "blades/anvil"};
}

namespace {

// The shared blade parameters of the cutter designs: sharp, facets along y at most kRigFacetLength.
geometry::BladeProfileParams cutter_profile(const CutterBladeParams& c) {
  geometry::BladeProfileParams g;
  g.width = c.width;
  g.height = c.height;
  g.thickness = c.thickness;
  g.wedge_angle = c.wedge_angle;
  g.edge_radius = 0.0;
  g.edge_segments = c.edge_segments;
  g.width_segments = segments_along(c.width);
  return g;
}

geometry::ScissorParams scissor_params(const CutterBladeParams& c) {
  return {cutter_profile(c), c.scissor_gap, c.scissor_opening_angle, /*pivot_offset=*/0.0};
}

std::string degrees(double radians) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << std::setprecision(12) << units::degrees(radians);
  return s.str();
}

}  // namespace

std::vector<RigMesh> make_rig_meshes(const RigMeshParams& p, const std::vector<std::string>& only) {
  const std::vector<std::string> names = rig_mesh_names();
  for (const std::string& n : only) {
    if (std::find(names.begin(), names.end(), n) == names.end()) {
      std::string valid;
      for (const std::string& v : names) valid += (valid.empty() ? "" : ", ") + v;
      throw std::invalid_argument("rig mesh '" + n + "' is unknown (valid: " + valid + ")");
    }
  }
  const auto wanted = [&](const std::string& n) {
    return only.empty() || std::find(only.begin(), only.end(), n) != only.end();
  };
  const double deg = units::kDegreesPerRadian;
  std::vector<RigMesh> out;
  const auto add = [&](std::string name, std::string description, geometry::TriangleMesh mesh) {
    mesh.set_source("generated:" + name);
    geometry::ValidateOptions refuse;
    refuse.degenerate = geometry::DegeneratePolicy::kRefuse;
    RigMesh r{std::move(name), std::move(description), std::move(mesh), {}};
    r.report = r.mesh.validate(refuse);
    out.push_back(std::move(r));
  };
  if (wanted("bend_indenter")) {
    add("bend_indenter",
        "three-point bending indenter (P/3PB-like): nose radius " + mm(p.indenter_radius) + " mm, thickness " +
            mm(p.indenter_thickness) + " mm, width " + mm(p.indenter_width) + " mm",
        geometry::make_bending_indenter(indenter_params(p)));
  }
  if (wanted("bend_supports")) {
    add("bend_supports",
        "three-point bending supports: two cylinders of radius " + mm(p.support_radius) + " mm, span " +
            mm(p.span) + " mm, length " + mm(p.support_length) + " mm",
        geometry::make_bending_supports(bending_supports_params(p)));
  }
  if (wanted("shear_blade_pmors")) {
    std::ostringstream d;
    d.imbue(std::locale::classic());
    d << "razor shear blade (P/MORS-like): width " << mm(p.blade_width) << " mm, thickness "
      << mm(p.blade_thickness) << " mm, wedge " << std::setprecision(12) << p.wedge_angle * deg
      << " deg, edge radius " << mm(p.edge_radius) << " mm";
    add("shear_blade_pmors", d.str(), geometry::make_shear_blade(shear_blade_params(p)));
  }
  if (wanted("shear_support")) {
    add("shear_support",
        "shear support: plate " + mm(p.shear_support.length) + " x " + mm(p.shear_support.width) + " x " +
            mm(p.shear_support.thickness) + " mm with a " + mm(p.shear_support.slot_width) +
            " mm slot along y under the blade",
        make_slotted_support(p.shear_support));
  }
  const CutterBladeParams& c = p.blades;
  const geometry::BladeProfileParams profile = cutter_profile(c);
  const std::string plate = mm(c.width) + " mm edge, " + mm(c.thickness) + " mm thick, " + mm(c.height) +
                            " mm high, " + degrees(c.wedge_angle) + " deg wedge";
  if (wanted("blades/straight_30deg")) {
    add("blades/straight_30deg", "straight push blade, sharp: " + plate, geometry::make_straight_blade(profile));
  }
  if (wanted("blades/straight_blunt_r0.1mm")) {
    geometry::BladeProfileParams blunt = profile;
    blunt.edge_radius = c.blunt_edge_radius;
    add("blades/straight_blunt_r0.1mm",
        "straight push blade, blunt: " + plate + ", edge radius " + mm(c.blunt_edge_radius) + " mm (" +
            std::to_string(c.edge_segments) + " facets)",
        geometry::make_straight_blade(blunt));
  }
  if (wanted("blades/inclined_30deg")) {
    const geometry::InclinedBladeParams g{profile, c.sliding_angle};
    add("blades/inclined_30deg",
        "inclined blade for a sliding cut: edge rising " + degrees(c.sliding_angle) +
            " deg along +y from z = 0 at y = " + mm(-0.5 * c.width) + " mm; " + plate,
        geometry::make_inclined_blade(g));
  }
  if (wanted("blades/vnotch_60deg")) {
    const geometry::VNotchBladeParams g{profile, c.notch_angle};
    add("blades/vnotch_60deg",
        "V-notch blade: " + degrees(c.notch_angle) + " deg notch, apex at the origin; " + plate,
        geometry::make_vnotch_blade(g));
  }
  if (wanted("blades/serrated_1mm")) {
    const geometry::SerratedBladeParams g{profile, c.serration_pitch, c.serration_depth};
    add("blades/serrated_1mm",
        "serrated blade: triangular teeth " + mm(c.serration_pitch) + " mm pitch, " + mm(c.serration_depth) +
            " mm deep, tips at z = 0 on y = k pitch; " + plate,
        geometry::make_serrated_blade(g));
  }
  const geometry::ScissorParams scissor = scissor_params(c);
  const Eigen::Vector3d pivot = geometry::scissor_pivot(scissor);
  const std::string pair = "bypass pair, " + mm(c.scissor_gap) + " mm gap, open " + degrees(c.scissor_opening_angle) +
                           " deg about the pivot (0, " + mm(pivot.y()) + ", 0) mm, axis x; single bevel, " + plate;
  if (wanted("blades/scissor_lower")) {
    add("blades/scissor_lower", "scissor lower blade (x < 0, edge up, closes about +x): " + pair,
        geometry::make_scissor_blade(scissor, geometry::ScissorSide::kLower));
  }
  if (wanted("blades/scissor_upper")) {
    add("blades/scissor_upper", "scissor upper blade (x > 0, edge down, closes about -x): " + pair,
        geometry::make_scissor_blade(scissor, geometry::ScissorSide::kUpper));
  }
  if (wanted("blades/anvil")) {
    const geometry::BladeAnvilParams g{profile, c.anvil};
    add("blades/anvil",
        "anvil for straight_30deg: block " + mm(c.anvil.length) + " x " + mm(c.anvil.width) + " x " +
            mm(c.anvil.thickness) + " mm, top face at z = " + mm(c.anvil.top_z) + " mm",
        geometry::make_blade_and_anvil(g).anvil);
  }
  return out;
}

std::vector<std::filesystem::path> write_rig_meshes(const std::vector<RigMesh>& meshes,
                                                    const std::filesystem::path& directory, StlFormat format) {
  std::vector<std::filesystem::path> written;
  for (const RigMesh& m : meshes) {
    const std::filesystem::path path = directory / (m.name + ".stl");
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);  // a failure shows when the file is written
    if (format == StlFormat::kAscii) {
      geometry::write_stl_ascii(m.mesh, path, m.name);
    } else {
      geometry::write_stl_binary(m.mesh, path);
    }
    written.push_back(path);
  }
  return written;
}

std::string rig_mesh_command_options(const RigMeshParams& p) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << std::setprecision(12);
  s << "--indenter-radius-mm " << mm(p.indenter_radius) << " --indenter-thickness-mm " << mm(p.indenter_thickness)
    << " --indenter-width-mm " << mm(p.indenter_width) << " --indenter-height-mm " << mm(p.indenter_height)
    << " --indenter-segments " << p.indenter_segments << " --span-mm " << mm(p.span) << " --support-radius-mm "
    << mm(p.support_radius) << " --support-length-mm " << mm(p.support_length) << " --support-segments "
    << p.support_segments << " --blade-width-mm " << mm(p.blade_width) << " --blade-height-mm "
    << mm(p.blade_height) << " --blade-thickness-mm " << mm(p.blade_thickness) << " --wedge-angle-deg "
    << units::degrees(p.wedge_angle) << " --edge-radius-mm " << mm(p.edge_radius)
    << " --edge-segments " << p.edge_segments << " --shear-support-length-mm " << mm(p.shear_support.length)
    << " --shear-support-width-mm " << mm(p.shear_support.width) << " --shear-support-thickness-mm "
    << mm(p.shear_support.thickness) << " --slot-width-mm " << mm(p.shear_support.slot_width);
  return s.str();
}

}  // namespace stalklab::effectors
