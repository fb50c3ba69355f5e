// The engine runs of the gap diagnosis: the virtual bench test of one sample, cached on disk so that an
// interrupted diagnosis or blind test resumes from the runs that finished, and run several at a time (one thread
// each: many small runs use two cores better than one run on two).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "dem/stalk_builder.h"
#include "gap/dataset.h"
#include "lab/bend_test.h"
#include "lab/shear_test.h"

namespace stalklab::gap {

// The virtual tests: the lab protocols (lab/bend_test.h, lab/shear_test.h) with their stalk taken from each
// request. Their loading speed is the protocol's quasi-static one, never the bench's (a bench speed enters only
// through an effect, gap/effects.h "rate").
struct SimProtocol {
  lab::BendSpec bend;
  lab::ShearSpec shear;
  // A small, fast specimen for the blind test and the suite: r 0.5 mm random packing, R_B 0.9 r, 26 mm long,
  // 20 mm span, probe 0.1 m/s (4 s a run on one core of the machines here).
  static SimProtocol coarse_preview();
  std::string describe() const;
};

struct SimRequest {
  TestKind test = TestKind::kBend;
  dem::StalkSpec stalk;              // the whole stalk, effects applied
  double span = 0.0;                 // [m] bending span (0: the protocol's)
  std::string label;                 // for progress lines
  std::string key(const SimProtocol& p) const;  // hash of everything that decides the run
};

struct SimResult {
  bool ok = false;
  std::string status;                // "ok" | the instability or error message
  Curve curve;                       // force_interval_mean against travel
  double f_max = 0.0;                // [N] the protocol's filtered peak
  double wall_s = 0.0;
  double particle_steps = 0.0;
  bool cached = false;
};

class SimRunner {
 public:
  // cache_dir empty: no cache. jobs: runs at a time (0: the number of cores).
  SimRunner(SimProtocol protocol, std::filesystem::path cache_dir, int jobs = 0);
  using Progress = std::function<void(int done, int total, int cached, const SimResult& last, const SimRequest& req)>;
  std::vector<SimResult> run(const std::vector<SimRequest>& requests, const Progress& progress = {});
  const SimProtocol& protocol() const { return protocol_; }
  int runs() const { return runs_; }            // engine runs so far (not cached)
  int cache_hits() const { return hits_; }
  double engine_wall_s() const { return wall_; }
  double particle_steps() const { return particle_steps_; }

 private:
  SimResult run_one(const SimRequest& r) const;
  SimProtocol protocol_;
  std::filesystem::path cache_;
  int jobs_ = 1;
  int runs_ = 0, hits_ = 0;
  double wall_ = 0.0, particle_steps_ = 0.0;
};

}  // namespace stalklab::gap
