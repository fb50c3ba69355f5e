// The calibration's executor (apps/calibrate.h: make_process_executor): every request a `stalklab bend`, `shear` or
// `tensile` process in its own run folder, named by a hash of its arguments, so that a rerun reuses finished runs.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "apps/calibrate.h"
#include "apps/output.h"
#include "apps/process_pool.h"
#include "common/units.h"
#include "lab/bend_test.h"

namespace stalklab::app {
namespace fs = std::filesystem;

namespace {

std::string num(double v) { return format_number(v); }

// Arguments of one protocol run for a request (without --out).
std::vector<std::string> run_args(const lab::RunRequest& q, const dem::StalkSpec& stalk, const RunProtocolSettings& ps) {
  std::vector<std::string> a;
  const bool tensile = q.test == lab::CalibTest::kTensile || q.test == lab::CalibTest::kPoisson;  // one run, two reads
  a.push_back(q.test == lab::CalibTest::kBending ? "bend" : tensile ? "tensile" : "shear");
  a.insert(a.end(), {"--threads", "1", "--diameter-mm", num(stalk.diameter * 1e3)});
  // The tensile test pulls the paper's 20 mm segment (its own default length), not the whole stalk.
  if (!tensile) a.insert(a.end(), {"--length-mm", num(stalk.length * 1e3)});
  a.insert(a.end(), {"--particle-radius-mm", num(stalk.particle_radius * 1e3), "--packing",
                     stalk.packing == dem::Packing::kFcc ? "fcc" : "random", "--seed", std::to_string(q.seed),
                     "--kn", num(q.bond.normal_stiffness), "--kt", num(q.bond.shear_stiffness), "--sigma-max",
                     num(q.bond.tensile_strength), "--tau-max", num(q.bond.shear_strength), "--bond-radius-mm",
                     num(q.bond.radius * 1e3), "--torque-feedback", q.torque_feedback ? "on" : "off"});
  const double speed = q.test == lab::CalibTest::kBending ? ps.probe_speed : tensile ? ps.tensile_speed : ps.blade_speed;
  a.insert(a.end(), {"--speed-mm-per-s", num(speed * 1e3)});
  if (stalk.has_rind_bonds())  // explicit, so that the run's cache key covers them
    a.insert(a.end(), {"--rind-thickness-mm", num(stalk.rind_thickness * 1e3), "--rind-stiffness-factor",
                       num(stalk.rind_stiffness_factor), "--rind-strength-factor", num(stalk.rind_strength_factor)});
  if (stalk.has_axial_bonds())
    a.insert(a.end(), {"--axial-bond-angle-deg", num(units::degrees(stalk.axial_bond_angle)),
                       "--axial-stiffness-factor", num(stalk.axial_normal_stiffness_factor), "--axial-strength-factor",
                       num(stalk.axial_tensile_strength_factor)});
  auto zone_args = [&](const dem::StalkSpec& z) {
    a.insert(a.end(), {"--fine-radius-mm", num(z.fine_radius * 1e3), "--fine-width-mm", num(z.fine_width * 1e3),
                       "--fine-transition-mm", num(z.fine_transition * 1e3),
                       "--fine-centre-mm", num(z.fine_centre < 0.0 ? -1.0 : z.fine_centre * 1e3)});
  };
  if (q.test == lab::CalibTest::kShear && q.fine_radius > 0.0) {  // the zone stage's radius (or the verification's)
    const dem::StalkSpec z = calibration_zone_stalk(stalk, ps, q.fine_radius);
    zone_args(z);
    a.insert(a.end(), {"--fine-mass-scaling", num(z.fine_mass_scaling)});
  } else if (stalk.has_fine_zone() && (!stalk.fine_zone_cutting_only || q.test == lab::CalibTest::kShear)) {
    zone_args(stalk);  // (its mass scaling comes with the stalk file)
  }
  if (stalk.taper != 0.0) a.insert(a.end(), {"--taper", num(stalk.taper)});
  if (stalk.ovality != 0.0) a.insert(a.end(), {"--ovality", num(stalk.ovality)});
  if (stalk.has_strength_scatter())
    a.insert(a.end(), {"--weibull-modulus", num(stalk.strength_weibull_modulus), "--weibull-seed",
                       std::to_string(stalk.strength_weibull_seed)});
  if (!ps.stalk_file.empty()) a.insert(a.end(), {"--stalk", ps.stalk_file});
  return a;
}

}  // namespace

dem::StalkSpec calibration_zone_stalk(const dem::StalkSpec& stalk, const RunProtocolSettings& ps, double radius) {
  dem::StalkSpec z = stalk;
  if (!stalk.has_fine_zone()) {
    z.fine_width = ps.zone_width;
    z.fine_transition = ps.zone_transition;
    z.fine_centre = -1.0;
    z.fine_mass_scaling = ps.zone_mass_scaling;
  }
  z.fine_radius = radius;
  return z;
}

lab::Executor make_process_executor(const fs::path& runs_dir, const dem::StalkSpec& stalk, const RunProtocolSettings& ps,
                                    std::shared_ptr<RunExecutor> engine) {
  RunProtocolSettings half = ps;
  half.probe_speed *= 0.5;
  return [=](const std::vector<lab::RunRequest>& req) {
    std::vector<PoolJob> pj;
    std::vector<const lab::RunRequest*> pq;             // the request of each job
    std::vector<std::size_t> slow_job(req.size(), 0);  // index of a request's half-speed job; 0: none
    auto add = [&](const lab::RunRequest& q, const RunProtocolSettings& settings) {
      pq.push_back(&q);
      pj.emplace_back();
      pj.back().args = run_args(q, stalk, settings);
    };
    for (const lab::RunRequest& q : req) add(q, ps);
    for (std::size_t k = 0; k < req.size() && ps.bending_zero_speed; ++k)
      if (req[k].test == lab::CalibTest::kBending) {
        slow_job[k] = pj.size();
        add(req[k], half);
      }
    for (std::size_t n = 0; n < pj.size(); ++n) {
      const lab::RunRequest& q = *pq[n];
      PoolJob& j = pj[n];
      const std::string key = job_key(j.args);
      j.folder = runs_dir / (j.args[0] + "_s" + std::to_string(q.seed) + "_" + key.substr(0, 12));
      j.args.insert(j.args.begin() + 1, {"--out", j.folder.string()});
      j.done_file = j.folder / "summary.json";
      char label[160];
      std::snprintf(label, sizeof label, "%-5s seed %-4llu kn %.3g kt %.3g R_B %.3g mm sigma %.3g tau %.3g", j.args[0].c_str(),
                    static_cast<unsigned long long>(q.seed), q.bond.normal_stiffness, q.bond.shear_stiffness,
                    q.bond.radius * 1e3, q.bond.tensile_strength, q.bond.shear_strength);
      j.label = label;
      if (q.fine_radius > 0.0 && q.test == lab::CalibTest::kShear) j.label += " zone " + num(q.fine_radius * 1e3) + " mm";
      if (n >= req.size()) j.label += " (half speed)";
    }
    // A run asked for twice in one batch (the tensile run read for E and for nu in the rate check) is one job: two
    // processes must never share a run folder.
    std::vector<PoolJob> unique;
    std::vector<std::size_t> job_of(pj.size());
    std::map<fs::path, std::size_t> by_folder;
    for (std::size_t n = 0; n < pj.size(); ++n) {
      const auto [it, fresh] = by_folder.emplace(pj[n].folder, unique.size());
      if (fresh) unique.push_back(pj[n]);
      job_of[n] = it->second;
    }
    const std::vector<PoolOutcome> ran = engine->run(unique);
    std::vector<PoolOutcome> out;
    for (std::size_t n = 0; n < pj.size(); ++n) out.push_back(ran[job_of[n]]);
    auto read = [&](std::size_t n, lab::RunResponse& r) {  // job n's response
      if (!out[n].ok) {
        r.error = out[n].error;
        return;
      }
      try {
        std::ifstream in(pj[n].done_file);
        r.summary = nlohmann::json::parse(in);
        refuse_invalid_run(r.summary, RunAcceptance{ps.accept_non_quasi_static});
        r.value = r.summary.at(lab::response_key(pq[n]->test)).get<double>();
        r.ok = std::isfinite(r.value);
        if (!r.ok) r.error = "non-finite response in " + pj[n].done_file.string();
      } catch (const std::exception& e) {
        r.error = pj[n].done_file.string() + ": " + e.what();
      }
    };
    std::vector<lab::RunResponse> res(req.size());
    for (std::size_t i = 0; i < req.size(); ++i) {
      lab::RunResponse& r = res[i];
      read(i, r);
      if (!r.ok || slow_job[i] == 0) continue;
      lab::RunResponse slow;
      read(slow_job[i], slow);
      if (!slow.ok) {
        r.ok = false;
        r.error = "half-speed run: " + slow.error;
        continue;
      }
      r.summary["half_speed_sigma_c_Pa"] = slow.value;
      r.summary["half_speed_run"] = pj[slow_job[i]].folder.string();
      r.value = lab::linear_zero_speed_limit(r.value, slow.value);
      r.summary["sigma_c_linear_zero_speed_Pa"] = r.value;
    }
    return res;
  };
}

}  // namespace stalklab::app
