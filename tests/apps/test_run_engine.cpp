// The run engine shared by sweep, compare and calibrate (apps/run_engine.h): which runs get checkpoints, and that a
// run whose folder holds a checkpoint continues with its resume command (local engine, dry run), with a stand-in
// protocol (a shell script) so that the test takes milliseconds.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "apps/run_engine.h"
#include "tests/apps/test_files.h"

namespace stalklab::app {
namespace {
namespace fs = std::filesystem;

PoolJob job(const std::vector<std::string>& args, const fs::path& folder) {
  PoolJob j;
  j.label = folder.filename().string();
  j.folder = folder;
  j.done_file = folder / "summary.json";
  j.args = args;
  return j;
}

TEST(RunEngine, CheckpointsGoToRunsWhoseCommandAndArgumentsAllowThem) {
  const std::set<std::string> resumable = {"bend", "shear"};
  PoolJob b = job({"bend", "--out", "out/p1", "--threads", "1", "--seed", "2"}, "out/p1");
  ASSERT_TRUE(make_resumable(b, 60.0, resumable));
  const std::vector<std::string> want = {"bend", "--out", "out/p1", "--threads", "1", "--seed", "2",
                                         "--checkpoint-every-s", "60"};
  EXPECT_EQ(b.args, want);
  const std::vector<std::string> resume = {"bend", "--resume", "out/p1", "--checkpoint-every-s", "60"};
  EXPECT_EQ(b.resume_args, resume);
  EXPECT_EQ(b.checkpoint_file, fs::path("out/p1") / "checkpoint" / "checkpoint.bin");

  // a command without the options (pick here) restarts: nothing added
  PoolJob p = job({"pick", "d.toml", "--threads", "1", "--out", "out/d"}, "out/d");
  EXPECT_FALSE(make_resumable(p, 60.0, resumable));
  EXPECT_EQ(p.args.size(), 6u);
  EXPECT_TRUE(p.checkpoint_file.empty());
  EXPECT_TRUE(p.resume_args.empty());

  // what the protocols refuse beside checkpoints
  EXPECT_TRUE(excludes_checkpoints({"pick", "--frames", "4"}));
  EXPECT_TRUE(excludes_checkpoints({"bend", "--frame-every-mm=0.5"}));
  EXPECT_TRUE(excludes_checkpoints({"bend", "--check-rate", "--out", "x"}));
  EXPECT_TRUE(excludes_checkpoints({"bend", "--check-rate", "true"}));
  EXPECT_TRUE(excludes_checkpoints({"shear", "--check-mass-scaling"}));
  EXPECT_FALSE(excludes_checkpoints({"pick", "--frames", "0", "--check-rate", "false", "--frame-every-mm", "0"}));
  PoolJob framed = job({"bend", "--frames", "10", "--out", "f"}, "f");
  EXPECT_FALSE(make_resumable(framed, 60.0, resumable));

  // checkpoints off: the option is not given, but a checkpoint left by an earlier invocation is still continued
  PoolJob off = job({"shear", "--out", "s"}, "s");
  ASSERT_TRUE(make_resumable(off, 0.0, resumable));
  EXPECT_EQ(off.args.size(), 3u);
  EXPECT_EQ(off.resume_args.back(), "0");
}

// A stand-in protocol: `fake.sh CMD --out DIR ...` or `fake.sh CMD --resume DIR ...` writes DIR/summary.json saying
// which, and appends "fresh|resume <checkpoint-every-s>" to calls.txt.
fs::path fake_protocol(const fs::path& dir) {
  const fs::path p = dir / "fake.sh";
  std::ofstream(p) << "#!/bin/sh\n"
                      "shift\n"
                      "out=''; how=fresh; every=none\n"
                      "while [ $# -gt 0 ]; do case \"$1\" in --out) out=$2;; --resume) out=$2; how=resume;; "
                      "--checkpoint-every-s) every=$2;; esac; shift 2; done\n"
                      "echo \"$how $every\" >> '" << (dir / "calls.txt").string() << "'\n"
                      "echo \"this is the $how run\"\n"
                      "rm -rf \"$out/checkpoint\"\n"
                      "printf '{\"how\": \"%s\"}' $how > \"$out/summary.json\"\n";
  fs::permissions(p, fs::perms::owner_all);
  return p;
}

TEST(RunEngine, LocalEngineContinuesARunWhoseFolderHoldsACheckpoint) {
  const fs::path root = test::fresh_dir("run_engine_local");
  EngineOptions o;
  o.executable = fake_protocol(root);
  o.quiet = true;
  o.checkpoint_every_s = 0.5;
  o.resumable = {"bend"};
  const std::shared_ptr<RunExecutor> engine = make_run_executor(o, root / "slurm", "test");
  EXPECT_EQ(engine->describe(), "2 at a time");
  const fs::path a = root / "a", b = root / "b";
  std::vector<PoolJob> jobs = {job({"bend", "--out", a.string()}, a), job({"bend", "--out", b.string()}, b)};
  // b was killed after a checkpoint: its folder holds the checkpoint and the killed run's log
  fs::create_directories(b / "checkpoint");
  std::ofstream(b / "checkpoint" / "checkpoint.bin") << "state";
  std::ofstream(b / "log.txt") << "the killed run's lines\n";

  const std::string plan = engine->plan(jobs);
  EXPECT_NE(plan.find("stalklab 'bend' '--out' '" + a.string() + "' '--checkpoint-every-s' '0.5'\n"),
            std::string::npos) << plan;
  EXPECT_NE(plan.find("stalklab 'bend' '--resume' '" + b.string() + "' '--checkpoint-every-s' '0.5'   # continues "
                      "from its checkpoint\n"), std::string::npos) << plan;

  std::vector<std::size_t> ended;
  const std::vector<PoolOutcome> out = engine->run(jobs, [&](std::size_t i, const PoolOutcome&) { ended.push_back(i); });
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].ok) << out[0].error;
  EXPECT_TRUE(out[1].ok) << out[1].error;
  EXPECT_FALSE(out[0].resumed);
  EXPECT_TRUE(out[1].resumed);
  EXPECT_EQ(ended.size(), 2u);
  EXPECT_EQ(test::read_text(a / "summary.json"), "{\"how\": \"fresh\"}");
  EXPECT_EQ(test::read_text(b / "summary.json"), "{\"how\": \"resume\"}");
  const std::string log = test::read_text(b / "log.txt");
  EXPECT_EQ(log.rfind("the killed run's lines\n", 0), 0u) << log;  // appended to, not replaced
  EXPECT_NE(log.find("--- continued from " + (b / "checkpoint" / "checkpoint.bin").string()), std::string::npos) << log;
  EXPECT_NE(log.find("this is the resume run"), std::string::npos) << log;

  // everything finished: a dry run has nothing to show and returns the cached outcomes
  o.dry_run = true;
  const auto again = make_run_executor(o, root / "slurm", "test")->run(jobs);
  EXPECT_TRUE(again[0].cached && again[1].cached);
  EXPECT_EQ(make_run_executor(o, root / "slurm", "test")->plan(jobs), "# every run is finished: nothing to run\n");
  // a dry run with a run to do prints it and stops
  fs::remove(a / "summary.json");
  EXPECT_THROW(make_run_executor(o, root / "slurm", "test")->run(jobs), DryRunStop);
  // the dry runs ran nothing: the two real runs (in either order, they ran at once) are the only calls
  const std::string calls = test::read_text(root / "calls.txt");
  EXPECT_TRUE(calls == "fresh 0.5\nresume 0.5\n" || calls == "resume 0.5\nfresh 0.5\n") << calls;

  o.engine = "cloud";
  EXPECT_THROW(make_run_executor(o, root / "slurm", "test"), std::invalid_argument);
  fs::remove_all(root);
}

}  // namespace
}  // namespace stalklab::app
