// The calibration's executor (apps/calibrate.h: make_process_executor) with a stand-in engine that records the jobs
// it is given and writes each one's summary.json: what a request's run arguments hold (the zone stage's fine radius
// for shear runs only; bending runs of a cutting-zone stalk on the coarse body), and that a run asked for twice in
// one batch is one job.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/calibrate.h"
#include "tests/apps/test_files.h"

namespace stalklab::app {
namespace {
namespace fs = std::filesystem;

// Runs nothing: every job "finishes" with a summary holding each protocol's response (its seed argument's value).
class RecordingEngine final : public RunExecutor {
 public:
  RecordingEngine() : RunExecutor(EngineOptions{}) {}
  std::string describe() const override { return "recording"; }
  std::vector<std::vector<std::string>> jobs;  // the arguments of every job executed

 protected:
  std::vector<PoolOutcome> execute(const std::vector<PoolJob>& js, const PoolOptions&) override {
    std::vector<PoolOutcome> out;
    for (const PoolJob& j : js) {
      jobs.push_back(j.args);
      const auto seed = std::find(j.args.begin(), j.args.end(), "--seed");
      const double v = seed == j.args.end() ? 0.0 : std::stod(*(seed + 1));
      fs::create_directories(j.folder);
      std::ofstream(j.done_file) << nlohmann::json{{"status", "ok"}, {"sigma_c_Pa", v}, {"F_max_N", v},
                                                   {"E_Pa", v}, {"nu", 0.25}}.dump();
      PoolOutcome o;
      o.ok = true;
      out.push_back(o);
    }
    return out;
  }
  std::string dry(const std::vector<PoolJob>&, const PoolOptions&) override { return ""; }
};

bool has(const std::vector<std::string>& args, const std::string& a) {
  return std::find(args.begin(), args.end(), a) != args.end();
}
std::string after(const std::vector<std::string>& args, const std::string& a) {
  const auto it = std::find(args.begin(), args.end(), a);
  return it == args.end() || it + 1 == args.end() ? "" : *(it + 1);
}

TEST(CalibrateExecutor, AShearRequestCarriesItsZoneAndBendingRunsStayCoarse) {
  const fs::path dir = test::fresh_dir("calibrate_executor_zone");
  auto engine = std::make_shared<RecordingEngine>();
  dem::StalkSpec stalk;
  stalk.packing = dem::Packing::kRandomDense;
  const lab::Executor run = make_process_executor(dir / "runs", stalk, RunProtocolSettings{}, engine);
  lab::RunRequest shear{lab::CalibTest::kShear, stalk.bond, 3, true, 0.055e-3};
  lab::RunRequest bend{lab::CalibTest::kBending, stalk.bond, 4, true, 0.055e-3};  // a radius a bending run ignores
  const std::vector<lab::RunResponse> res = run({shear, bend});
  ASSERT_EQ(res.size(), 2u);
  EXPECT_TRUE(res[0].ok && res[1].ok) << res[0].error << res[1].error;
  EXPECT_EQ(res[0].value, 3.0);
  ASSERT_EQ(engine->jobs.size(), 2u);
  const std::vector<std::string>& s = engine->jobs[0];
  EXPECT_EQ(s[0], "shear");
  EXPECT_EQ(after(s, "--fine-radius-mm"), "0.055");
  EXPECT_EQ(after(s, "--fine-width-mm"), "1");          // RunProtocolSettings' zone
  EXPECT_EQ(after(s, "--fine-transition-mm"), "0.5");
  EXPECT_EQ(after(s, "--fine-mass-scaling"), "1");
  EXPECT_EQ(engine->jobs[1][0], "bend");
  EXPECT_FALSE(has(engine->jobs[1], "--fine-radius-mm"));

  // A stalk with a cutting zone of its own: shear builds it (its width, the request's radius), bending does not.
  dem::StalkSpec zoned = stalk;
  zoned.fine_radius = 0.07e-3;
  zoned.fine_width = 2e-3;
  zoned.fine_transition = 1e-3;
  zoned.fine_zone_cutting_only = true;
  auto e2 = std::make_shared<RecordingEngine>();
  const lab::Executor run2 = make_process_executor(dir / "runs2", zoned, RunProtocolSettings{}, e2);
  run2({shear, {lab::CalibTest::kBending, stalk.bond, 4, true, 0.0}, {lab::CalibTest::kShear, stalk.bond, 5, true, 0.0}});
  ASSERT_EQ(e2->jobs.size(), 3u);
  EXPECT_EQ(after(e2->jobs[0], "--fine-radius-mm"), "0.055");
  EXPECT_EQ(after(e2->jobs[0], "--fine-width-mm"), "2");
  EXPECT_FALSE(has(e2->jobs[1], "--fine-radius-mm"));
  EXPECT_EQ(after(e2->jobs[2], "--fine-radius-mm"), "0.07");  // no request radius: the stalk's own zone
  // The bending run's arguments are those of the zone-free stalk's: its run folder has the same key.
  EXPECT_EQ(fs::path(after(engine->jobs[1], "--out")).filename(), fs::path(after(e2->jobs[1], "--out")).filename());
  EXPECT_EQ(std::vector<std::string>(engine->jobs[1].begin() + 3, engine->jobs[1].end()),
            std::vector<std::string>(e2->jobs[1].begin() + 3, e2->jobs[1].end()));
  fs::remove_all(dir);
}

TEST(CalibrateExecutor, ARunAskedForTwiceInOneBatchIsOneJob) {
  const fs::path dir = test::fresh_dir("calibrate_executor_twice");
  auto engine = std::make_shared<RecordingEngine>();
  dem::StalkSpec stalk;
  const lab::Executor run = make_process_executor(dir / "runs", stalk, RunProtocolSettings{}, engine);
  // The tensile run read for E and for Poisson's ratio (the rate check asks for both at once).
  const std::vector<lab::RunResponse> res = run({{lab::CalibTest::kTensile, stalk.bond, 7, true, 0.0},
                                                 {lab::CalibTest::kPoisson, stalk.bond, 7, true, 0.0}});
  ASSERT_EQ(res.size(), 2u);
  EXPECT_EQ(engine->jobs.size(), 1u);
  EXPECT_TRUE(res[0].ok && res[1].ok);
  EXPECT_EQ(res[0].value, 7.0);   // E_Pa
  EXPECT_EQ(res[1].value, 0.25);  // nu, from the same run
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stalklab::app
