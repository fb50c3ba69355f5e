// File output of the command-line tool: atomic writes (temporary file + rename, so an interrupted run never
// leaves a half-written file), CSV helpers, and optional gnuplot figures.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace stalklab::app {

void ensure_directory(const std::filesystem::path& dir);  // throws std::runtime_error naming the path
void write_file_atomic(const std::filesystem::path& path, const std::string& content);
// Renders a gnuplot script to PNG when gnuplot is installed; returns false (and says why in `why`) otherwise.
bool run_gnuplot(const std::string& script, const std::filesystem::path& png, std::string& why);
std::string format_duration(double seconds);
// 10 significant digits: numbers that go onto child command lines and into result tables, and that keys of
// cached runs are made from (the same value always gives the same text).
std::string format_number(double v);

}  // namespace stalklab::app
