#include "lab/shear_test.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include "common/units.h"

namespace stalklab::lab {
namespace {

std::shared_ptr<const geometry::TriangleBvh> bvh_of(geometry::TriangleMesh mesh) {
  return std::make_shared<const geometry::TriangleBvh>(std::make_shared<const geometry::TriangleMesh>(std::move(mesh)));
}

struct ShearRig {
  int blade = -1, support_a = -1, support_b = -1;  // mesh bodies
  double x_mid = 0.0;
};

// Placed against the particles of `start`, the state the stroke starts from, the blade moving from its time.
// `local`: a stalk whose section varies along x (taper, ovality: dem::StalkSpec::has_shape) rests on the supports
// and meets the blade where they are, so their heights come from the particles under them; a cylinder's lowest
// and highest points are the same anywhere along it, and come from the whole stalk.
ShearRig make_shear_rig(dem::Simulation& sim, const ShearRigSpec& spec, const LoadProfile& profile,
                        const dem::State& start, bool local) {
  const auto& x = start.position;
  const auto& r = sim.model().radius;
  double lo = std::numeric_limits<double>::max(), hi = -lo, bottom = lo, top = -lo;
  for (std::size_t i = 0; i < x.size(); ++i) {
    lo = std::min(lo, x[i].x);
    hi = std::max(hi, x[i].x);
    bottom = std::min(bottom, x[i].z - r[i]);
    top = std::max(top, x[i].z + r[i]);
  }
  ShearRig rig;
  rig.x_mid = 0.5 * (lo + hi);
  if (local) {
    bottom = std::numeric_limits<double>::max();
    top = -bottom;
    const double support_reach = 0.5 * spec.slot + spec.support_length;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double dx = std::abs(x[i].x - rig.x_mid);
      if (dx <= support_reach + r[i]) bottom = std::min(bottom, x[i].z - r[i]);
      if (dx <= 0.5 * spec.blade.thickness + r[i]) top = std::max(top, x[i].z + r[i]);
    }
  }
  // Two support blocks, their top faces at the stalk's lowest point, leaving the slot at mid-length.
  auto block = [&](const char* name, double x0, double x1) {
    dem::MeshBody body;
    body.name = name;
    body.bvh = bvh_of(geometry::make_box({x0, -0.5 * spec.support_width, bottom - spec.support_thickness},
                                         {x1, 0.5 * spec.support_width, bottom}));
    body.material = spec.material;
    return sim.add_mesh_body(body);
  };
  rig.support_a = block("support_a", rig.x_mid - 0.5 * spec.slot - spec.support_length, rig.x_mid - 0.5 * spec.slot);
  rig.support_b = block("support_b", rig.x_mid + 0.5 * spec.slot, rig.x_mid + 0.5 * spec.slot + spec.support_length);
  // The blade's edge (mesh z = 0, centred in x and y) starts at the stalk's highest point.
  dem::MeshBody blade;
  blade.name = "blade";
  blade.bvh = bvh_of(geometry::make_shear_blade(spec.blade));
  blade.material = spec.material;
  blade.motion = descending_motion(geometry::RigidTransform::from_translation({rig.x_mid, 0.0, top}), profile,
                                   start.time);
  blade.max_speed = profile.speed;
  rig.blade = sim.add_mesh_body(blade);
  return rig;
}

}  // namespace

void ShearSpec::validate() const {
  stalk.validate();
  auto bad = [](const char* key, double v, const char* valid) {
    throw std::invalid_argument(std::string("shear.") + key + " = " + std::to_string(v) + " is invalid (valid: " +
                                valid + ")");
  };
  if (!(stroke > 0.0)) bad("stroke", stroke, "> 0 m");
  if (!(blade_speed > 0.0)) bad("blade_speed", blade_speed, "> 0 m/s");
  if (!(local_damping >= 0.0 && local_damping < 1.0)) bad("local_damping", local_damping, "0 <= alpha < 1");
  if (curve_points < 10) bad("curve_points", curve_points, ">= 10");
  if (!(peak_filter_window >= 0.0 && peak_filter_window <= 5e-3))
    bad("peak_filter_window", peak_filter_window, "0 to 5e-3 m of travel");
  if (!(ramp >= 0.0)) bad("ramp", ramp, ">= 0 m");
  if (!(rig.slot > rig.blade.thickness)) bad("slot", rig.slot, "> blade thickness");
  // The blade spans the stalk's width along y: D, or 2 a(x) at the thick end of a shaped stalk.
  const double stalk_width =
      stalk.has_shape() ? 2.0 * std::max(stalk.half_width_y(0.0), stalk.half_width_y(stalk.length)) : stalk.diameter;
  if (!(rig.blade.width > stalk_width)) bad("blade.width", rig.blade.width, "> stalk width along y");
  if (!(rig.support_length > 0.0)) bad("support_length", rig.support_length, "> 0 m");
  if (!(rig.support_thickness > 0.0)) bad("support_thickness", rig.support_thickness, "> 0 m");
}

double crush_zone_width(const std::vector<dem::BreakEvent>& breaks) {
  if (breaks.size() < 2) return 0.0;
  std::vector<double> xs;
  xs.reserve(breaks.size());
  for (const auto& b : breaks) xs.push_back(b.position.x);
  std::sort(xs.begin(), xs.end());
  auto at = [&](double q) {
    const double pos = q * static_cast<double>(xs.size() - 1);
    const auto k = static_cast<std::size_t>(pos);
    const double f = pos - static_cast<double>(k);
    return k + 1 < xs.size() ? xs[k] * (1.0 - f) + xs[k + 1] * f : xs[k];
  };
  return at(0.95) - at(0.05);
}

nlohmann::json ShearSpec::settings_json() const {
  const geometry::ShearBladeParams& b = rig.blade;
  return {{"stalk", stalk_settings_json(stalk)},
          {"rig", {{"blade", {{"width", b.width}, {"height", b.height}, {"thickness", b.thickness},
                              {"wedge_angle", b.wedge_angle}, {"edge_radius", b.edge_radius},
                              {"edge_segments", b.edge_segments}, {"width_segments", b.width_segments}}},
                   {"slot", rig.slot}, {"support_length", rig.support_length}, {"support_width", rig.support_width},
                   {"support_thickness", rig.support_thickness}}},
          {"stroke", stroke},
          {"blade_speed", blade_speed},
          {"local_damping", local_damping},
          {"ramp", ramp},
          {"bond_torque_feedback", bond_torque_feedback},
          {"elastic_contacts", elastic_contacts},
          {"peak_filter_window", peak_filter_window},
          {"raw_peak", raw_peak},
          {"dt", dt},
          {"curve_points", curve_points},
          {"severance", {{"min_piece_fraction", severance.min_piece_fraction}, {"min_gap", severance.min_gap}}},
          {"stop_after_severance", stop_after_severance}};
}

namespace {

constexpr const char* kShearProtocol = "shear";

// The protocol's result so far, for a checkpoint: the curve, the raw peak and the severance found so far.
std::string encode_shear_recorder(const ShearResult& r) {
  dem::ByteWriter w;
  w.value<std::uint64_t>(r.curve.size());
  for (const ShearPoint& p : r.curve) {
    w.value(p.travel);
    w.value(p.force);
    w.value(p.kinetic);
    w.value(p.work);
    w.value<std::int32_t>(p.broken);
    w.value<std::int32_t>(p.pieces);
    w.value(p.force_mean);
  }
  w.value(r.f_max_raw);
  w.value(r.travel_at_f_max_raw);
  write_utilisation(w, r.utilisation_at_f_max);
  w.value<std::uint8_t>(r.severed ? 1 : 0);
  w.value(r.travel_at_severance);
  w.value(r.time_at_severance);
  return w.bytes();
}

void decode_shear_recorder(const std::string& bytes, const std::string& source, ShearResult& r) {
  dem::ByteReader rd(bytes, source + " (shear recorder)");
  const auto n = rd.value<std::uint64_t>("the curve size");
  if (n > rd.remaining()) rd.fail("damaged: a curve of " + std::to_string(n) + " points");
  r.curve.resize(static_cast<std::size_t>(n));
  for (ShearPoint& p : r.curve) {
    p.travel = rd.value<double>("a curve point");
    p.force = rd.value<double>("a curve point");
    p.kinetic = rd.value<double>("a curve point");
    p.work = rd.value<double>("a curve point");
    p.broken = rd.value<std::int32_t>("a curve point");
    p.pieces = rd.value<std::int32_t>("a curve point");
    p.force_mean = rd.value<double>("a curve point");
  }
  r.f_max_raw = rd.value<double>("the raw peak");
  r.travel_at_f_max_raw = rd.value<double>("the raw peak");
  r.utilisation_at_f_max = read_utilisation(rd);
  r.severed = rd.value<std::uint8_t>("the severance") != 0;
  r.travel_at_severance = rd.value<double>("the severance");
  r.time_at_severance = rd.value<double>("the severance");
  if (rd.remaining() != 0) rd.fail("damaged: bytes after the recorder");
}

}  // namespace

ShearResult run_shear(const ShearSpec& spec, const ShearObserver& observer, const RunCheckpoints& checkpoints) {
  spec.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const dem::StalkModel stalk = dem::build_stalk(spec.elastic_contacts ? with_elastic_contacts(spec.stalk) : spec.stalk);
  if (observer.stalk) observer.stalk(stalk);
  dem::SimulationSettings set;
  set.dt = spec.dt;
  set.gravity = {0.0, 0.0, -9.81};
  set.local_damping = spec.local_damping;
  set.bond_torque_feedback = spec.bond_torque_feedback;
  const bool resuming = !checkpoints.resume.empty();
  const std::string source = (checkpoints.resume / kCheckpointFile).string();
  Checkpoint from;
  if (resuming) {
    from = read_checkpoint(checkpoints.resume);
    check_checkpoint_matches(from.record, kShearProtocol, spec.settings_json(), model_fingerprint(*stalk.model), source);
    set.dt = from.record.dt;  // the run's step as it was chosen, not chosen anew
  }
  const dem::State start = dem::State::initial(*stalk.model);  // the stroke's start: the rig is placed against it
  dem::Simulation sim(stalk.model, set, resuming ? std::move(from.state) : dem::State(start));
  ShearRigSpec rig_spec = spec.rig;
  rig_spec.material = stalk.tool_material;
  const LoadProfile profile = spec.profile();
  const ShearRig rig = make_shear_rig(sim, rig_spec, profile, start, spec.stalk.has_shape());
  if (resuming) restore_outputs(sim, from.record, source);
  sim.initialize();

  ShearResult res;
  record_run_start(res, sim, stalk.stats, omp_get_max_threads());
  if (resuming) {
    decode_shear_recorder(from.record.recorder, source, res);
    res.resumed_from_step = from.record.stroke.step;
  }
  const double earlier_wall_s = resuming ? from.record.wall_s : 0.0;  // spent before the checkpoint
  auto wall_s = [&] {
    return earlier_wall_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  StrokeDriver driver;
  driver.force = [&] { return sim.mesh_force(rig.blade).z; };
  driver.work = [&] { return sim.mesh_work(rig.blade); };
  if (spec.stop_after_severance >= 0.0) {
    driver.finished = [&] {
      return res.severed && !res.curve.empty() &&
             res.curve.back().travel >= res.travel_at_severance + spec.stop_after_severance;
    };
  }
  auto sample = [&](const StrokeSample& s) {
    ShearPoint p;
    p.travel = s.travel;
    p.force = s.force;
    p.kinetic = s.kinetic;
    p.work = s.work;
    p.broken = s.broken;
    p.force_mean = s.force_mean;
    const Severance sev = detect_severance(sim, spec.severance);
    p.pieces = sev.pieces;
    if (sev.severed() && !res.severed) {
      res.severed = true;
      res.travel_at_severance = s.travel;
      res.time_at_severance = s.time;
    }
    res.curve.push_back(p);
    if (p.force > res.f_max_raw) {
      res.f_max_raw = p.force;
      res.travel_at_f_max_raw = p.travel;
      res.utilisation_at_f_max = bond_utilisation(sim);
    }
    if (observer.sample) observer.sample(sim, s.travel);
  };
  auto report = [&](double fraction, std::int64_t steps) {
    if (!observer.progress) return;
    res.steps = steps;
    res.broken_bonds = static_cast<int>(sim.breaks().size());
    res.wall_s = wall_s();
    observer.progress(fraction, res);
  };
  StrokeCheckpointing ckpt;
  ckpt.policy = checkpoints.policy;
  ckpt.resume = resuming ? &from.record.stroke : nullptr;
  ckpt.write = [&](const StrokeProgress& at) {
    CheckpointRecord c = capture_outputs(sim);
    c.protocol = kShearProtocol;
    c.settings = spec.settings_json();
    c.model_fingerprint = model_fingerprint(*stalk.model);
    c.stroke = at;
    c.wall_s = wall_s();
    c.recorder = encode_shear_recorder(res);
    write_checkpoint(checkpoints.policy.dir, c, sim.state());
  };
  res.steps = run_stroke(sim, profile, driver, spec.curve_points, sample, report, observer.step, &ckpt);
  res.energy = sim.mesh_work(rig.blade);
  res.travel_end = res.curve.empty() ? 0.0 : res.curve.back().travel;
  res.filtered = filtered_peak_of(res.curve, [](const ShearPoint& p) { return p.travel; }, spec.peak_filter_window);
  res.f_max = spec.raw_peak ? res.f_max_raw : res.filtered.force;
  res.travel_at_f_max = spec.raw_peak ? res.travel_at_f_max_raw : res.filtered.travel;
  record_run_end(res, sim, spec.stroke, res.travel_at_f_max, wall_s(), [](const ShearPoint& p) { return p.travel; });
  res.crush_zone_width = crush_zone_width(res.breaks);
  res.state_hash = sim.state_hash();
  return res;
}

nlohmann::json ShearResult::summary(const ShearSpec& spec) const {
  nlohmann::json j;
  j["test"] = "shear";
  j["status"] = "ok";  // a run that went unstable writes "unstable" and no metric (apps/protocol_output.h)
  j["F_max_N"] = f_max;
  j["F_max_raw_N"] = f_max_raw;
  j["travel_at_F_max_raw_m"] = travel_at_f_max_raw;
  j["F_max_filtered_N"] = filtered.force;
  j["peak"] = spec.raw_peak ? "raw" : "filtered";
  j["peak_filter"] = peak_filter_description(spec.peak_filter_window, spec.stroke, spec.curve_points);
  j["elastic_contacts"] = spec.elastic_contacts;
  j["F_max_paper_N"] = kPaperShearForce;
  j["F_max_relative_error"] = (f_max - kPaperShearForce) / kPaperShearForce;
  j["travel_at_F_max_m"] = travel_at_f_max;
  j["energy_J"] = energy;
  j["severed"] = severed;
  j["travel_at_severance_m"] = severed ? nlohmann::json(travel_at_severance) : nlohmann::json(nullptr);
  j["time_at_severance_s"] = severed ? nlohmann::json(time_at_severance) : nlohmann::json(nullptr);
  j["crush_zone_width_m"] = crush_zone_width;
  j["broken_bonds"] = broken_bonds;
  nlohmann::json modes = nlohmann::json::object();
  for (const char* m : {"tension", "shear", "bending", "torsion"}) modes[m] = 0;
  for (const auto& [mode, n] : broken_by_mode) modes[mode] = n;
  j["broken_bonds_by_mode"] = modes;
  j["bond_utilisation_at_F_max"] = utilisation_at_f_max.to_json();
  add_run_record(j, *this);
  j["blade_speed_m_per_s"] = spec.blade_speed;
  j["density_scale"] = spec.stalk.density_scale;
  j["fine_mass_scaling"] = spec.stalk.fine_mass_scaling;
  j["local_damping"] = spec.local_damping;
  j["bond_torque_feedback"] = spec.bond_torque_feedback;
  j["stroke_m"] = spec.stroke;
  j["travel_end_m"] = travel_end;
  j["state_hash"] = hash_text(state_hash);
  j["resumed_from_step"] = resumed_from_step >= 0 ? nlohmann::json(resumed_from_step) : nlohmann::json();
  j["stop_after_severance_m"] = spec.stop_after_severance >= 0.0 ? nlohmann::json(spec.stop_after_severance)
                                                                  : nlohmann::json(nullptr);
  j["blade"] = {{"width_m", spec.rig.blade.width},
                {"thickness_m", spec.rig.blade.thickness},
                {"wedge_angle_deg", units::degrees(spec.rig.blade.wedge_angle)},
                {"edge_radius_m", spec.rig.blade.edge_radius},
                {"slot_m", spec.rig.slot}};
  j["stalk"] = stalk_json(spec.stalk, stalk);
  j["bond"] = bond_json(spec.stalk.bond);
  return j;
}

}  // namespace stalklab::lab
