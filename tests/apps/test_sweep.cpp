// `stalklab sweep`: parsing with file:key errors, expansion, and the runner's resume guarantees, with a stand-in
// protocol (a shell script that writes summary.json) so the test takes milliseconds.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "apps/sweep.h"

namespace stalklab::app {
namespace {
namespace fs = std::filesystem;

const std::map<std::string, std::set<std::string>> kValid = {
    {"shear", {"out", "threads", "seed", "wedge-deg", "speed-mm-per-s", "stroke-mm", "diameter-mm", "packing"}},
    {"bend", {"out", "threads", "seed", "span-mm"}}};

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("stalklab_sweep_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A stand-in protocol: F_max_N = wedge / 2 + seed; wedge 99 fails; a marker file makes wedge 45 seed 1 die once.
fs::path fake_protocol(const fs::path& dir) {
  const fs::path p = dir / "fake.sh";
  std::ofstream(p) << "#!/bin/sh\n"
                      "shift\n"
                      "out=''; w=0; seed=1\n"
                      "while [ $# -gt 0 ]; do case \"$1\" in --out) out=$2;; --wedge-deg) w=$2;; --seed) seed=$2;; esac; "
                      "shift 2; done\n"
                      "echo \"run wedge $w seed $seed\" >> '" << (dir / "calls.txt").string() << "'\n"
                      "if [ \"$w\" = 99 ]; then echo 'stalklab: error: wedge 99 is invalid' >&2; exit 2; fi\n"
                      "if [ \"$w\" = 45 ] && [ \"$seed\" = 1 ] && [ -f '" << (dir / "kill_once").string() << "' ]; then rm '"
                   << (dir / "kill_once").string() << "'; kill -9 $$; fi\n"
                      "f=$(awk \"BEGIN{print $w/2+$seed}\")\n"
                      "printf '{\"F_max_N\": %s, \"severed\": true, \"version\": \"test\"}' $f > \"$out/summary.json\"\n";
  fs::permissions(p, fs::perms::owner_all);
  return p;
}

int count_lines(const fs::path& f) {
  std::ifstream in(f);
  int n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

TEST(Sweep, GridTimesRepeatsAndArguments) {
  const SweepSpec s = parse_sweep_toml("protocol = \"shear\"\nrepeats = 2\n[fixed]\nstroke_mm = 4\n"
                                       "[grid]\nwedge_deg = [20, 30]\nspeed_mm_per_s = [50, 100, 200]\n",
                                       "s.toml", kValid);
  const auto pts = expand_sweep(s);
  ASSERT_EQ(pts.size(), 12u);  // 2 x 3 points x 2 repeats
  EXPECT_EQ(pts[0].index, 1);
  EXPECT_EQ(pts[1].index, 1);  // the repeat of point 1
  EXPECT_EQ(pts[1].seed, 2u);
  EXPECT_EQ(pts[2].inputs[1].second, 100.0);  // the last grid parameter varies fastest
  const std::vector<std::string> want = {"shear", "--threads", "1", "--seed", "1", "--stroke-mm", "4",
                                         "--wedge-deg", "20", "--speed-mm-per-s", "50"};
  EXPECT_EQ(pts[0].args, want);
}

TEST(Sweep, LatinHypercubeAndVariants) {
  const SweepSpec s = parse_sweep_toml("protocol = \"shear\"\n[lhs]\npoints = 5\nseed = 3\nwedge_deg = [10, 40]\n"
                                       "[stalk_variants]\nthin = { diameter_mm = 3.0 }\nthick = { diameter_mm = 4.4 }\n",
                                       "s.toml", kValid);
  const auto pts = expand_sweep(s);
  ASSERT_EQ(pts.size(), 10u);
  std::set<int> strata;
  for (const auto& p : pts) {
    ASSERT_EQ(p.inputs.size(), 1u);
    EXPECT_GE(p.inputs[0].second, 10.0);
    EXPECT_LE(p.inputs[0].second, 40.0);
    strata.insert(static_cast<int>((p.inputs[0].second - 10.0) / 6.0));
  }
  EXPECT_EQ(strata.size(), 5u);  // one point per stratum
  EXPECT_EQ(pts[0].variant, "thin");
  EXPECT_NE(std::find(pts[1].args.begin(), pts[1].args.end(), "4.4"), pts[1].args.end());
}

void expect_error(const std::string& text, const std::string& what) {
  try {
    parse_sweep_toml(text, "bad.toml", kValid);
    FAIL() << "accepted: " << text;
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(Sweep, MalformedFilesAreRejectedWithFileAndKey) {
  expect_error("protocol = \"shear\"\n[grid]\nwedge = [1, 2]\n", "bad.toml:grid.wedge: 'wedge' is not an option of `stalklab shear`");
  expect_error("protocol = \"cut\"\n", "bad.toml:protocol: 'cut' is not a sweepable protocol (valid: bend, shear)");
  expect_error("protocl = \"shear\"\n", "bad.toml:protocl: unknown key");
  expect_error("[grid]\nwedge_deg = []\n", "bad.toml:grid.wedge_deg: expected a non-empty array");
  expect_error("[grid]\nwedge_deg = [1, \"a\"]\n", "bad.toml:grid.wedge_deg: expected a number");
  expect_error("repeats = 0\n", "bad.toml:repeats: expected an integer from 1 to 1000");
  expect_error("[lhs]\npoints = 4\nwedge_deg = [40, 10]\n", "bad.toml:lhs.wedge_deg: low must be below high");
  expect_error("[lhs]\nwedge_deg = [10, 40]\n", "bad.toml:lhs.points: missing");
  expect_error("[fixed]\nseed = 3\n", "bad.toml:fixed.seed: 'seed' is set by the sweep itself");
  expect_error("[fixed]\ncheckpoint_every_s = 3\n", "bad.toml:fixed.checkpoint_every_s: 'checkpoint-every-s' is set by the "
               "sweep itself");
  expect_error("[fixed]\nwedge_deg = 3\n[grid]\nwedge_deg = [1, 2]\n", "bad.toml:grid.wedge_deg: is set in more than one table");
  expect_error("[grid\n", "bad.toml:1:");
}

TEST(Sweep, ResumeSkipsFinishedRunsAndRecoversFromAKilledRunWithoutLosingOrDoublingRows) {
  const fs::path dir = fresh_dir("resume");
  const fs::path exe = fake_protocol(dir);
  std::ofstream(dir / "kill_once") << "x";
  const SweepSpec s = parse_sweep_toml("protocol = \"shear\"\nrepeats = 2\nmetrics = [\"F_max_N\", \"severed\"]\n"
                                       "[grid]\nwedge_deg = [20, 45, 99, 30]\n", "s.toml", kValid);
  SweepOptions o;
  o.out = (dir / "out").string();
  o.run.executable = exe;
  o.run.quiet = true;
  const SweepReport first = run_sweep(s, o);
  EXPECT_EQ(first.runs, 8);
  EXPECT_EQ(first.finished, 5);  // wedge 45 seed 1 was killed, both wedge 99 runs failed
  EXPECT_EQ(first.failed, 3);
  EXPECT_EQ(count_lines(dir / "calls.txt"), 8);
  EXPECT_EQ(count_lines(first.results_csv), 1 + 8);  // header + one row per run, failed ones included
  {
    std::ifstream in(first.results_csv);
    std::stringstream ss;
    ss << in.rdbuf();
    EXPECT_NE(ss.str().find("wedge 99 is invalid"), std::string::npos) << ss.str();  // the failure's error
    EXPECT_NE(ss.str().find("killed by signal 9"), std::string::npos);
  }
  // the rerun only redoes the killed and failed runs
  const SweepReport second = run_sweep(s, o);
  EXPECT_EQ(second.reused, 5);
  EXPECT_EQ(second.finished, 6);  // the killed run now finishes
  EXPECT_EQ(second.failed, 2);
  EXPECT_EQ(count_lines(dir / "calls.txt"), 8 + 3);
  EXPECT_EQ(count_lines(second.results_csv), 1 + 8);  // nothing lost, nothing doubled
  std::ifstream in(second.results_csv);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header, "point,variant,seed,wedge_deg,F_max_N,severed,status,error,version,wall_s,folder");
  std::getline(in, row);
  EXPECT_EQ(row.rfind("1,,1,20,11,true,ok,,test,", 0), 0u) << row;
  std::ifstream sm(second.summary_md);
  std::stringstream ss;
  ss << sm.rdbuf();
  EXPECT_NE(ss.str().find("| F_max_N | 1 | wedge_deg = 20 | 11.5 |"), std::string::npos) << ss.str();
}

}  // namespace
}  // namespace stalklab::app
