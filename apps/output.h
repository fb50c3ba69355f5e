// File output of the command-line tool: atomic, durable writes (temporary file, fsync, rename: an interrupted run
// never leaves a half-written file, and a run that says it is done has its outputs on the disk;
// common/atomic_file.h), CSV helpers, and optional gnuplot figures.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace stalklab::app {

void ensure_directory(const std::filesystem::path& dir);  // throws std::runtime_error naming the path
void write_file_atomic(const std::filesystem::path& path, const std::string& content);
// Renders a gnuplot script to PNG when gnuplot is installed; returns false (and says why in `why`) otherwise.
bool run_gnuplot(const std::string& script, const std::filesystem::path& png, std::string& why);
std::string format_duration(double seconds);

// A run whose summary.json says it is no valid result (status "unstable": it went wrong and reports no metric)
// is refused with its message, so that sweep, compare, calibrate and validate record it as a failed run instead of
// reading a metric from it. A summary without a status is a valid one. So is a run marked `quasi_static: false`
// (kinetic/work above lab::kQuasiStaticBound up to its peak) refused, unless `accept.non_quasi_static`
// (--accept-non-quasi-static on sweep, compare and calibrate).
struct RunAcceptance {
  bool non_quasi_static = false;
};
void refuse_invalid_run(const nlohmann::json& summary, const RunAcceptance& accept = {});

// Progress of a run, as a terminal and a log file each want it. On a terminal: a bar rewritten in place (a
// carriage return first; a newline once done). Written to a file or a pipe (a compare's per-design log.txt, a
// cluster task's output), where carriage returns would pile hundreds of updates into one line: a plain line each
// time the run passes another tenth, and nothing in between. `tenths_printed` carries that state between calls
// (start it at -1; a fraction below the last tenth printed starts a new run).
struct ProgressUpdate {
  double fraction = 0.0;                 // of the run, in [0, 1]
  double eta_s = 0.0;                    // estimated time left [s]
  std::string status;                    // what the run reports now, e.g. "travel 1.20 mm  F 3.1 N"
};
std::string progress_text(const ProgressUpdate& u, bool terminal, int& tenths_printed);
// Whether `stream` is a terminal (isatty).
bool is_terminal(std::FILE* stream);
// 10 significant digits: numbers that go onto child command lines and into result tables, and that keys of
// cached runs are made from (the same value always gives the same text).
std::string format_number(double v);

// OUT/options.json: the subcommand and the options a run was started with, so that `--resume OUT` can continue it
// with the same ones. read_run_options refuses (std::runtime_error naming the file) a missing or unreadable file
// and one of another subcommand.
void write_run_options(const std::filesystem::path& out, const std::string& command,
                       const std::vector<std::string>& args);
std::vector<std::string> read_run_options(const std::filesystem::path& out, const std::string& command);

}  // namespace stalklab::app
