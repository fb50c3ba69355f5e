// The blind test end to end on a small specimen (engine runs: about a minute on 2 cores): the truth generator
// commits to its key before the diagnosis, the diagnosis finds a strong hidden covariate law, and a rerun resumes
// from the finished trials without an engine run.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "gap/blindtest.h"

namespace stalklab::gap {
namespace {
namespace fs = std::filesystem;

// The blind test's specimen shortened (12 mm long, 8 mm span, 1.5 mm stroke) and loaded at 0.5 m/s, so that a
// run takes about a second: the truth and the model share the protocol, so its rate bias is no gap.
SimProtocol small_protocol() {
  SimProtocol p = SimProtocol::coarse_preview();
  p.bend.stalk.length = 12e-3;
  p.bend.rig.span = 8e-3;
  p.bend.stroke = 1.5e-3;
  p.bend.probe_speed = 0.5;
  return p;
}

std::string read(const fs::path& f) {
  std::ifstream is(f);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

TEST(GapBlindTest, SmallRunCommitsToItsKeysFindsTheEffectAndResumes) {
  const fs::path out = fs::temp_directory_path() / "stalklab_gap_blindtest_smoke";
  fs::remove_all(out);
  BlindTestOptions o;
  o.trials = 1;
  o.samples = 12;
  o.packings = 2;
  o.seed = 3;
  o.hidden = {"covariate:moisture"};
  o.knobs = {Knob::kStiffness, Knob::kStrength};
  o.diagnosis.bootstrap = 300;
  o.diagnosis.permutations = 300;
  BlindTestResult r;
  {
    SimRunner model(small_protocol(), out / "runs", 2);
    r = run_blindtest(model, model, o, out);
    EXPECT_GT(model.runs(), 0);
  }
  ASSERT_EQ(r.trials.size(), 1u);
  EXPECT_EQ(r.effect_trials, 1);
  for (const TrialResult& t : r.trials) {
    char name[32];
    std::snprintf(name, sizeof name, "trial_%03d", t.trial);
    const fs::path dir = out / name;
    // The commitment written before the diagnosis is the hash of the key revealed after it.
    const nlohmann::json key = nlohmann::json::parse(read(dir / "key.json"));
    TruthKey k;
    k.effect = key.at("effect");
    k.theta = key.at("theta").get<std::vector<double>>();
    k.salt = key.at("salt");
    EXPECT_EQ(read(dir / "key_hash.txt"), k.hash() + "\n");
    EXPECT_EQ(k.effect, "covariate:moisture");
    EXPECT_TRUE(fs::exists(dir / "manifest.csv"));
    EXPECT_TRUE(fs::exists(dir / "curves" / "S01.csv"));
    EXPECT_TRUE(fs::exists(dir / "diagnosis.json"));
  }
  EXPECT_EQ(r.trials[0].named, "covariate:moisture") << r.markdown();
  EXPECT_GE(r.shrink_error_mean, 0.0);
  // A rerun reads the finished trials back and runs nothing.
  SimRunner again(small_protocol(), out / "runs", 2);
  const BlindTestResult r2 = run_blindtest(again, again, o, out);
  EXPECT_EQ(again.runs(), 0);
  EXPECT_EQ(r2.top1_accuracy, r.top1_accuracy);
  fs::remove_all(out);
}

}  // namespace
}  // namespace stalklab::gap
