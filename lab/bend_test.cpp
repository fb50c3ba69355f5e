#include "lab/bend_test.h"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "dem/constants.h"

namespace stalklab::lab {

double bending_strength(double force, double span, double diameter) {
  return 8.0 * force * span / (dem::kPi * diameter * diameter * diameter);
}

void BendSpec::validate() const {
  stalk.validate();
  auto bad = [](const char* key, double v, const char* valid) {
    throw std::invalid_argument(std::string("bend.") + key + " = " + std::to_string(v) + " is invalid (valid: " + valid + ")");
  };
  if (!(stroke > 0.0)) bad("stroke", stroke, "> 0 m");
  if (!(probe_speed > 0.0)) bad("probe_speed", probe_speed, "> 0 m/s");
  if (!(local_damping >= 0.0 && local_damping < 1.0)) bad("local_damping", local_damping, "0 <= alpha < 1");
  if (curve_points < 10) bad("curve_points", curve_points, ">= 10");
  if (!(peak_filter_window >= 0.0 && peak_filter_window <= 5e-3))
    bad("peak_filter_window", peak_filter_window, "0 to 5e-3 m of travel");
  if (!(ramp >= 0.0)) bad("ramp", ramp, ">= 0 m");
  if (!(rig.span > 0.0 && rig.span < stalk.length)) bad("span", rig.span, "0 < span < stalk length");
  if (stop_after_failure == 0.0 || std::isnan(stop_after_failure))
    bad("stop_after_failure", stop_after_failure, "> 0 m of travel, or < 0 for the whole stroke");
}

nlohmann::json BendSpec::settings_json() const {
  return {{"stalk", stalk_settings_json(stalk)},
          {"rig", {{"span", rig.span}, {"support_radius", rig.support_radius}, {"probe_radius", rig.probe_radius},
                   {"width", rig.width}}},
          {"stroke", stroke},
          {"probe_speed", probe_speed},
          {"local_damping", local_damping},
          {"ramp", ramp},
          {"stop_after_failure", stop_after_failure},
          {"bond_torque_feedback", bond_torque_feedback},
          {"elastic_contacts", elastic_contacts},
          {"peak_filter_window", peak_filter_window},
          {"raw_peak", raw_peak},
          {"geometry", to_string(geometry)},
          {"dt", dt},
          {"curve_points", curve_points}};
}

namespace {

constexpr const char* kBendProtocol = "three_point_bending";

// The protocol's result so far, for a checkpoint: the curve, the raw peak and the failure tracker.
std::string encode_bend_recorder(const BendResult& r, double last_loaded) {
  dem::ByteWriter w;
  w.value<std::uint64_t>(r.curve.size());
  for (const CurvePoint& p : r.curve) {
    w.value(p.deflection);
    w.value(p.force);
    w.value(p.kinetic);
    w.value(p.work);
    w.value<std::int32_t>(p.broken);
    w.value(p.force_mean);
  }
  w.value(r.f_max_raw);
  w.value(r.deflection_at_f_max_raw);
  write_utilisation(w, r.utilisation_at_f_max);
  w.value(last_loaded);
  return w.bytes();
}

void decode_bend_recorder(const std::string& bytes, const std::string& source, BendResult& r, double& last_loaded) {
  dem::ByteReader rd(bytes, source + " (bending recorder)");
  const auto n = rd.value<std::uint64_t>("the curve size");
  if (n > rd.remaining()) rd.fail("damaged: a curve of " + std::to_string(n) + " points");
  r.curve.resize(static_cast<std::size_t>(n));
  for (CurvePoint& p : r.curve) {
    p.deflection = rd.value<double>("a curve point");
    p.force = rd.value<double>("a curve point");
    p.kinetic = rd.value<double>("a curve point");
    p.work = rd.value<double>("a curve point");
    p.broken = rd.value<std::int32_t>("a curve point");
    p.force_mean = rd.value<double>("a curve point");
  }
  r.f_max_raw = rd.value<double>("the raw peak");
  r.deflection_at_f_max_raw = rd.value<double>("the raw peak");
  r.utilisation_at_f_max = read_utilisation(rd);
  last_loaded = rd.value<double>("the failure tracker");
  if (rd.remaining() != 0) rd.fail("damaged: bytes after the recorder");
}

}  // namespace

BendResult run_bend(const BendSpec& spec, const BendProgress& progress, const StepObserver& on_step,
                    const RunCheckpoints& checkpoints, const StalkObserver& on_stalk) {
  spec.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const dem::StalkModel stalk = dem::build_stalk(spec.elastic_contacts ? with_elastic_contacts(spec.stalk) : spec.stalk);
  if (on_stalk) on_stalk(stalk);
  dem::SimulationSettings set;
  set.dt = spec.dt;
  set.gravity = {0.0, 0.0, -9.81};
  set.local_damping = spec.local_damping;
  set.bond_torque_feedback = spec.bond_torque_feedback;
  set.time_step.max_relative_speed = spec.probe_speed;
  const bool resuming = !checkpoints.resume.empty();
  const std::string source = (checkpoints.resume / kCheckpointFile).string();
  Checkpoint from;
  if (resuming) {
    from = read_checkpoint(checkpoints.resume);
    check_checkpoint_matches(from.record, kBendProtocol, spec.settings_json(), model_fingerprint(*stalk.model), source);
    set.dt = from.record.dt;  // the run's step as it was chosen, not chosen anew
  }
  const dem::State start = dem::State::initial(*stalk.model);  // the stroke's start: the rig is placed against it
  dem::Simulation sim(stalk.model, set, resuming ? std::move(from.state) : dem::State(start));
  ThreePointRigSpec rig = spec.rig;
  rig.material = stalk.tool_material;
  const LoadProfile profile = spec.profile();
  const ThreePointRig r = make_three_point_rig(sim, rig, profile, spec.geometry, start);
  if (resuming) restore_outputs(sim, from.record, source);
  sim.initialize();

  BendResult res;
  record_run_start(res, sim, stalk.stats, omp_get_max_threads());
  double last_loaded = 0.0;  // probe travel of the latest sample at or above half the peak force [m]
  if (resuming) {
    decode_bend_recorder(from.record.recorder, source, res, last_loaded);
    res.resumed_from_step = from.record.stroke.step;
  }
  const double earlier_wall_s = resuming ? from.record.wall_s : 0.0;  // spent before the checkpoint
  auto wall_s = [&] {
    return earlier_wall_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  StrokeDriver driver = r.driver;
  if (spec.stop_after_failure > 0.0) {
    driver.finished = [&] {  // asked only before the stroke's last step
      res.stopped_at_failure =
          !sim.breaks().empty() && res.curve.back().deflection - last_loaded >= spec.stop_after_failure;
      return res.stopped_at_failure;
    };
  }
  auto sample = [&](const StrokeSample& s) {
    CurvePoint p;
    p.deflection = s.travel;
    p.force = s.force;
    p.kinetic = s.kinetic;
    p.work = s.work;
    p.broken = s.broken;
    p.force_mean = s.force_mean;
    res.curve.push_back(p);
    if (p.force > res.f_max_raw) {
      res.f_max_raw = p.force;
      res.deflection_at_f_max_raw = p.deflection;
      res.utilisation_at_f_max = bond_utilisation(sim);
    }
    if (p.force >= 0.5 * res.f_max_raw) last_loaded = p.deflection;
  };
  auto report = [&](double fraction, std::int64_t steps) {
    if (!progress) return;
    res.steps = steps;
    res.broken_bonds = static_cast<int>(sim.breaks().size());
    res.wall_s = wall_s();
    progress(fraction, res);
  };
  StrokeCheckpointing ckpt;
  ckpt.policy = checkpoints.policy;
  ckpt.resume = resuming ? &from.record.stroke : nullptr;
  ckpt.write = [&](const StrokeProgress& at) {
    CheckpointRecord c = capture_outputs(sim);
    c.protocol = kBendProtocol;
    c.settings = spec.settings_json();
    c.model_fingerprint = model_fingerprint(*stalk.model);
    c.stroke = at;
    c.wall_s = wall_s();
    c.recorder = encode_bend_recorder(res, last_loaded);
    write_checkpoint(checkpoints.policy.dir, c, sim.state());
  };
  const std::int64_t total = run_stroke(sim, profile, driver, spec.curve_points, sample, report, on_step, &ckpt);
  res.steps = total;
  res.travel_end = res.curve.empty() ? 0.0 : res.curve.back().deflection;
  res.filtered =
      filtered_peak_of(res.curve, [](const CurvePoint& p) { return p.deflection; }, spec.peak_filter_window);
  res.f_max = spec.raw_peak ? res.f_max_raw : res.filtered.force;
  res.deflection_at_f_max = spec.raw_peak ? res.deflection_at_f_max_raw : res.filtered.travel;
  res.sigma_c = bending_strength(res.f_max, spec.rig.span, spec.stalk.diameter);
  record_run_end(res, sim, spec.stroke, res.deflection_at_f_max, wall_s(),
                 [](const CurvePoint& p) { return p.deflection; });
  res.state_hash = sim.state_hash();
  return res;
}

nlohmann::json BendResult::summary(const BendSpec& spec) const {
  nlohmann::json j;
  j["test"] = "three_point_bending";
  j["status"] = "ok";  // a run that went unstable writes "unstable" and no metric (apps/protocol_output.h)
  j["F_max_N"] = f_max;
  j["deflection_at_F_max_m"] = deflection_at_f_max;
  j["sigma_c_Pa"] = sigma_c;
  j["sigma_c_paper_Pa"] = kPaperBendingStrength;
  j["sigma_c_relative_error"] = (sigma_c - kPaperBendingStrength) / kPaperBendingStrength;
  j["F_max_raw_N"] = f_max_raw;
  j["deflection_at_F_max_raw_m"] = deflection_at_f_max_raw;
  j["sigma_c_raw_Pa"] = bending_strength(f_max_raw, spec.rig.span, spec.stalk.diameter);
  j["F_max_filtered_N"] = filtered.force;
  j["sigma_c_filtered_Pa"] = bending_strength(filtered.force, spec.rig.span, spec.stalk.diameter);
  j["peak"] = spec.raw_peak ? "raw" : "filtered";
  j["peak_filter"] = peak_filter_description(spec.peak_filter_window, spec.stroke, spec.curve_points);
  j["elastic_contacts"] = spec.elastic_contacts;
  j["broken_bonds"] = broken_bonds;
  j["broken_bonds_by_mode"] = broken_by_mode;
  j["bond_utilisation_at_F_max"] = utilisation_at_f_max.to_json();
  add_run_record(j, *this);
  j["probe_speed_m_per_s"] = spec.probe_speed;
  j["density_scale"] = spec.stalk.density_scale;
  j["fine_mass_scaling"] = spec.stalk.fine_mass_scaling;
  j["local_damping"] = spec.local_damping;
  j["bond_torque_feedback"] = spec.bond_torque_feedback;
  j["rig_geometry"] = to_string(spec.geometry);
  j["span_m"] = spec.rig.span;
  j["stroke_m"] = spec.stroke;
  j["stop_after_failure_m"] = spec.stop_after_failure > 0.0 ? nlohmann::json(spec.stop_after_failure) : nlohmann::json();
  j["stopped_at_failure"] = stopped_at_failure;
  j["travel_end_m"] = travel_end;
  j["state_hash"] = hash_text(state_hash);
  j["resumed_from_step"] = resumed_from_step >= 0 ? nlohmann::json(resumed_from_step) : nlohmann::json();
  j["stalk"] = stalk_json(spec.stalk, stalk);
  j["bond"] = bond_json(spec.stalk.bond);
  return j;
}

}  // namespace stalklab::lab
