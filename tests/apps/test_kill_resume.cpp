// A sweep and a compare on the local engine killed with SIGKILL three times at pseudo-random moments (fixed seed),
// then run to their end, give the uninterrupted run's results: the same results.csv rows (all but wall_s and the
// out folder), each exactly once and whole after every kill, and each run's summary.json equal but for its wall
// time and where it resumed (the state_hash among the rest). The sweep's bends write checkpoints, so some of its
// runs continue from theirs (resumed_from_step > 0); the compare's pick runs continue where pick takes
// --checkpoint-every-s and restart otherwise. Every run dies with the killed command (no orphan writes into a
// folder that the rerun starts again). About 40 s on a busy 2-core machine, 19 s of CPU (tiny coarse stalks).
#include <gtest/gtest.h>

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/apps/test_files.h"
#include "tests/apps/test_process.h"

namespace stalklab {
namespace {
namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;
using test::run;
using test::spawn;
using test::wait_for;

const fs::path kSource = STALKLAB_SOURCE_DIR;

// Whether `pid` has ended (reaped when it has).
bool ended(pid_t pid, int& code) {
  int status = 0;
  if (::waitpid(pid, &status, WNOHANG) != pid) return false;
  code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return true;
}

// Processes whose command line names `text` (the runs of a killed command name their folder).
int processes_naming(const std::string& text) {
  int n = 0;
  DIR* d = ::opendir("/proc");
  if (!d) return 0;
  for (dirent* e; (e = ::readdir(d));) {
    if (e->d_name[0] < '1' || e->d_name[0] > '9') continue;
    std::string cmd = test::read_text(fs::path("/proc") / e->d_name / "cmdline");
    std::string state = test::read_text(fs::path("/proc") / e->d_name / "stat");
    const auto close = state.rfind(')');
    if (close != std::string::npos && close + 2 < state.size() && state[close + 2] == 'Z') continue;  // a zombie
    for (char& c : cmd)
      if (c == '\0') c = ' ';
    if (cmd.find(text) != std::string::npos) ++n;
  }
  ::closedir(d);
  return n;
}

// A sweep of coarse bends of a short stalk (400 particles) that breaks under the probe, two probe speeds, about a
// second a run on one core; `repeats` packings per point, `metrics` as the TOML array's items.
void write_bend_sweep(const fs::path& file, const std::string& name, int repeats, const std::string& metrics) {
  std::ofstream(file) << "name = \"" << name << "\"\nprotocol = \"bend\"\n"
                      << (repeats > 1 ? "repeats = " + std::to_string(repeats) + "\n" : std::string())
                      << "accept_non_quasi_static = true\nmetrics = [" << metrics << "]\n"
                         "[fixed]\nparticle_radius_mm = 0.35\nlength_mm = 12\nspan_mm = 9\nstroke_mm = 0.6\n"
                         "bond_radius_mm = 0.315\nsigma_max = 4e6\ntau_max = 1e6\n"
                         "[grid]\nspeed_mm_per_s = [1000, 1200]\n";
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) out.emplace_back();
    else out.back() += c;
  }
  return out;
}

// results.csv as rows of cells (header first). Fails the test for a row with another number of cells than the
// header, or for a row given twice (`key_cells` leading cells identify a run).
std::vector<std::vector<std::string>> read_rows(const fs::path& csv, std::size_t key_cells) {
  std::istringstream in(test::read_text(csv));
  std::vector<std::vector<std::string>> rows;
  std::set<std::vector<std::string>> keys;
  for (std::string line; std::getline(in, line);) {
    rows.push_back(split_csv_line(line));
    EXPECT_EQ(rows.back().size(), rows.front().size()) << csv << ": a row of another width: " << line;
    if (rows.size() == 1) continue;
    const std::vector<std::string> key(rows.back().begin(), rows.back().begin() + key_cells);
    EXPECT_TRUE(keys.insert(key).second) << csv << ": a row given twice: " << line;
  }
  return rows;
}

// The rows without the columns that differ between two runs of the same command: wall_s, and the folder's parent.
std::string comparable(const std::vector<std::vector<std::string>>& rows) {
  std::string out;
  if (rows.empty()) return out;
  const std::vector<std::string>& head = rows.front();
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.size() && c < head.size(); ++c) {
      if (head[c] == "wall_s") continue;
      out += head[c] == "folder" ? fs::path(r[c]).filename().string() : r[c];
      out += ',';
    }
    out += '\n';
  }
  return out;
}

// A run's summary.json without what differs between an interrupted run and an uninterrupted one by design.
nlohmann::json comparable_summary(const fs::path& folder) {
  nlohmann::json j = nlohmann::json::parse(test::read_text(folder / "summary.json"));
  j.erase("wall_s");
  j.erase("resumed_from_step");
  j.erase("neighbor_rebuilds");  // a resumed run builds its neighbour lists afresh (docs/protocols.md)
  return j;
}

std::vector<fs::path> run_folders(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Whether a run under `dir` that has not finished (no summary.json in its folder) has a checkpoint to continue from.
// (A run killed between writing its summary and removing its checkpoint leaves a finished run's checkpoint, which
// the next command removes as it starts: that one would send a kill before any run could continue.)
bool any_checkpoint(const fs::path& dir) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); ++it)
    if (it->path().filename() == "checkpoint.bin" && !fs::exists(it->path().parent_path().parent_path() / "summary.json"))
      return true;
  return false;
}

// Runs `args` (which write into `out`) and kills it with SIGKILL three times: the first kill at a pseudo-random
// moment after the start, each later one at a pseudo-random moment after its start (and, where `after_checkpoint`,
// within 50 ms of a checkpoint existing in `runs`, so that a kill falls inside a run that can continue). After each kill the
// command's runs must be gone and `csv` (where it exists) whole. Returns how many kills hit a running command.
int kill_three_times(const std::vector<std::string>& args, const fs::path& out, const fs::path& runs,
                     const fs::path& csv, std::size_t key_cells, bool after_checkpoint, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> delay(0.2, 1.2), soon(0.0, 1.0);
  int kills = 0;
  for (int k = 0; k < 3; ++k) {
    const fs::path log = out.string() + ".kill" + std::to_string(k) + ".log";
    const pid_t pid = spawn(args, log);
    const auto start = clock_type::now();
    int code = 0;
    bool done = false;
    if (after_checkpoint && k > 0) {
      while (!any_checkpoint(runs) && clock_type::now() - start < std::chrono::seconds(60) && !(done = ended(pid, code)))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    // After a checkpoint appeared, the kill follows within 50 ms, while that run is still unfinished (runs take a
    // second or more): a later random delay let the run finish first on a loaded machine, and nothing continued.
    const double wait_s = after_checkpoint && k > 0 ? 0.05 * soon(rng) : delay(rng);
    const auto at = clock_type::now() + std::chrono::duration_cast<clock_type::duration>(
                                            std::chrono::duration<double>(wait_s));
    while (!done && clock_type::now() < at) {
      done = ended(pid, code);
      if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (done) {
      EXPECT_EQ(code, 0) << test::read_text(log);
      break;  // it finished before this kill: nothing left to interrupt
    }
    ::kill(pid, SIGKILL);
    EXPECT_EQ(wait_for(pid), -1);
    ++kills;
    // its runs die with it (PR_SET_PDEATHSIG): give the signal a moment to arrive
    const auto until = clock_type::now() + std::chrono::seconds(5);
    while (processes_naming(out.string()) > 0 && clock_type::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_EQ(processes_naming(out.string()), 0) << "a run of the killed command lives on";
    if (fs::exists(csv)) read_rows(csv, key_cells);  // whole rows, none twice
  }
  return kills;
}

TEST(KillResume, SweepKilledThreeTimesEndsWithTheUninterruptedResults) {
  const fs::path root = test::fresh_dir("kill_sweep");
  const fs::path file = root / "sweep.toml";  // four runs
  write_bend_sweep(file, "kill test", 2, "\"F_max_N\", \"broken_bonds\", \"steps\", \"state_hash\"");
  const fs::path ref = root / "ref", killed = root / "killed";
  ASSERT_EQ(run({"sweep", file.string(), "--out", ref.string(), "-j", "2", "--checkpoint-every-s", "0"},
                root / "ref.log"), 0) << test::read_text(root / "ref.log");

  const std::vector<std::string> args = {"sweep", file.string(), "--out", killed.string(), "-j", "2",
                                         "--checkpoint-every-s", "0.1"};
  const int kills = kill_three_times(args, killed, killed / "points", killed / "results.csv", 3, true, 20240611);
  EXPECT_GE(kills, 1);
  ASSERT_EQ(run(args, root / "last.log"), 0) << test::read_text(root / "last.log");

  const auto a = read_rows(ref / "results.csv", 3), b = read_rows(killed / "results.csv", 3);
  EXPECT_EQ(b.size(), 1u + 4u);
  EXPECT_EQ(comparable(b), comparable(a));
  int resumed = 0;
  const std::vector<fs::path> fa = run_folders(ref / "points"), fb = run_folders(killed / "points");
  ASSERT_EQ(fa.size(), 4u);
  ASSERT_EQ(fb.size(), 4u);
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fb[i].filename(), fa[i].filename());  // the checkpoint option is not part of a run's key
    EXPECT_EQ(comparable_summary(fb[i]), comparable_summary(fa[i])) << fb[i];
    const nlohmann::json s = nlohmann::json::parse(test::read_text(fb[i] / "summary.json"));
    if (s["resumed_from_step"].is_number_integer() && s["resumed_from_step"].get<long long>() > 0) ++resumed;
    EXPECT_FALSE(fs::exists(fb[i] / "checkpoint")) << fb[i] << ": a finished run's checkpoint goes";
  }
  EXPECT_GE(resumed, 1) << "no run continued from a checkpoint";
  std::printf("sweep: %d kills, %d of 4 runs continued from a checkpoint\n", kills, resumed);
  EXPECT_EQ(test::read_text(killed / "summary.md"), test::read_text(ref / "summary.md"));
  fs::remove_all(root);
}

// SIGTERM to a sweep (`kill PID`; Ctrl-C sends SIGINT to the whole group) that writes no periodic checkpoints: the
// pool sends its runs SIGTERM, each writes a checkpoint after the step it is in, the sweep exits with 143 and no run
// is left; the same command continues those runs from the steps they reached and ends with the uninterrupted results.
TEST(KillResume, SweepStoppedBySigtermContinuesItsRunsFromTheStepsTheyReached) {
  const fs::path root = test::fresh_dir("term_sweep");
  const fs::path file = root / "sweep.toml";  // two runs
  write_bend_sweep(file, "term test", 1, "\"F_max_N\", \"steps\", \"state_hash\"");
  const fs::path ref = root / "ref", stopped = root / "stopped";
  const std::vector<std::string> args = {"sweep", file.string(), "--out", stopped.string(), "-j", "2",
                                         "--checkpoint-every-s", "0"};
  ASSERT_EQ(run({"sweep", file.string(), "--out", ref.string(), "-j", "2", "--checkpoint-every-s", "0"},
                root / "ref.log"), 0) << test::read_text(root / "ref.log");
  const pid_t pid = spawn(args, root / "stopped.log");
  // a tenth into a run's stroke (its progress line in its log)
  auto under_way = [&] {
    if (!fs::exists(stopped / "points")) return false;
    for (const fs::path& f : run_folders(stopped / "points"))
      if (test::read_text(f / "log.txt").find("  10%  travel") != std::string::npos) return true;
    return false;
  };
  int code = 0;
  bool done = false;
  const auto deadline = clock_type::now() + std::chrono::seconds(120);
  while (!under_way() && clock_type::now() < deadline && !(done = ended(pid, code)))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_FALSE(done) << "the sweep ended before a run was under way:\n" << test::read_text(root / "stopped.log");
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_for(pid), 128 + SIGTERM) << test::read_text(root / "stopped.log");
  const std::string log = test::read_text(root / "stopped.log");
  EXPECT_NE(log.find("stopped by SIGTERM: the runs under way stopped with their last checkpoints"), std::string::npos)
      << log;
  EXPECT_EQ(processes_naming(stopped.string()), 0) << "a run of the stopped sweep lives on";
  EXPECT_TRUE(any_checkpoint(stopped / "points")) << log;

  ASSERT_EQ(run(args, root / "last.log"), 0) << test::read_text(root / "last.log");
  EXPECT_EQ(comparable(read_rows(stopped / "results.csv", 3)), comparable(read_rows(ref / "results.csv", 3)));
  int resumed = 0;
  const std::vector<fs::path> fa = run_folders(ref / "points"), fb = run_folders(stopped / "points");
  ASSERT_EQ(fb.size(), fa.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(comparable_summary(fb[i]), comparable_summary(fa[i])) << fb[i];
    const nlohmann::json s = nlohmann::json::parse(test::read_text(fb[i] / "summary.json"));
    if (s["resumed_from_step"].is_number_integer() && s["resumed_from_step"].get<long long>() > 0) ++resumed;
  }
  EXPECT_GE(resumed, 1) << "no run continued from the checkpoint the signal left";
  fs::remove_all(root);
}

TEST(KillResume, CompareKilledThreeTimesEndsWithTheUninterruptedResults) {
  const fs::path root = test::fresh_dir("kill_compare");
  // three bundled designs on a very coarse stalk: about a second and a half each
  std::vector<std::string> designs;
  for (const fs::path& f : test::coarse_designs(root, {"straight_push", "blunt_push", "sliding_30"}))
    designs.push_back(f.string());
  auto compare = [&](const fs::path& out) {
    std::vector<std::string> a = {"compare"};
    a.insert(a.end(), designs.begin(), designs.end());
    a.insert(a.end(), {"--out", out.string(), "-j", "2", "--frames", "0", "--checkpoint-every-s", "0.2"});
    return a;
  };
  const fs::path ref = root / "ref", killed = root / "killed";
  ASSERT_EQ(run(compare(ref), root / "ref.log"), 0) << test::read_text(root / "ref.log");
  const int kills = kill_three_times(compare(killed), killed, killed / "designs", killed / "results.csv", 2, false, 7);
  EXPECT_GE(kills, 1);
  ASSERT_EQ(run(compare(killed), root / "last.log"), 0) << test::read_text(root / "last.log");

  const auto a = read_rows(ref / "results.csv", 2), b = read_rows(killed / "results.csv", 2);
  EXPECT_EQ(b.size(), 1u + 3u);
  EXPECT_EQ(comparable(b), comparable(a));
  const std::vector<fs::path> fa = run_folders(ref / "designs"), fb = run_folders(killed / "designs");
  ASSERT_EQ(fa.size(), 3u);
  ASSERT_EQ(fb.size(), 3u);
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fb[i].filename(), fa[i].filename());
    EXPECT_EQ(comparable_summary(fb[i]), comparable_summary(fa[i])) << fb[i];
  }
  std::printf("compare: %d kills\n", kills);
  fs::remove_all(root);
}

}  // namespace
}  // namespace stalklab
