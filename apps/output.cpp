#include "apps/output.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "common/atomic_file.h"

namespace stalklab::app {
namespace fs = std::filesystem;

void ensure_directory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw std::runtime_error("cannot create output directory '" + dir.string() + "': " + ec.message());
}

void write_file_atomic(const fs::path& path, const std::string& content) { files::write_file_atomic(path, content); }

bool run_gnuplot(const std::string& script, const fs::path& png, std::string& why) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    why = "gnuplot is not installed (bash scripts/setup.sh installs gnuplot-nox)";
    return false;
  }
  const fs::path script_path = png.string() + ".gp";
  const fs::path tmp_png = png.string() + ".tmp.png";
  write_file_atomic(script_path, "set terminal pngcairo size 1000,640 noenhanced font 'sans,11'\nset output '" +
                                     tmp_png.string() + "'\n" + script);
  const std::string cmd = "gnuplot '" + script_path.string() + "' 2> '" + png.string() + ".log'";
  const int rc = std::system(cmd.c_str());
  std::error_code ec;
  if (rc != 0 || !fs::exists(tmp_png)) {
    why = "gnuplot failed (see " + png.string() + ".log)";
    return false;
  }
  fs::rename(tmp_png, png, ec);
  fs::remove(script_path, ec);
  fs::remove(png.string() + ".log", ec);
  return true;
}

std::string format_number(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string format_duration(double s) {
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  return buf;
}

std::string progress_text(const ProgressUpdate& u, bool terminal, int& tenths_printed) {
  const double f = std::clamp(u.fraction, 0.0, 1.0);
  const std::string left = format_duration(u.eta_s) + " left";
  if (terminal) {
    const std::string bar(static_cast<std::size_t>(30 * f), '#');
    char head[64];
    std::snprintf(head, sizeof head, "\r  [%-30s] %3.0f%%  ", bar.c_str(), 100 * f);
    return head + u.status + "  " + left + "   " + (f >= 1.0 ? "\n" : "");
  }
  const int tenth = static_cast<int>(std::floor(10.0 * f + 1e-9));
  if (tenth < tenths_printed) tenths_printed = -1;  // a new run (a rerun at half the speed, say)
  if (tenth <= tenths_printed) return {};
  tenths_printed = tenth;
  char head[32];
  std::snprintf(head, sizeof head, "  %3d%%  ", 10 * tenth);
  return head + u.status + (f >= 1.0 ? std::string() : "  " + left) + "\n";
}

void refuse_invalid_run(const nlohmann::json& summary, const RunAcceptance& accept) {
  if (!summary.is_object() || !summary.contains("status")) return;
  const std::string status = summary["status"].is_string() ? summary["status"].get<std::string>() : "?";
  if (status != "ok")
    throw std::runtime_error("the run is not valid (status \"" + status + "\"): " +
                             summary.value("message", std::string("no message")));
  const auto qs = summary.find("quasi_static");
  if (!accept.non_quasi_static && qs != summary.end() && qs->is_boolean() && !qs->get<bool>()) {
    auto number = [&](const char* key) {
      char text[32] = "?";
      if (summary.contains(key) && summary[key].is_number()) std::snprintf(text, sizeof text, "%.4g", summary[key].get<double>());
      return std::string(text);
    };
    throw std::runtime_error("the run is not quasi-static (kinetic/work " + number("kinetic_to_work_to_peak_max") +
                             " up to the peak, above the bound " + number("kinetic_to_work_bound") +
                             "): its peak carries inertia; run it slower or with less mass scaling, or pass "
                             "--accept-non-quasi-static to use it anyway");
  }
}

void write_run_options(const fs::path& out, const std::string& command, const std::vector<std::string>& args) {
  nlohmann::json j;
  j["command"] = command;
  j["args"] = args;
  j["version"] = STALKLAB_VERSION;
  write_file_atomic(out / "options.json", j.dump(2) + "\n");
}

std::vector<std::string> read_run_options(const fs::path& out, const std::string& command) {
  const fs::path file = out / "options.json";
  if (!fs::exists(file))
    throw std::runtime_error(file.string() + " does not exist: --resume takes the folder of a run started by `stalklab " +
                             command + " --out DIR --checkpoint-every-s S`");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(files::read_file_bytes(file));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(file.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("command") || !j["command"].is_string() || !j.contains("args") ||
      !j["args"].is_array())
    throw std::runtime_error(file.string() + ": expected an object with \"command\" (a string) and \"args\" (a list)");
  if (j["command"] != command)
    throw std::runtime_error(file.string() + ": the folder holds a `stalklab " + j["command"].get<std::string>() +
                             "` run; resume it with `stalklab " + j["command"].get<std::string>() + " --resume`");
  std::vector<std::string> args;
  for (const auto& a : j["args"]) {
    if (!a.is_string()) throw std::runtime_error(file.string() + ": \"args\" must hold strings only");
    args.push_back(a.get<std::string>());
  }
  return args;
}

bool is_terminal(std::FILE* stream) { return stream && ::isatty(::fileno(stream)) == 1; }

}  // namespace stalklab::app
