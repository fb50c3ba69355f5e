#include "gap/simulator.h"

#include <omp.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "dem/health.h"
#include "lab/stalk_params.h"

namespace stalklab::gap {
namespace fs = std::filesystem;
namespace {

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

nlohmann::json to_json(const SimResult& r) {
  nlohmann::json j;
  j["ok"] = r.ok;
  j["status"] = r.status;
  j["f_max_N"] = r.f_max;
  j["wall_s"] = r.wall_s;
  j["particle_steps"] = r.particle_steps;
  j["displacement_m"] = r.curve.displacement;
  j["force_N"] = r.curve.force;
  return j;
}

SimResult from_json(const nlohmann::json& j) {
  SimResult r;
  r.ok = j.at("ok").get<bool>();
  r.status = j.at("status").get<std::string>();
  r.f_max = j.at("f_max_N").get<double>();
  r.wall_s = j.at("wall_s").get<double>();
  r.particle_steps = j.at("particle_steps").get<double>();
  r.curve.displacement = j.at("displacement_m").get<std::vector<double>>();
  r.curve.force = j.at("force_N").get<std::vector<double>>();
  r.curve.format = "simulated";
  r.cached = true;
  return r;
}

}  // namespace

SimProtocol SimProtocol::coarse_preview() {
  SimProtocol p;
  dem::StalkSpec s = lab::default_stalk();
  s.particle_radius = 0.35e-3;
  s.packing = dem::Packing::kRandomDense;
  s.bond.radius = 0.9 * s.particle_radius;
  s.bond.radius_scale = 0.0;
  s.length = 20e-3;
  p.bend.stalk = s;
  p.bend.rig.span = 15e-3;
  p.bend.probe_speed = 0.1;
  p.bend.stroke = 3e-3;
  p.shear.stalk = s;
  return p;
}

std::string SimProtocol::describe() const {
  std::ostringstream os;
  os << "bending: span " << bend.rig.span * 1e3 << " mm, probe " << bend.probe_speed << " m/s, stroke "
     << bend.stroke * 1e3 << " mm, damping " << bend.local_damping << ", particle radius "
     << bend.stalk.particle_radius * 1e3 << " mm (" << dem::to_string(bend.stalk.packing) << "), length "
     << bend.stalk.length * 1e3 << " mm; shear: blade " << shear.blade_speed << " m/s, particle radius "
     << shear.stalk.particle_radius * 1e3 << " mm";
  if (shear.stalk.has_fine_zone()) os << ", fine zone " << shear.stalk.fine_radius * 1e3 << " mm";
  return os.str();
}

std::string SimRequest::key(const SimProtocol& p) const {
  std::ostringstream os;
  os.precision(17);
  lab::StalkParameters sp;
  sp.spec = stalk;
  os << to_string(test) << '\n' << lab::to_stalk_toml(sp, "") << '\n';
  if (test == TestKind::kBend) {
    const lab::BendSpec& b = p.bend;
    os << (span > 0.0 ? span : b.rig.span) << ' ' << b.rig.support_radius << ' ' << b.rig.probe_radius << ' '
       << b.stroke << ' ' << b.probe_speed << ' ' << b.local_damping << ' ' << b.ramp << ' ' << b.stop_after_failure
       << ' ' << b.peak_filter_window << ' ' << b.curve_points << ' ' << static_cast<int>(b.geometry) << ' ' << b.dt
       << ' ' << stalk.density_scale << ' ' << stalk.seed;
  } else {
    const lab::ShearSpec& s = p.shear;
    os << s.stroke << ' ' << s.blade_speed << ' ' << s.local_damping << ' ' << s.ramp << ' ' << s.curve_points << ' '
       << s.rig.blade.thickness << ' ' << s.rig.blade.wedge_angle << ' ' << s.rig.blade.edge_radius << ' '
       << s.rig.slot << ' ' << s.stop_after_severance << ' ' << s.dt << ' ' << s.peak_filter_window;
  }
  return hex(fnv1a(os.str()));
}

SimRunner::SimRunner(SimProtocol protocol, fs::path cache_dir, int jobs)
    : protocol_(std::move(protocol)), cache_(std::move(cache_dir)) {
  jobs_ = jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!cache_.empty()) fs::create_directories(cache_);
}

SimResult SimRunner::run_one(const SimRequest& req) const {
  SimResult out;
  try {
    if (req.test == TestKind::kBend) {
      lab::BendSpec b = protocol_.bend;
      b.stalk = req.stalk;
      if (req.span > 0.0) b.rig.span = req.span;
      const lab::BendResult r = lab::run_bend(b);
      for (const auto& p : r.curve) out.curve.displacement.push_back(p.deflection), out.curve.force.push_back(p.force_mean);
      out.f_max = r.f_max;
      out.wall_s = r.wall_s;
      out.particle_steps = static_cast<double>(r.particles) * static_cast<double>(r.steps);
    } else {
      lab::ShearSpec s = protocol_.shear;
      s.stalk = req.stalk;
      const lab::ShearResult r = lab::run_shear(s);
      for (const auto& p : r.curve) out.curve.displacement.push_back(p.travel), out.curve.force.push_back(p.force_mean);
      out.f_max = r.f_max;
      out.wall_s = r.wall_s;
      out.particle_steps = static_cast<double>(r.particles) * static_cast<double>(r.steps);
    }
    out.ok = true;
    out.status = "ok";
  } catch (const dem::InstabilityError& e) {
    out.status = std::string("unstable: ") + e.what();
  } catch (const std::exception& e) {
    out.status = std::string("failed: ") + e.what();
  }
  out.curve.format = "simulated";
  out.curve.source = req.label;
  return out;
}

std::vector<SimResult> SimRunner::run(const std::vector<SimRequest>& requests, const Progress& progress) {
  const int n = static_cast<int>(requests.size());
  std::vector<SimResult> results(n);
  std::vector<std::string> keys(n);
  std::vector<int> todo;
  int cached = 0;
  for (int i = 0; i < n; ++i) {
    keys[i] = requests[i].key(protocol_);
    const fs::path f = cache_.empty() ? fs::path() : cache_ / (keys[i] + ".json");
    if (!cache_.empty() && fs::exists(f)) {
      try {
        std::ifstream is(f);
        results[i] = from_json(nlohmann::json::parse(is));
        ++cached;
        continue;
      } catch (const std::exception&) {
        // A torn or foreign file: run again and overwrite it.
      }
    }
    todo.push_back(i);
  }
  hits_ += cached;
  std::mutex mu;
  std::atomic<int> next{0};
  int done = cached;
  const auto worker = [&] {
    const int saved_threads = omp_get_max_threads();
    omp_set_num_threads(1);
    for (int t; (t = next++) < static_cast<int>(todo.size());) {
      const int i = todo[t];
      SimResult r = run_one(requests[i]);
      if (!cache_.empty()) files::write_file_atomic(cache_ / (keys[i] + ".json"), to_json(r).dump());
      std::lock_guard<std::mutex> lock(mu);
      ++runs_;
      wall_ += r.wall_s;
      particle_steps_ += r.particle_steps;
      results[i] = std::move(r);
      ++done;
      if (progress) progress(done, n, cached, results[i], requests[i]);
    }
    omp_set_num_threads(saved_threads);
  };
  const int threads = std::min<int>(jobs_, static_cast<int>(todo.size()));
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(worker);
  if (threads > 0) worker();
  for (auto& t : pool) t.join();
  return results;
}

}  // namespace stalklab::gap
