#include "lab/checkpoint.h"

#include <cinttypes>
#include <cstdio>
#include <sstream>

#include "common/atomic_file.h"
#include "common/fnv.h"

namespace stalklab::lab {
namespace {

void write_break(dem::ByteWriter& w, const dem::BreakEvent& b) {
  w.value(b.time);
  w.value<std::int32_t>(b.bond);
  w.value<std::int32_t>(b.i);
  w.value<std::int32_t>(b.j);
  w.value(b.position);
  w.value<std::int32_t>(static_cast<std::int32_t>(b.mode));
  w.value(b.sigma);
  w.value(b.tau);
}

dem::BreakEvent read_break(dem::ByteReader& r) {
  dem::BreakEvent b;
  b.time = r.value<double>("a break's time");
  b.bond = r.value<std::int32_t>("a break's bond");
  b.i = r.value<std::int32_t>("a break's particle i");
  b.j = r.value<std::int32_t>("a break's particle j");
  b.position = r.value<dem::Vec3>("a break's position");
  b.mode = static_cast<dem::BreakMode>(r.value<std::int32_t>("a break's mode"));
  b.sigma = r.value<double>("a break's sigma");
  b.tau = r.value<double>("a break's tau");
  return b;
}

nlohmann::json bond_params_json(const dem::BondParams& b) {
  nlohmann::json j = {{"normal_stiffness", b.normal_stiffness}, {"shear_stiffness", b.shear_stiffness},
                      {"tensile_strength", b.tensile_strength}, {"shear_strength", b.shear_strength},
                      {"radius", b.radius}, {"radius_scale", b.radius_scale},
                      {"contact_radius_scale", b.contact_radius_scale},
                      {"shear_criterion", static_cast<int>(b.shear_criterion)}};
  // The EDEM-compatibility options only where set, so that the checkpoints of runs without them keep their settings.
  if (b.normal_criterion != dem::NormalCriterion::kSigned) j["normal_criterion"] = static_cast<int>(b.normal_criterion);
  if (b.separation_loss_scale != 0.0) j["separation_loss_scale"] = b.separation_loss_scale;
  return j;
}

// "stalk/bond/radius" -> "stalk.bond.radius"
std::string dotted(const std::string& pointer) {
  std::string s = pointer.size() > 1 && pointer[0] == '/' ? pointer.substr(1) : pointer;
  for (char& c : s)
    if (c == '/') c = '.';
  return s;
}

}  // namespace

nlohmann::json material_json(const dem::Material& m) {
  return {{"name", m.name}, {"density", m.density}, {"youngs_modulus", m.youngs_modulus},
          {"poisson_ratio", m.poisson_ratio}};
}

nlohmann::json interaction_json(const dem::InteractionProperties& p) {
  return {{"restitution", p.restitution}, {"static_friction", p.static_friction},
          {"rolling_friction", p.rolling_friction}, {"rolling_model", static_cast<int>(p.rolling_model)}};
}

std::string hash_text(std::uint64_t h) {
  char b[24];
  std::snprintf(b, sizeof b, "%016" PRIx64, h);
  return b;
}

nlohmann::json stalk_settings_json(const dem::StalkSpec& s) {
  nlohmann::json extra = nlohmann::json::array();
  for (const auto& t : s.extra_tools)
    extra.push_back({{"material", material_json(t.material)}, {"stalk_contact", interaction_json(t.stalk_contact)}});
  return {{"diameter", s.diameter},
          {"length", s.length},
          {"particle_radius", s.particle_radius},
          {"packing", dem::to_string(s.packing)},
          {"seed", s.seed},
          {"radius_spread", s.radius_spread},
          {"solid_fraction", s.solid_fraction},
          {"contact_radius_scale", s.contact_radius_scale},
          {"rind_thickness", s.rind_thickness},
          {"rind_stiffness_factor", s.rind_stiffness_factor},
          {"rind_strength_factor", s.rind_strength_factor},
          {"axial_bond_angle", s.axial_bond_angle},
          {"axial_normal_stiffness_factor", s.axial_normal_stiffness_factor},
          {"axial_tensile_strength_factor", s.axial_tensile_strength_factor},
          {"fine_radius", s.fine_radius},
          {"fine_width", s.fine_width},
          {"fine_transition", s.fine_transition},
          {"fine_centre", s.fine_centre},
          {"fine_mass_scaling", s.fine_mass_scaling},
          {"strength_weibull_modulus", s.strength_weibull_modulus},
          {"strength_weibull_seed", s.strength_weibull_seed},
          {"taper", s.taper},
          {"ovality", s.ovality},
          {"density_scale", s.density_scale},
          {"material", material_json(s.material)},
          {"self", interaction_json(s.self)},
          {"bond", bond_params_json(s.bond)},
          {"tool", material_json(s.tool)},
          {"stalk_tool", interaction_json(s.stalk_tool)},
          {"extra_tools", extra}};
}

std::uint64_t model_fingerprint(const dem::Model& m) {
  Fnv1a f;
  f.add_all(m.radius);
  f.add_all(m.mass);
  f.add_all(m.inertia);
  f.add_all(m.material);
  f.add_all(m.group);
  f.add_all(m.initial_position);
  f.add<std::uint64_t>(m.materials.size());
  for (const dem::Material& mat : m.materials) {
    f.add(mat.density);
    f.add(mat.youngs_modulus);
    f.add(mat.poisson_ratio);
  }
  f.add<std::uint64_t>(m.pair.size());
  for (const dem::ContactCoefficients& c : m.pair) {
    f.add(c.e_star);
    f.add(c.g_star);
    f.add(c.damping);
    f.add(c.shear_to_normal);
    f.add(c.static_friction);
    f.add(c.rolling_friction);
    f.add(static_cast<int>(c.rolling_model));
  }
  f.add_all(m.bond_i);
  f.add_all(m.bond_j);
  f.add_all(m.bond_type);
  f.add_all(m.bond_rest_length);
  f.add_all(m.bond_initial_normal);
  f.add_all(m.bond_strength_factor);
  f.add<std::uint64_t>(m.bond_types.size());
  for (const dem::BondConstants& c : m.bond_types) {
    for (const double v : {c.radius, c.area, c.polar, c.kn_area, c.kt_area, c.kn_inertia, c.kt_polar, c.sigma_max,
                           c.tau_max, c.shear_moment_factor})
      f.add(v);
    if (c.axial_magnitude != 0.0 || c.separation_scale != 0.0) {  // (absent from models without them)
      f.add(c.axial_magnitude);
      f.add(c.separation_scale);
    }
  }
  return f.h;
}

void write_utilisation(dem::ByteWriter& w, const BondUtilisation& u) {
  w.value(u.sigma_ratio);
  w.value(u.tau_ratio);
  w.value<std::int32_t>(u.sigma_bond);
  w.value<std::int32_t>(u.tau_bond);
  w.string(u.sigma_mode);
  w.string(u.tau_mode);
}

BondUtilisation read_utilisation(dem::ByteReader& r) {
  BondUtilisation u;
  u.sigma_ratio = r.value<double>("the bond utilisation");
  u.tau_ratio = r.value<double>("the bond utilisation");
  u.sigma_bond = r.value<std::int32_t>("the bond utilisation");
  u.tau_bond = r.value<std::int32_t>("the bond utilisation");
  u.sigma_mode = r.string("the bond utilisation");
  u.tau_mode = r.string("the bond utilisation");
  return u;
}

CheckpointRecord capture_outputs(const dem::Simulation& sim) {
  CheckpointRecord c;
  c.dt = sim.dt();
  for (int w = 0; w < sim.n_walls(); ++w) {
    c.wall_point.push_back(sim.wall(w).point);
    c.wall_velocity.push_back(sim.wall(w).velocity);
    c.wall_work.push_back(sim.wall_work(w));
  }
  for (int k = 0; k < sim.n_mesh_bodies(); ++k) c.mesh_work.push_back(sim.mesh_work(k));
  c.breaks = sim.breaks();
  return c;
}

void restore_outputs(dem::Simulation& sim, const CheckpointRecord& c, const std::string& source) {
  if (c.wall_point.size() != static_cast<std::size_t>(sim.n_walls()) ||
      c.mesh_work.size() != static_cast<std::size_t>(sim.n_mesh_bodies()))
    throw CheckpointError(source + ": the checkpoint holds " + std::to_string(c.wall_point.size()) + " walls and " +
                          std::to_string(c.mesh_work.size()) + " mesh bodies, the rig has " +
                          std::to_string(sim.n_walls()) + " and " + std::to_string(sim.n_mesh_bodies()));
  for (int w = 0; w < sim.n_walls(); ++w) {
    sim.wall(w).point = c.wall_point[w];
    sim.wall(w).velocity = c.wall_velocity[w];
  }
  sim.restore_outputs(c.breaks, c.wall_work, c.mesh_work);
}

std::string encode_checkpoint(const CheckpointRecord& c, const dem::State& state) {
  dem::ByteWriter w;
  w.string(c.protocol);
  w.string(c.settings.dump());
  w.value(c.model_fingerprint);
  w.value(c.dt);
  w.value(c.stroke.step);
  w.value(c.stroke.t_start);
  w.value(c.stroke.force_sum);
  w.value(c.stroke.force_steps);
  w.value(c.stroke.energy_start.kinetic);
  w.value(c.stroke.energy_start.stored);
  w.value(c.stroke.energy_start.potential);
  w.vector(c.wall_point);
  w.vector(c.wall_velocity);
  w.vector(c.wall_work);
  w.vector(c.mesh_work);
  w.value<std::uint64_t>(c.breaks.size());
  for (const dem::BreakEvent& b : c.breaks) write_break(w, b);
  w.value(c.wall_s);
  w.string(c.recorder);
  dem::write_state(w, state);
  return dem::frame_record("STLKCKPT", kCheckpointFormatVersion, w.bytes());
}

Checkpoint decode_checkpoint(std::string_view bytes, const std::string& source) {
  dem::ByteReader r(dem::unframe_record(bytes, "STLKCKPT", kCheckpointFormatVersion, source, "StalkLab checkpoint"),
                    source);
  Checkpoint out;
  CheckpointRecord& c = out.record;
  c.protocol = r.string("the protocol");
  const std::string settings = r.string("the settings");
  try {
    c.settings = nlohmann::json::parse(settings);
  } catch (const nlohmann::json::exception& e) {
    r.fail(std::string("damaged: its settings do not parse: ") + e.what());
  }
  c.model_fingerprint = r.value<std::uint64_t>("the model fingerprint");
  c.dt = r.value<double>("the time step");
  c.stroke.step = r.value<std::int64_t>("the stroke step");
  c.stroke.t_start = r.value<double>("the stroke start");
  c.stroke.force_sum = r.value<double>("the force sum");
  c.stroke.force_steps = r.value<std::int64_t>("the force steps");
  c.stroke.energy_start.kinetic = r.value<double>("the stroke's starting energy");
  c.stroke.energy_start.stored = r.value<double>("the stroke's starting energy");
  c.stroke.energy_start.potential = r.value<double>("the stroke's starting energy");
  c.wall_point = r.vector<dem::Vec3>("the wall points");
  c.wall_velocity = r.vector<dem::Vec3>("the wall velocities");
  c.wall_work = r.vector<double>("the wall work");
  c.mesh_work = r.vector<double>("the mesh work");
  const auto n_breaks = r.value<std::uint64_t>("the break count");
  if (n_breaks > r.remaining()) r.fail("damaged: " + std::to_string(n_breaks) + " breaks");
  for (std::uint64_t b = 0; b < n_breaks; ++b) c.breaks.push_back(read_break(r));
  c.wall_s = r.value<double>("the wall time");
  c.recorder = r.string("the protocol's recorder");
  out.state = dem::read_state(r);
  if (r.remaining() != 0) r.fail("damaged: " + std::to_string(r.remaining()) + " bytes after the state");
  if (c.wall_velocity.size() != c.wall_point.size() || c.wall_work.size() != c.wall_point.size() ||
      c.wall_point.size() != out.state.wall_history.size() || c.mesh_work.size() != out.state.mesh_history.size())
    r.fail("damaged: the wall and mesh-body counts disagree");
  return out;
}

void write_checkpoint(const std::filesystem::path& dir, const CheckpointRecord& record, const dem::State& state) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir))
    throw std::runtime_error("cannot create the checkpoint folder '" + dir.string() + "': " + ec.message());
  files::write_file_atomic(dir / kCheckpointFile, encode_checkpoint(record, state));
}

Checkpoint read_checkpoint(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / kCheckpointFile;
  if (!std::filesystem::exists(file))
    throw CheckpointError("no checkpoint to resume from: " + file.string() + " does not exist");
  try {
    return decode_checkpoint(files::read_file_bytes(file), file.string());
  } catch (const dem::StateFormatError& e) {
    throw CheckpointError(e.what());
  } catch (const std::runtime_error& e) {
    throw CheckpointError(e.what());
  }
}

void check_checkpoint_matches(const CheckpointRecord& c, const std::string& protocol, const nlohmann::json& settings,
                              std::uint64_t fingerprint, const std::string& source) {
  if (c.protocol != protocol)
    throw CheckpointError(source + ": a checkpoint of a " + c.protocol + " run, not of a " + protocol + " run");
  const nlohmann::json then = c.settings.flatten(), now = settings.flatten();
  std::vector<std::string> differ;
  for (const auto& [key, value] : now.items()) {
    if (!then.contains(key)) differ.push_back(dotted(key) + " (new in this build: " + value.dump() + ")");
    else if (then.at(key) != value)
      differ.push_back(dotted(key) + " (" + then.at(key).dump() + " in the checkpoint, " + value.dump() + " now)");
  }
  for (const auto& [key, value] : then.items())
    if (!now.contains(key)) differ.push_back(dotted(key) + " (" + value.dump() + " in the checkpoint, unknown now)");
  if (!differ.empty()) {
    std::string msg = source + ": the checkpoint was written by a run with other settings; resume only the run that "
                               "wrote it. Differing: ";
    for (std::size_t k = 0; k < differ.size(); ++k) msg += (k ? "; " : "") + differ[k];
    throw CheckpointError(msg);
  }
  if (c.model_fingerprint != fingerprint)
    throw CheckpointError(source + ": the stalk model built from these settings differs from the checkpoint's "
                          "(model fingerprint " + hash_text(fingerprint) + ", the checkpoint's " +
                          hash_text(c.model_fingerprint) + "): the stalk builder has changed since the run started");
}

}  // namespace stalklab::lab
